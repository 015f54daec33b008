plant:
  links:
    - {length: 0.5, E: 2.0e11, density: 7850.0, section: {width: 0.02, thickness: 1.0e-300}, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
