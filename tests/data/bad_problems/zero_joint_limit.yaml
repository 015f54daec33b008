plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
  joint_limits_deg: [90, 0]
