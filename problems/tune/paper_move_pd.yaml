# Tune the joint PD for a point-to-point move of the paper's arm (problems/paper.yaml): both joints
# 0 -> 30 deg / -20 deg along the quintic blend in 1.5 s from t = 0.5 s, 5 s in all, with the nominal
# tip body and with 0.5 kg more. The objective is the worst case over the two payloads of the move's
# step response: overshoot [%], settling time [s] (2 % of the move) and the residual tip vibration
# after the move [m], each relative to the file's PD (kp [8, 0.5], kd [3, 0.2]). Torque, joint range
# and the sampled loop's stability are constraints.
name: paper_move_pd
seed: 1
problem: ../paper.yaml
controller: pd
variables:
  - {key: "controllers.pd.kp[0]", lower: 1, upper: 100, log: true}
  - {key: "controllers.pd.kp[1]", lower: 0.1, upper: 10, log: true}
  - {key: "controllers.pd.kd[0]", lower: 0.3, upper: 30, log: true}
  - {key: "controllers.pd.kd[1]", lower: 0.02, upper: 1, log: true}
scenarios:
  - name: nominal
    problem:
      payload_schedule: []
      simulation: {t_end: 5.0}
      trajectory: {type: joint_move, from_deg: [0, 0], to_deg: [30, -20], t_start: 0.5, duration: 1.5}
  - name: heavy
    problem:
      plant: {payload: {mass: 0.657}}
      payload_schedule: []
      simulation: {t_end: 5.0}
      trajectory: {type: joint_move, from_deg: [0, 0], to_deg: [30, -20], t_start: 0.5, duration: 1.5}
objective:
  terms: {overshoot: 1, settling_move: 1, residual_vibration: 1}
  aggregate: worst
  normalise: start
constraints: {peak_torque: true, joint_range: true, stability: true}
search: {algorithm: LN_BOBYQA, max_evaluations: 30, xtol_rel: 1.0e-3, initial_step: 0.15}
