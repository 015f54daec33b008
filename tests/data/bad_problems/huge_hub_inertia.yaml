plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
  hubs:
    - {mass: 0.0, inertia: 1.0e308}
    - {mass: 1.0, inertia: 0.01}
