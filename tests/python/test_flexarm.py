"""The Python module against the CLI on the same input, its error paths, the GIL and Ctrl-C.

Run by ctest (python_module) with PYTHONPATH=build/<preset>/python, FLEXARM_BINARY and FLEXARM_SOURCE_DIR.
"""
import json
import math
import os
import subprocess
import threading
import time
import _thread

import numpy as np
import pytest

import flexarm

SOURCE = os.environ.get("FLEXARM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BINARY = os.environ.get("FLEXARM_BINARY", "flexarm")
PAPER = os.path.join(SOURCE, "problems", "paper.yaml")


def cli(*args):
    r = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def test_version_and_input_error():
    assert flexarm.__version__.count(".") == 2
    assert issubclass(flexarm.InputError, ValueError)


def test_load_problem_with_set_resolves_as_the_cli(tmp_path):
    # A str value is YAML text, as --set's; anything else is written as JSON (["pd"], also YAML).
    p = flexarm.load_problem(PAPER, set={"plant.payload.mass": 0.25, "run.controllers": "[pd]", "simulation.t_end": 0.05})
    assert p.name == "paper" and "pd" in p.controllers and p.run_controllers == ["pd"]
    code, out = cli("simulate", PAPER, "--set", "plant.payload.mass=0.25", "--set", "run.controllers=[pd]",
                    "--set", "simulation.t_end=0.05", "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    assert p.resolved_yaml() == (tmp_path / "run" / "problem.resolved.yaml").read_text()
    q = flexarm.load_problem(PAPER, set={"plant.payload.mass": 0.25, "run.controllers": ["pd"], "simulation.t_end": 0.05})
    strip = lambda text: [line for line in text.splitlines() if not line.startswith("#")]
    assert strip(q.resolved_yaml()) == strip(p.resolved_yaml())


def test_bad_input_is_an_input_error_naming_the_key_or_file():
    with pytest.raises(flexarm.InputError, match="mas"):
        flexarm.load_problem(PAPER, set={"plant.payload.mas": 0.5})
    with pytest.raises(flexarm.InputError, match="nonesuch.yaml"):
        flexarm.load_problem("nonesuch.yaml")
    with pytest.raises(flexarm.InputError, match="option outputs: 'speed'"):
        flexarm.linearize(PAPER, outputs=["theta1", "speed"])
    with pytest.raises(flexarm.InputError, match="argument A"):
        flexarm.riccati(np.zeros(3), np.eye(2), np.eye(2), np.eye(2))
    with pytest.raises(flexarm.InputError, match="time_domain"):
        flexarm.riccati(np.eye(2), np.eye(2), np.eye(2), np.eye(2), time_domain="sampled")
    with pytest.raises(flexarm.InputError, match="tau must be 3 x 2"):
        flexarm.simulate(PAPER, torque=(np.array([0.0, 0.1, 0.2]), np.zeros((2, 2))))
    with pytest.raises(flexarm.InputError, match="increase strictly"):
        flexarm.simulate(PAPER, torque=(np.array([0.0, 0.2, 0.1]), np.zeros((3, 2))))
    with pytest.raises(flexarm.InputError, match="option t-end|option t_end"):
        flexarm.simulate(PAPER, controller="pd", t_end=-1.0)


def test_simulate_equals_the_cli(tmp_path):
    s = flexarm.simulate(PAPER, controller="pd", t_end=1.0)
    code, out = cli("simulate", PAPER, "--controller", "pd", "--t-end", "1", "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    assert s.status == "ok" and s.controller == "pd"
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s.metrics == summary["controllers"]["pd"]["metrics"]  # the same numbers to the last bit
    with open(tmp_path / "run" / "pd.csv") as f:
        header = f.readline().strip().split(",")
    logged = np.loadtxt(tmp_path / "run" / "pd.csv", delimiter=",", skiprows=1)
    assert s.columns == header and s.data.shape == logged.shape and s.data.dtype == np.float64
    np.testing.assert_allclose(s.data, logged, rtol=1e-9, atol=1e-300)  # the CSV holds %.10g
    np.testing.assert_array_equal(s["theta1"], s.data[:, header.index("theta1")])
    with pytest.raises(KeyError):
        s["nonesuch"]


def test_simulate_open_loop_from_arrays_equals_the_csv_profile(tmp_path):
    t = np.array([0.0, 0.1, 0.25])
    tau = np.asfortranarray([[0.2, -0.05], [-0.3, 0.1], [0.05, 0.02]])  # any memory order in
    profile = tmp_path / "tau.csv"
    profile.write_text("t,tau1,tau2\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, (b, c) in zip(t, tau)))
    deluca = os.path.join(SOURCE, "problems", "deluca_siciliano.yaml")
    a = flexarm.simulate(deluca, torque=(t, tau), t_end=0.5)
    b = flexarm.simulate(deluca, torque=str(profile), t_end=0.5)
    assert a.status == b.status == "ok" and a.controller == "open_loop"
    np.testing.assert_array_equal(a.data, b.data)


def test_linearize_equals_the_cli(tmp_path):
    L = flexarm.linearize(PAPER, q=[0.3, -0.2, 0, 0, 0, 0])
    code, out = cli("linearize", PAPER, "--q", "0.3,-0.2,0,0,0,0", "--no-plots", "--out", tmp_path / "lin")
    assert code == 0, out
    lm = json.loads((tmp_path / "lin" / "linear_model.json").read_text())
    for ours, theirs in [(L.A, lm["continuous"]["A"]), (L.B, lm["continuous"]["B"]), (L.C, lm["continuous"]["C"]),
                         (L.Ad, lm["sampled"]["A"]), (L.Bd, lm["sampled"]["B"])]:
        np.testing.assert_array_equal(ours, np.array(theirs))
    assert L.states == lm["states"] and L.inputs == ["tau1", "tau2"] and L.outputs == lm["outputs"]
    assert L.poles.dtype == np.complex128 and len(L.poles) == 12
    np.testing.assert_array_equal(L.Cd, L.C)
    # The poles are the eigenvalues of A (another solver: numpy's LAPACK on the same matrix).
    for ev in np.linalg.eigvals(L.A):
        assert np.min(np.abs(L.poles - ev)) <= 1e-9 * max(1.0, abs(ev)), ev
    assert math.isnan(L.spectral_radius)


def test_riccati_equals_the_cli_and_satisfies_the_care(tmp_path):
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    Q = np.diag([4.0, 1.0])
    R = np.array([[0.5]])
    r = flexarm.riccati(np.asfortranarray(A), B, Q, R)
    assert r.status == "ok" and r.stabilizing and r.time_s > 0
    path = tmp_path / "care.json"
    path.write_text(json.dumps({"time_domain": "continuous", "A": A.tolist(), "B": B.tolist(), "Q": Q.tolist(), "R": R.tolist()}))
    code, out = cli("riccati", path, "--json")
    assert code == 0, out
    j = json.loads(out)
    np.testing.assert_array_equal(r.X, np.array(j["X"]))
    np.testing.assert_array_equal(r.K, np.array(j["K"]))
    X = r.X
    residual = A.T @ X + X @ A - X @ B @ np.linalg.solve(R, B.T) @ X + Q
    assert np.linalg.norm(residual) <= 1e-12 * np.linalg.norm(X)
    np.testing.assert_allclose(r.K, np.linalg.solve(R, B.T @ X), rtol=1e-12)
    assert all(ev.real < 0 for ev in r.closed_loop_eigenvalues)
    # A discrete problem: the DARE's residual.
    Ad = np.array([[1.0, 0.1], [0.0, 1.0]])
    Bd = np.array([[0.005], [0.1]])
    d = flexarm.riccati(Ad, Bd, np.eye(2), np.eye(1), time_domain="discrete", method="schur")
    G = Bd.T @ d.X @ Bd + np.eye(1)
    res = Ad.T @ d.X @ Ad - d.X - Ad.T @ d.X @ Bd @ np.linalg.solve(G, Bd.T @ d.X @ Ad) + np.eye(2)
    assert d.status == "ok" and np.linalg.norm(res) <= 1e-10 * np.linalg.norm(d.X)
    # No stabilising solution is a status, not an exception — also once numpy's LAPACK, whose XERBLA
    # raises a Python error, is loaded in the process: flexarm never hands LAPACK a NaN (this case's
    # Schur attempt has an infinite X).
    np.linalg.eigvals(np.eye(2))
    u = flexarm.riccati(np.eye(2), np.zeros((2, 1)), np.eye(2), np.eye(1))
    assert u.status != "ok"


def test_learn_from_a_dict_reaches_the_riccati_gain_and_a_file_equals_the_cli(tmp_path):
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    res = flexarm.learn({"A": A, "B": B, "Q": np.eye(2), "R": np.eye(1), "K0": np.array([[1.0, 2.0]])})
    ref = flexarm.riccati(A, B, np.eye(2), np.eye(1))
    assert res.status == "ok", {k: v.message for k, v in res.algorithms.items()}
    (name, gain), = res.algorithms.items()
    assert gain.status == "ok" and gain.rel_err_K < 1e-8 and gain.samples > 0
    assert np.linalg.norm(gain.K - ref.K) <= 1e-7 * np.linalg.norm(ref.K)
    problem = os.path.join(SOURCE, "problems", "learn", "double_integrator.yaml")
    py = flexarm.learn(problem)
    code, out = cli("learn", problem, "--json", "--no-plots", "--out", tmp_path / "learn")
    assert code in (0, 3), out
    j = json.loads(out)
    for alg, a in py.algorithms.items():
        assert j["algorithms"][alg]["rel_err_K"] == a.rel_err_K  # the same numbers to the last bit
    with pytest.raises(flexarm.InputError, match="unknown key 'Z'"):
        flexarm.learn({"A": A, "B": B, "Q": np.eye(2), "R": np.eye(1), "Z": 1})
    with pytest.raises(flexarm.InputError, match="algorithm"):
        flexarm.learn(problem, algorithm="nonesuch")


def test_identify_recovers_the_payload_of_a_simulated_record(tmp_path):
    deluca = os.path.join(SOURCE, "problems", "deluca_siciliano.yaml")
    truth = flexarm.load_problem(deluca, set={"plant.payload.mass": 0.13, "simulation.output_period": 0.002})
    # Two sines held every 10 ms (the example, examples/engineer_loop.py, uses random steps).
    t_hold = np.arange(0.0, 1.5, 0.01)
    rec = flexarm.simulate(truth, t_end=1.5, torque=(t_hold, np.column_stack(
        [0.4 * np.sin(2 * np.pi * 1.3 * t_hold), 0.04 * np.sin(2 * np.pi * 3.1 * t_hold + 0.5)])))
    assert rec.status == "ok"
    log = {c: rec[c] for c in ["t", "tau1", "tau2", "theta1", "theta2", "tip_defl1", "tip_defl2"]}
    if np.diff(log["t"]).std() > 1e-12 * np.diff(log["t"]).mean():
        pytest.skip("the record is not uniformly sampled")
    ident = flexarm.identify(log, deluca, ["plant.payload.mass"], starts=1)
    assert ident.status in ("ok", "validation_failed", "at_bound", "split_inconsistent", "not_converged",
                            "start_disagreement", "no_covariance")
    assert abs(ident.values["plant.payload.mass"] - 0.13) < 0.01 * 0.13, (ident.status, ident.message, ident.values)
    assert set(ident.fit_percent) == {"theta1", "theta2", "tip_defl1", "tip_defl2"}
    # Only an accepted fit is "identified"; another's estimates are a candidate.
    kept, empty = (ident.identified_yaml, ident.candidate_yaml) if ident.status == "ok" else \
        (ident.candidate_yaml, ident.identified_yaml)
    assert "plant" in kept and empty == ""
    # The same record as a CSV file: the same fit as the CLI's on it.
    csv = tmp_path / "record.csv"
    names = list(log)
    csv.write_text(",".join(names) + "\n" + "".join(",".join(repr(float(log[c][i])) for c in names) + "\n"
                                                   for i in range(len(log["t"]))))
    from_file = flexarm.identify(str(csv), deluca, ["plant.payload.mass"], starts=1)
    code, out = cli("identify", csv, "--problem", deluca, "--estimate", "plant.payload.mass", "--starts", "1",
                    "--json", "--no-plots", "--out", tmp_path / "id")
    assert code in (0, 3), out
    j = json.loads(out)
    assert from_file.status == j["status"]
    value = j["parameters"]["plant.payload.mass"]["value"]
    # The Jacobian is summed over threads in any order and the fit stops at Ceres' tolerances: two runs of
    # the same fit agree to about 1e-12, far inside sigma (about 1e-4 of the value here), not to the bit.
    assert abs(from_file.values["plant.payload.mass"] - value) <= 1e-9 * value
    assert abs(from_file.values["plant.payload.mass"] - ident.values["plant.payload.mass"]) <= 1e-9 * value


def test_tune_equals_the_cli(tmp_path):
    job = os.path.join(SOURCE, "problems", "tune", "rigid_ct_lqr.yaml")
    py = flexarm.tune(job, max_evaluations=8, out=str(tmp_path / "py"), threads=1)
    code, out = cli("tune", job, "--max-evaluations", "8", "--threads", "1", "--progress", "none", "--no-plots",
                    "--json", "--out", tmp_path / "cli")
    assert code in (0, 3), out
    j = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert py.status == j["status"]
    assert py.value == py.summary["value"] == j["value"]  # the same search, the same numbers to the last bit
    assert py.best == j["best"]
    assert os.path.isfile(os.path.join(py.out, "summary.json"))
    with pytest.raises(flexarm.InputError, match="max_evaluations"):
        flexarm.tune(job, max_evaluations=0)


def long_simulation():
    return flexarm.simulate(PAPER, controller="rl_modal", t_end=500.0)


def test_a_long_simulate_releases_the_gil():
    count = [0]
    done = threading.Event()

    def counter():
        while not done.is_set():
            count[0] += 1
            time.sleep(0.001)

    th = threading.Thread(target=counter)
    th.start()
    t0 = time.time()
    s = flexarm.simulate(PAPER, controller="rl_modal", t_end=50.0)
    elapsed = time.time() - t0
    done.set()
    th.join()
    assert s.status == "ok"
    # The other thread ran during the call: about one count per millisecond of it.
    assert count[0] > 0.2 * elapsed * 1000, (count[0], elapsed)


def test_ctrl_c_stops_a_long_simulate():
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        long_simulation()
    timer.cancel()
    assert time.time() - t0 < 2.0  # the whole run takes several seconds


def test_ctrl_c_stops_a_long_identification():
    deluca = os.path.join(SOURCE, "problems", "deluca_siciliano.yaml")
    truth = flexarm.load_problem(deluca, set={"plant.payload.mass": 0.13, "simulation.output_period": 0.001})
    t_hold = np.arange(0.0, 3.0, 0.02)
    rec = flexarm.simulate(truth, t_end=3.0, torque=(t_hold, np.column_stack(
        [0.4 * np.sin(2 * np.pi * 0.9 * t_hold), 0.04 * np.sin(2 * np.pi * 2.3 * t_hold)])))
    log = {c: rec[c] for c in ["t", "tau1", "tau2", "theta1", "theta2", "tip_defl1", "tip_defl2"]}
    keys = ["plant.payload.mass", "plant.links[0].EI", "plant.links[1].EI"]
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        flexarm.identify(log, deluca, keys, starts=4)
    timer.cancel()
    assert time.time() - t0 < 3.0  # the fit itself takes longer (about 10 s)


def test_frf_of_a_sampled_resonance_is_its_exact_response():
    """The numerical core on arrays: a periodic PRBS through x'' + 2 zeta wn x' + wn^2 x = u, ZOH-sampled,
    with a rectangular window over whole periods, gives the sampled resonance's own response."""
    dt, fn, zeta = 0.001, 5.0, 0.2
    wn = 2 * np.pi * fn
    A = np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]])
    B = np.array([[0.0], [1.0]])
    # ZOH by the block exponential (numpy only: a truncated series of the 3 x 3 block is enough at dt)
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2:] = A * dt, B * dt
    E, term = np.eye(3), np.eye(3)
    for k in range(1, 30):
        term = term @ M / k
        E = E + term
    Ad, Bd = E[:2, :2], E[:2, 2:]
    rng = np.random.default_rng(3)
    period = 1023
    bits = np.where(rng.random(period) < 0.5, -1.0, 1.0)
    u = np.tile(bits, 14)
    x, y = np.zeros(2), np.zeros(u.size)
    for k in range(u.size):
        y[k] = x[0]
        x = Ad @ x + Bd[:, 0] * u[k]
    skip = 6 * period
    r = flexarm.frf(u[skip:, None], y[skip:, None], dt, window="rectangular", segment=period, overlap=0.0)
    assert r.segments == 8 and r.H.shape == (period // 2, 1, 1)
    z = np.exp(1j * 2 * np.pi * r.frequency_hz * dt)
    exact = np.array([(np.array([1.0, 0.0]) @ np.linalg.solve(zk * np.eye(2) - Ad, Bd[:, 0])) for zk in z])
    ok = np.isfinite(r.H[:, 0, 0])
    assert ok.sum() > 0.9 * ok.size  # a random +-1 sequence leaves few frequencies without power
    assert np.max(np.abs(r.H[ok, 0, 0] - exact[ok]) / np.abs(exact[ok])) < 1e-8
    assert np.all(r.coherence[ok, 0] > 1 - 1e-8)
    with pytest.raises(flexarm.InputError, match="method"):
        flexarm.frf(u[:, None], y[:, None], dt, method="fft")
