#!/usr/bin/env python3
"""What rl_modal's payload learner can reach through the rig's sensors, against what its probing costs.

Runs `flexarm run` on a problem with the lqr and rl_modal controllers (default problems/paper_sensors.yaml)
once per probing design and prints one markdown row each:
  * the tip RMS of rl_modal over the run against the fixed LQR's (same filter, same noise);
  * per payload segment (medians over its windows, from 2.5 s after its start): the Cramér–Rao bound of the
    payload under the filter's noise model (rl_modal_updates.csv `payload_sigma`), the standard error from the
    data (`payload_sigma_data`), and what the latter moves the gain by (`gain_sigma`, scaled);
  * the gain's scaled error against the current payload's K* 3 s after the start and after each payload step
    (`rl_k_err` of the log), and at the end.
Usage: scripts/probing_tradeoff.py [--flexarm BIN] [--problem FILE] [--sweep frequency|amplitude|schedules]
Only the Python standard library; every run is seeded by the problem file.
"""
import argparse, csv, json, os, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(flexarm, problem, sets, out):
    cmd = [flexarm, "run", problem, "--out", out, "--force", "--no-plots"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    updates = list(csv.DictReader(open(os.path.join(out, "rl_modal_updates.csv"))))
    log = list(csv.DictReader(open(os.path.join(out, "rl_modal.csv"))))
    summary = json.load(open(os.path.join(out, "summary.json")))["controllers"]
    return updates, log, summary


def err_at(log, t):
    best = None
    for row in log:
        if float(row["t"]) > t:
            break
        best = row
    return float(best["rl_k_err"])


def row(label, updates, log, summary, steps):
    lqr, rl = summary["lqr"]["metrics"], summary["rl_modal"]["metrics"]
    ratio = [rl[f"tip_defl{i}"]["rms"] / lqr[f"tip_defl{i}"]["rms"] for i in (1, 2)]
    bounds = []
    edges = [0.0] + steps + [float(log[-1]["t"])]
    for a, b in zip(edges, edges[1:]):
        seg = [u for u in updates if a + 2.5 <= float(u["t"]) < b and u["payload_sigma"] not in ("", "nan")]
        if seg:
            med = lambda k: statistics.median(float(u[k]) for u in seg)
            bounds.append("%.3f / %.3f kg, %.1f %%" % (med("payload_sigma"), med("payload_sigma_data"), 100 * med("gain_sigma")))
    errs = ", ".join("%.1f %%" % (100 * err_at(log, s + 3.0)) for s in [0.0] + steps)
    accepted = sum(1 for u in updates if u["accepted"] == "1")
    return (f"| {label} | {ratio[0]:.2f} / {ratio[1]:.2f} | {'; '.join(bounds)} | {errs} | "
            f"{100 * err_at(log, 1e9):.2f} % | {accepted} / {len(updates)} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flexarm", default=os.path.join(ROOT, "build/release/bin/flexarm"))
    ap.add_argument("--problem", default=os.path.join(ROOT, "problems/paper_sensors.yaml"))
    ap.add_argument("--sweep", default="amplitude", choices=["frequency", "amplitude", "schedules"])
    a = ap.parse_args()
    base = "controllers.rl_modal."
    designs = []
    if a.sweep == "frequency":  # the information per unit tip vibration, at one amplitude
        for f in ["0", "0.1", "0.3", "1", "3", "10", "30"]:
            designs.append((f"probing 0.05 on joint 2, {'white' if f == '0' else f + ' Hz sine'}",
                            [base + "probing=0.05", base + "probing_weights=[0, 1]", base + "probing_frequency_hz=" + f], [15.0, 35.0]))
    elif a.sweep == "amplitude":
        for p in ["0", "0.002", "0.003", "0.004", "0.006", "0.008", "0.012"]:
            designs.append((f"probing {p}", [base + "probing=" + p], [15.0, 35.0]))
    else:
        scheds = [("0.5 kg at 10 s, off at 30 s", "[{t: 10.0, mass: 0.657}, {t: 30.0, mass: 0.157}]", [10.0, 30.0]),
                  ("0.05 kg at 22 s, off at 41 s", "[{t: 22.0, mass: 0.207}, {t: 41.0, mass: 0.157}]", [22.0, 41.0]),
                  ("0.2 kg at 15 s, off at 35 s", "[{t: 15.0, mass: 0.357}, {t: 35.0, mass: 0.157}]", [15.0, 35.0])]
        for name, sched, steps in scheds:
            for k0 in ["lqr", "pd"]:
                designs.append((f"{name}, K0 {k0}", ["payload_schedule=" + sched, base + "K0=" + k0], steps))
    print("| design | tip RMS / fixed LQR (link 1 / 2) | per segment: payload bound / from the data, gain sigma | "
          "gain error 3 s after start and steps | at the end | accepted |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, sets, steps) in enumerate(designs):
            out = os.path.join(tmp, str(i))
            print(row(label, *run(a.flexarm, a.problem, sets, out), steps), flush=True)


if __name__ == "__main__":
    sys.exit(main())
