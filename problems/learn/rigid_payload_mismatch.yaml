# As tlfm_payload_mismatch.yaml on the rigid arm of ../paper.yaml's RL test configuration
# (modes: 0 per link): the error dynamics are then close to linear and the learned gain matches the
# identified model's.
name: rigid_payload_mismatch
tlfm:
  problem: rigid_arm.yaml
  payload_mass: 0.357
  duration: 20
  period: 0.01
  probing_std: 0.5
