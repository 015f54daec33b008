# Q-learning on the flexible arm's modal state (12 states: joint angles, modal deflections and their
# rates): the arm of ../paper.yaml at rest, carrying the picked-up 0.357 kg, under its joint PD
# (controllers.pd as a 2 x 12 gain) plus 2 % probing, 5 s at 1 ms, the true state. The learned K and P
# are checked against the DARE of the physics' sampled linearisation (cost of controllers.lqr, Q T,
# R T, in its scaled coordinates) and of the model identified from the same data, and every iterate
# against Hewer's on both (docs/LEARNING.md).
name: tlfm_modal
tlfm_modal:
  problem: ../paper.yaml
  payload_mass: 0.357
  duration: 5.0
  probing: 0.02
  state: "true"
learn:
  seed: 1
