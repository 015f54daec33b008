# Tune the actor-critic RL controller's design weights on the paper's scenario for the same three
# payload cases as paper_ct_pid.yaml: the state weights Q on the joint errors and rates, the input
# weight R and the probing noise (the learned gain is the LQR gain of the error dynamics for these
# weights, docs/LEARNING.md). Start: the paper's Q = R = I, probing 0.5 rad/s^2.
# Measured (docs/TUNING.md): worst case 1 -> 0.090 in 30 evaluations, 104 s, all of it from less probing
# (0.5 -> 0.096 rad/s^2). Q and R change nothing on this arm (the run with Q = R = I at the tuned probing
# is identical to every digit): every policy evaluation on the flexible arm is refused
# (docs/PAPER_REPRODUCTION.md), so the loop is Table II's fixed gain plus probing. Less probing tracks
# better but gives policy iteration less excitation; the objective cannot see learning.
name: paper_rl
seed: 1
problem: ../paper.yaml
controller: rl
variables:
  - {key: "controllers.rl.Q[0]", lower: 0.01, upper: 1000, log: true}
  - {key: "controllers.rl.Q[1]", lower: 0.01, upper: 1000, log: true}
  - {key: "controllers.rl.Q[2]", lower: 0.01, upper: 1000, log: true}
  - {key: "controllers.rl.Q[3]", lower: 0.01, upper: 1000, log: true}
  - {key: "controllers.rl.R[0]", lower: 0.01, upper: 100, log: true}
  - {key: "controllers.rl.R[1]", lower: 0.01, upper: 100, log: true}
  - {key: controllers.rl.probing_std, lower: 0.01, upper: 2, log: true}
scenarios:
  - {name: no_payload, problem: {payload_schedule: []}}
  - {name: paper}
  - name: heaviest
    problem: {payload_schedule: [{t: 15.0, mass: 0.657}, {t: 35.0, mass: 0.157}]}
objective:
  terms: {ise_joint: 1, ise_tip: 1, rms_tip_deflection: 1}
  aggregate: worst
constraints: {peak_torque: true, joint_range: true, stability: true}
search: {algorithm: LN_BOBYQA, max_evaluations: 30, xtol_rel: 1.0e-3, initial_step: 0.15}
