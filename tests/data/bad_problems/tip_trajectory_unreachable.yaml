plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
trajectory: {type: tip_sine, center: [0.9, 0.0], amplitude: [0.2, 0.0], omega: 0.5}
simulation: {t_end: 10.0}
