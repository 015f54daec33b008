# problems/learn/tlfm_modal.yaml through the sensors: the arm of ../paper_sensors.yaml at rest, carrying
# 0.357 kg, under its joint PD plus 10 % probing, 20 s at 1 ms, learning from the Kalman filter's
# estimate (encoders and root strain gauges). Measured: plain least-squares Q-learning on the estimates
# does not converge (H_uu indefinite at the second iteration; docs/LEARNING.md) — the noise the filter
# leaves in 12 states enters the 105-term quadratic regression as bias. Kept as the honest example.
name: tlfm_modal_kalman
tlfm_modal:
  problem: ../paper_sensors.yaml
  payload_mass: 0.357
  duration: 20.0
  probing: 0.1
  state: estimate
learn:
  seed: 1
