# A tuning job whose optimum is known analytically (the test of issue #7; docs/TUNING.md).
# The paper's arm with rigid links under computed torque with the exact (rigid) inverse model: each
# joint's error obeys e'' = -kp e - kd e' (the reference is at rest, ki = 0), so with
#   J = integral of (e^2 + e'^2 + e''^2) dt,  i.e. ise_joint + ise_joint_rate + ise_joint_accel,
# each joint is a double integrator x' = [e'; v] under the LQR cost x^T x + v^2, whose optimal gain is
# [kp, kd] = [1, sqrt(3)] for every initial state (the CARE solution). Two initial states make the
# minimiser unique. Sampling at 1 ms moves the sampled-data optimum by O(T), about 0.1 %.
name: rigid_ct_lqr
seed: 1
problem:
  name: rigid_ct
  plant:
    links:
      - {length: 0.3493, mass_per_length: 0.7597, EI: 2.69, modes: 0}
      - {length: 0.2975, mass_per_length: 0.2659, EI: 0.4614, modes: 0}
    hubs: [{mass: 0.0, inertia: 0.063536}, {mass: 1.3419, inertia: 0.0030196}]
    payload: {mass: 0.157, inertia: 0.0}
  simulation: {t_end: 20.0, control_period: 0.001, output_period: 0.001, rtol: 1.0e-8, atol: 1.0e-10, method: adams,
               nonlinear_solver: fixed_point}
  trajectory: {type: sine, amplitude_deg: [0, 0], omega: [0.05, 0.05]}
  controllers:
    ct_pid: {kp: [3, 3], ki: [0, 0], kd: [3, 3], inversion: rigid}
controller: ct_pid
variables:
  - {key: "controllers.ct_pid.kp[0]", lower: 0.1, upper: 10, log: true}
  - {key: "controllers.ct_pid.kd[0]", lower: 0.1, upper: 10, log: true}
  - {key: "controllers.ct_pid.kp[1]", lower: 0.1, upper: 10, log: true}
  - {key: "controllers.ct_pid.kd[1]", lower: 0.1, upper: 10, log: true}
scenarios:
  - {name: offset, problem: {initial_state: {q: [0.1, -0.1], qdot: [0, 0]}}}
  - {name: push, problem: {initial_state: {q: [0, 0], qdot: [0.1, 0.1]}}}
objective:
  terms: {ise_joint: 1, ise_joint_rate: 1, ise_joint_accel: 1}
  normalise: none
search: {algorithm: LN_BOBYQA, max_evaluations: 200, xtol_rel: 1.0e-6}
compare: false
