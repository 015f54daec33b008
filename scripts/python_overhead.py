#!/usr/bin/python3
"""What a call from Python costs beside the same work in C++ (bench/bench_jobs.cpp): the paper's 50 s
LQR simulation and the CARE of the 12-state arm, median of repeated calls.

    PYTHONPATH=build/release/python /usr/bin/python3 scripts/python_overhead.py
    build/bench/bench/bench_jobs            # the same calls from C++ (cmake --preset bench)
"""
import os
import statistics
import time

import numpy as np

import flexarm

source = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
paper = flexarm.load_problem(os.path.join(source, "problems", "paper.yaml"))


def median_s(f, n):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


sim = median_s(lambda: flexarm.simulate(paper, controller="lqr"), 7)
s = flexarm.simulate(paper, controller="lqr")
t0 = time.perf_counter()
np.array(s.data)  # one copy of the result, for scale
copy = time.perf_counter() - t0
lin = flexarm.linearize(paper)
Q = np.eye(12)
Q[0, 0] = Q[1, 1] = 100.0
ric = median_s(lambda: flexarm.riccati(lin.A, lin.B, Q, np.eye(2)), 50)
print(f"simulate(paper, 'lqr'): {sim * 1e3:.1f} ms (log {s.data.shape[0]} x {s.data.shape[1]}, one copy of it "
      f"{copy * 1e3:.2f} ms)")
print(f"riccati(A, B, Q, R) of the 12-state arm: {ric * 1e6:.0f} us")
