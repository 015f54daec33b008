# Tune the Slotine-Li adaptive law on the paper's scenario for the same three payload cases as
# paper_ct_pid.yaml: the sliding-surface slopes lambda, the damping kd (K_D = kd M(q0)) and the
# adaptation gain of the payload mass. Start: Table II's "50" (lambda = 1 /s, kd = 50 /s, gamma = 50).
name: paper_adaptive
seed: 1
problem: ../paper.yaml
controller: adaptive
variables:
  - {key: "controllers.adaptive.lambda[0]", lower: 0.1, upper: 100, log: true}
  - {key: "controllers.adaptive.lambda[1]", lower: 0.1, upper: 100, log: true}
  - {key: "controllers.adaptive.kd[0]", lower: 1, upper: 1000, log: true}
  - {key: "controllers.adaptive.kd[1]", lower: 1, upper: 1000, log: true}
  - {key: "controllers.adaptive.gamma[0]", lower: 1, upper: 10000, log: true}
scenarios:
  - {name: no_payload, problem: {payload_schedule: []}}
  - {name: paper}
  - name: heaviest
    problem: {payload_schedule: [{t: 15.0, mass: 0.657}, {t: 35.0, mass: 0.157}]}
objective:
  terms: {ise_joint: 1, ise_tip: 1, rms_tip_deflection: 1}
  aggregate: worst
constraints: {peak_torque: true, joint_range: true, stability: true}
search: {algorithm: LN_BOBYQA, max_evaluations: 40, xtol_rel: 1.0e-3, initial_step: 0.15}
