plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
  actuators: {gear_ratio: [100, 50], torque_constant: [0.1, 0.02], max_current: [1.0e300, 1.0], efficiency: 0.75}
