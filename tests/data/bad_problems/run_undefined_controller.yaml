plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
controllers:
  pd: {kp: [1, 1], kd: [1, 1]}
run: {controllers: [pd, rl]}
