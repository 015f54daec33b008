plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
trajectory: {type: sine, amplitude_deg: [573, 10], omega: [0.05, 0.05]}
