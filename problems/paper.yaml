# The arm and scenario of Subudhi & Pradhan, "RL based adaptive control of a flexible manipulator".
# The paper's Table I is the Quanser 2-DOF Serial Flexible Link robot; every number below is either
# Table I, Quanser's published data, or an assumption stated here (see problems/README.md).
name: paper
seed: 1
plant:
  links:
    # Link 1: spring-steel strip 0.0762 m wide, 0.00127 m thick (Quanser), bending in the plane of motion.
    # E = 2.0684e11 Pa (Table I); density 7850 kg/m^3 is ASSUMED (steel; not given by the paper).
    # => EI = 2.690 N m^2, mass_per_length = 0.7597 kg/m.  Length 0.3493 m (Table I).
    - {length: 0.3493, E: 2.0684e11, density: 7850.0, section: {width: 0.0762, thickness: 0.00127}, modes: 2}
    # Link 2: 0.0381 m x 0.000889 m => EI = 0.4614 N m^2, mass_per_length = 0.2659 kg/m. Length 0.2975 m.
    - {length: 0.2975, E: 2.0684e11, density: 7850.0, section: {width: 0.0381, thickness: 0.000889}, modes: 2}
  hubs:
    # Inertia seen at each joint = gear_ratio^2 x rotor inertia + drive inertia (Table I):
    #   joint 1: 100^2 x 6.28e-6 + 7.361e-4 = 0.063536 kg m^2;  joint 2: 50^2 x 1.03e-6 + 444.55e-6 = 0.0030196.
    # Hub 1's mass does not enter the planar dynamics.
    - {mass: 0.0, inertia: 0.063536}
    # Hub 2 (motor 2 and its clamp at the tip of link 1): Quanser's stage-1 end-effector mass 1.578 kg
    # includes link 2 (0.0791 kg) and its end-effector (0.157 kg); the rest, 1.3419 kg, is hub 2.
    - {mass: 1.3419, inertia: 0.0030196}
  # Nominal tip body = Quanser's link-2 end-effector, 0.157 kg, taken as a point mass (inertia ASSUMED 0).
  # Table I's "link inertias" 0.17043 and 0.0064387 kg m^2 are the lumped end-effector inertias of
  # Quanser's two-inertia model, not beam inertias, and are deliberately not used.
  payload: {mass: 0.157, inertia: 0.0}
  damping: {modal_zeta: 0.0, joint_viscous: [0.0, 0.0]}   # the paper's eq. (1) has no damping
  # Torque limit = gear ratio x torque constant x efficiency x max current: 8.925 N m and 0.8775 N m.
  # Efficiency 0.75 and 1 A maximum current are ASSUMED (Quanser-like), not in Table I.
  actuators: {gear_ratio: [100, 50], torque_constant: [0.119, 0.0234], max_current: [1.0, 1.0], efficiency: 0.75}
  joint_limits_deg: [90, 90]        # Table I: +/-90 deg
# Fig. 8's pick-up and release: the step values are not given; CHOSEN: a 0.2 kg load is picked up at
# t = 15 s (tip mass 0.157 -> 0.357 kg) and released at t = 35 s. Inertia scales with the mass (here 0).
# plant.payload is the payload until the first step; a step at t = 0 that differs is refused.
payload_schedule:
  - {t: 15.0, mass: 0.357}
  - {t: 35.0, mass: 0.157}
# flexarm's per-hold Dormand-Prince 5(4) (ARKODE's table) at rtol 1e-6, atol 1e-9: one step per 1 ms
# hold, metrics within 3e-6 of a BDF rtol 1e-10
# reference for the fixed-gain controllers (rl_modal's learner decisions make its error 4e-6 ... 2e-4
# from one rounding change to the next), 0.4-0.6x the time of ARKODE's own dopri5 at the same tolerance
# (bench_simulation, docs/MODEL.md "Simulation cost").
simulation: {t_end: 50.0, control_period: 0.001, rtol: 1.0e-6, atol: 1.0e-9, output_period: 0.01, method: hold_dp5}
# Eq. (25): theta_d1 = theta_d2 = 10 sin(0.05 t); "10" must be degrees (10 rad would leave +-90 deg).
trajectory: {type: sine, amplitude_deg: [10, 10], omega: [0.05, 0.05]}
# The paper's three controllers (docs/PAPER_REPRODUCTION.md explains every choice).
controllers:
  # Computed torque, eq. (2), on the nominal model's joint rows with the deflection accelerations
  # eliminated; acceleration-level gains, Table II: Kp = Kd = 100 ("approx."), no integral action given.
  ct_pid: {kp: [100, 100], ki: [0, 0], kd: [100, 100]}
  # Slotine-Li, eqs. (4)-(7), adapting the payload mass. Table II's "50": lambda = 1 /s and
  # kd = 50 /s (K_D = kd M(q0)), i.e. acceleration-level Kp = Kd = 50.
  adaptive: {lambda: [1, 1], kd: [50, 50], gamma: [50, 0]}
  # Actor-critic RL, Section IV: Q = R = I, least-squares policy evaluation over 100-sample windows,
  # starting from Table II's 4.5 / 5.5, undiscounted (alpha = 0; the paper's gamma = 0.98 per 1 ms
  # sample would be alpha = 20.2 /s).
  rl: {period: 0.01, Q: [1, 1, 1, 1], R: [1, 1], discount_rate: 0.0, evaluation: least_squares, window: 100,
       gradient_gain: 100, K0: {kp: [4.5, 4.5], kd: [5.5, 5.5]}, probing_std: 0.5, max_iterations: 0, converge_tol: 1.0e-3}
  # A plain joint PD (torque-level gains) within joint 2's 1 ms sampled-data limit (docs/MODEL.md).
  pd: {kp: [8.0, 0.5], kd: [3.0, 0.2]}
  # The LQR on the modal state (12 states), designed on the 1 ms ZOH linearisation at rest at the
  # nominal payload, cost integrated over the hold; vibration weights by Bryson's rule: 0.5 deg joint
  # error, 0.01 rad/s, 20 um tip deflection, 2 mm/s tip rate, 10 % of the torque limits (chosen by
  # measurement: the lowest tip vibration of all controllers with the best joint tracking we found, docs/LEARNING.md).
  lqr: {weights: vibration, scales: {joint_angle_deg: 0.5, tip_deflection: 2.0e-5, tip_rate: 0.002}}
  # The same cost learned online on the true modal state (rl_modal: docs/LEARNING.md), starting from the
  # LQR above (K0: lqr) so that what it does in this scenario is the paper's claim, adapting to the
  # payload: every 0.5 s it identifies (Ad, Bd) from the last 3 s by least squares, solves the DARE,
  # and switches the gain in if that is safe and significant. Probing (input design, by measurement:
  # docs/LEARNING.md "The main job's probe"): 0.05 % of joint 1's torque limit and 0.015 % of joint 2's,
  # through a 1 Hz first-order low-pass — white probing of 0.2 % learned no better, shook link 2's tip
  # more and, by keeping the 38-52 Hz modes ringing, made the integrator take two steps per hold.
  # Learning from the joint PD instead (K0: pd) is the test LearnsTheArmsDare... and in the docs. On the
  # Kalman filter's estimate (state: estimate, problems/paper_sensors.yaml) it is noise-limited.
  rl_modal: {learner: identify_dare, window: 3.0, update_period: 0.5, probing: 0.0005, probing_cutoff_hz: 1.0,
             probing_weights: [1, 0.3],
             K0: lqr, state: true, instruments: regressors}
# Every controller of the main job sees the true state, as the paper's do (a like-for-like comparison).
# problems/paper_sensors.yaml runs lqr and rl_modal from encoders and root strain gauges through the
# Kalman filter instead (the default of the `sensors` key: the Quanser rig).
sensors: {estimator: ideal}
run: {controllers: [ct_pid, adaptive, rl, lqr, rl_modal]}
