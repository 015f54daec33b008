"""flexarm from Python: the toolkit's job layer on numpy arrays (docs/PYTHON.md).

Bad input raises flexarm.InputError (a ValueError) with the message the CLI prints; numerical outcomes
are never exceptions but a ``status`` string ("ok" or the named status the CLI prints).
"""
from ._flexarm import (  # noqa: F401
    __version__,
    InputError,
    Problem,
    load_problem,
    simulate,
    linearize,
    riccati,
    learn,
    identify,
    tune,
    frf,
)

__all__ = ["__version__", "InputError", "Problem", "load_problem", "simulate", "linearize", "riccati", "learn",
           "identify", "tune", "frf"]
