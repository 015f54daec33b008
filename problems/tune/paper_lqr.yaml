# Tuning the modal LQR's Bryson scales (controllers.lqr.scales) on the paper's arm: how much joint
# tracking the vibration weighting costs, over the nominal and the picked-up payload. The LQR sees the
# true state here (paper.yaml: sensors.estimator ideal); the stability constraint linearises its static
# torque map. docs/TUNING.md.
name: paper_lqr
seed: 1
problem: ../paper.yaml
controller: lqr
variables:
  - {key: "controllers.lqr.scales.joint_angle_deg", lower: 0.05, upper: 2.0, log: true}
  - {key: "controllers.lqr.scales.tip_deflection", lower: 5.0e-6, upper: 2.0e-4, log: true}
scenarios:
  - {name: nominal, set: {"plant.payload.mass": 0.157}, problem: {payload_schedule: [], simulation: {t_end: 5.0}}}
  - {name: loaded, set: {"plant.payload.mass": 0.357}, problem: {payload_schedule: [], simulation: {t_end: 5.0}}}
objective:
  terms: {ise_joint: 1, rms_tip_deflection: 1}
  aggregate: worst
search: {algorithm: LN_BOBYQA, max_evaluations: 20, xtol_rel: 1.0e-3}
