#!/usr/bin/python3
"""The design engineer's loop from Python: simulate a "true" arm, identify it, design the LQR on the
identified model, check the Riccati solution against scipy (if installed), plot with matplotlib (if
installed).

    PYTHONPATH=build/release/python /usr/bin/python3 examples/engineer_loop.py [--out DIR]
"""
import argparse
import os
import sys

import numpy as np

import flexarm

here = os.path.dirname(os.path.abspath(__file__))
source = os.path.dirname(here)
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default=None, help="folder for the figure (default: none)")
args = parser.parse_args()

# 1. The "true" arm: De Luca–Siciliano's with a heavier tip than the model's 0.1 kg, excited open loop.
problem = os.path.join(source, "problems", "deluca_siciliano.yaml")
truth = flexarm.load_problem(problem, set={"plant.payload.mass": 0.13, "simulation.output_period": 0.002})
rng = np.random.default_rng(7)
t_steps = np.arange(0.0, 1.5, 0.05)
tau = np.column_stack([0.5 * rng.uniform(-1, 1, t_steps.size), 0.05 * rng.uniform(-1, 1, t_steps.size)])
record = flexarm.simulate(truth, torque=(t_steps, tau), t_end=1.5)
print(f"record: {record.status}, {record.data.shape[0]} samples of {len(record.columns)} columns")

# 2. Identify the payload from the joint angles and tip deflections.
log = {c: record[c] for c in ["t", "tau1", "tau2", "theta1", "theta2", "tip_defl1", "tip_defl2"]}
ident = flexarm.identify(log, problem, ["plant.payload.mass"], starts=1)
m, s = ident.values["plant.payload.mass"], ident.sigma["plant.payload.mass"]
print(f"identified payload {m:.5f} ± {s:.2g} kg (true 0.13), status {ident.status}; "
      f"held-out FIT {', '.join(f'{k} {v:.1f} %' for k, v in ident.fit_percent.items())}")

# 3. The LQR of the identified arm's linearisation (continuous, the problem's controllers.lqr weights
#    would be flexarm's choice; here a plain one).
model = flexarm.load_problem(problem, set={"plant.payload.mass": float(m)})
lin = flexarm.linearize(model)
n = lin.A.shape[0]
Q = np.diag([100.0, 100.0] + [1.0] * (n // 2 - 2) + [1.0] * (n // 2))
R = np.eye(2)
care = flexarm.riccati(lin.A, lin.B, Q, R)
print(f"CARE: {care.status} by {care.method}, residual {care.residual_rel:.1e}, "
      f"slowest closed-loop pole {max(ev.real for ev in care.closed_loop_eigenvalues):.3f} 1/s")

# 4. Against scipy, when it is installed.
try:
    import scipy.linalg
    X = scipy.linalg.solve_continuous_are(lin.A, lin.B, Q, R)
    print(f"scipy: |X - X_scipy| / |X| = {np.linalg.norm(care.X - X) / np.linalg.norm(X):.1e}")
except ImportError:
    print("scipy: not installed (skipped)")

# 5. The joint angles of the record, with matplotlib when it is installed.
if args.out:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(8, 4))
        for c in ["theta1", "theta2"]:
            ax.plot(record["t"], record[c], label=c)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("joint angle [rad]")
        ax.legend()
        os.makedirs(args.out, exist_ok=True)
        fig.savefig(os.path.join(args.out, "record.png"), dpi=100)
        print(f"figure: {os.path.join(args.out, 'record.png')}")
    except ImportError:
        print("matplotlib: not installed (no figure)")
sys.exit(0 if care.status == "ok" and abs(m - 0.13) < 0.01 * 0.13 else 3)
