# An identification experiment on the paper's arm (problems/paper.yaml): the joint PD holds the arm at
# rest while a PRBS on both joint torques excites it, and the log carries what the rig's sensors read —
# 4096-count encoders (quantised) and root strain gauges with noise — at the control period, so that the
# torque is held between its rows. Feed it to `flexarm frf` (frequency response with coherence, beside
# linearize's model) or to `flexarm identify` (docs/IDENTIFICATION.md, docs/ANALYSIS.md).
#   flexarm simulate problems/experiment.yaml --out results/experiment
#   flexarm frf results/experiment/pd.csv --inputs tau1,tau2 --outputs meas_strain1,meas_theta2 \
#       --problem problems/experiment.yaml --t-start 1
name: experiment
seed: 1
plant:
  links:
    - {length: 0.3493, E: 2.0684e11, density: 7850.0, section: {width: 0.0762, thickness: 0.00127}, modes: 2}
    - {length: 0.2975, E: 2.0684e11, density: 7850.0, section: {width: 0.0381, thickness: 0.000889}, modes: 2}
  hubs:
    - {mass: 0.0, inertia: 0.063536}
    - {mass: 1.3419, inertia: 0.0030196}
  payload: {mass: 0.157, inertia: 0.0}
  # 1 % modal damping ASSUMED (a steel strip's order of magnitude; the paper's model has none): a real
  # rig's resonances are finite.
  damping: {modal_zeta: 0.01, joint_viscous: [0.0, 0.0]}
  actuators: {gear_ratio: [100, 50], torque_constant: [0.119, 0.0234], max_current: [1.0, 1.0], efficiency: 0.75}
  joint_limits_deg: [90, 90]
# The log is written at the control period (the default with an excitation: the torque is held
# between rows, as identification assumes).
simulation: {t_end: 30.0, control_period: 0.001, rtol: 1.0e-6, atol: 1.0e-9, method: hold_dp5}
trajectory: {type: sine, amplitude_deg: [0, 0], omega: [0.05, 0.05]}   # regulation at rest
controllers:
  pd: {kp: [8.0, 0.5], kd: [3.0, 0.2]}
  # A compensator of the user's own on the readings (not in the run list): controllers.pd's gains as a PD
  # on the encoders with the derivative filtered, u = kp e + kd (e - xi) / tau, xi+ = a xi + (1 - a) e,
  # tau = 0.1 s, a = exp(-T / tau) = 0.9900498337491681 (e = theta_ref - encoder reading): the PD a rig
  # without rate sensors runs. `flexarm linearize problems/experiment.yaml --controller statespace`
  # (on the paper's undamped arm the filter's lag destabilises the 38.5 and 52.3 Hz modes: 1 % damping holds them).
  statespace:
    measurements: [encoder1, encoder2]
    A: [[0.9900498337491681, 0], [0, 0.9900498337491681]]
    B: [[0.009950166250831893, 0], [0, 0.009950166250831893]]
    C: [[-30, 0], [0, -2]]
    D: [[38, 0], [0, 2.5]]
# A maximum-length PRBS of 1023 clocks of 10 ms (10.23 s; its power falls to half at 44 Hz and to 0 at
# 100 Hz), 11 % of each joint's torque limit: a joint-1 motion of ~0.01 rad rms, a few tens of encoder
# counts (a PRBS ten times smaller moves it by less than one count). Joint 2 runs the sequence half a
# period later (uncorrelated within a segment shorter than 5 s, so both inputs are estimated at once).
excitation: {type: prbs, on: torque, amplitude: [1.0, 0.1], order: 10, clock_period: 0.01}
# Encoders: 4096 counts/rev (resolution 2 pi / 4096 rad, no other noise); strain gauges: 1e-3 1/m.
sensors: {estimator: ideal, encoders: {noise: 0.0, resolution: 0.0015339807878856412}, strain: {noise: 1.0e-3}}
run: {controllers: [pd]}
