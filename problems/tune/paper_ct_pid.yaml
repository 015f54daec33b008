# Tune the computed-torque PID's six gains on the paper's scenario (problems/paper.yaml: the Quanser arm,
# theta_d = 10 deg sin(0.05 t), 50 s) for three payload cases, starting from Table II (kp = kd = 100,
# no integral action). The objective is the worst case over the scenarios of the joint tracking, tip
# tracking and tip vibration, each relative to Table II in the same scenario, so a value below 1 means
# better than Table II in every scenario. Torque, joint range and the stability of the linearised sampled
# loop are constraints (docs/TUNING.md).
name: paper_ct_pid
seed: 1
problem: ../paper.yaml
controller: ct_pid
variables:
  - {key: "controllers.ct_pid.kp[0]", lower: 10, upper: 10000, log: true}
  - {key: "controllers.ct_pid.kp[1]", lower: 10, upper: 10000, log: true}
  - {key: "controllers.ct_pid.kd[0]", lower: 5, upper: 1000, log: true}
  - {key: "controllers.ct_pid.kd[1]", lower: 5, upper: 1000, log: true}
  - {key: "controllers.ct_pid.ki[0]", lower: 0, upper: 2000}
  - {key: "controllers.ct_pid.ki[1]", lower: 0, upper: 2000}
scenarios:
  - {name: no_payload, problem: {payload_schedule: []}}
  - {name: paper}    # 0.2 kg picked up at 15 s, released at 35 s
  - name: heaviest   # 0.5 kg picked up at 15 s, released at 35 s
    problem: {payload_schedule: [{t: 15.0, mass: 0.657}, {t: 35.0, mass: 0.157}]}
objective:
  terms: {ise_joint: 1, ise_tip: 1, rms_tip_deflection: 1}
  aggregate: worst
  normalise: start
constraints: {peak_torque: true, joint_range: true, stability: true, max_growth_rate: 0.01}
search: {algorithm: LN_BOBYQA, max_evaluations: 20, xtol_rel: 1.0e-3, initial_step: 0.15}   # fits 60 s on 2 cores
