# Q-learning on the TLFM's joint error dynamics: the arm of ../paper.yaml carries the paper's heavy
# payload (0.357 kg) while the RL controller's feedback-linearising inner loop assumes the nominal
# 0.157 kg. The outer loop is frozen at the paper's K0 (Kp 4.5, Kd 5.5) plus probing; the learned gain
# is compared with the DARE of the nominal double integrator and of (A, B) identified from the same data.
# Expected: exit 3, status max_iterations — a negative result, shipped on purpose. The paper's learner on
# the flexible arm's joint error does not converge (|K - K*| / |K*| stays ~0.7: the error dynamics are not
# the double integrator it assumes; docs/LEARNING.md).
name: tlfm_payload_mismatch
tlfm:
  problem: ../paper.yaml
  payload_mass: 0.357
  duration: 20
  period: 0.01
  probing_std: 0.5
learn:
  seed: 1
