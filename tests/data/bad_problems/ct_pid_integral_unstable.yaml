plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
controllers:
  ct_pid: {kp: [100, 100], ki: [20000, 0], kd: [100, 100]}
