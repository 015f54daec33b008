# De Luca & Siciliano (1991), "Closed-form dynamic model of planar multilink lightweight robots",
# numerical example: two equal links, rho = 0.2 kg/m, l = 0.5 m, EI = 1 N m^2, mh2 = 1 kg,
# Jh1 = Jh2 = 0.1 kg m^2, mp = 0.1 kg, Jp = 0.0005 kg m^2. Its clamped-mass frequencies are
# 0.48, 1.80 Hz (link 1) and 2.18, 15.91 Hz (link 2); `flexarm model` reproduces them.
# This file: the same arm with the inertia matrix of their published closed form (the linearised E1
# kept inside the positions), to compare with results built on it (docs/MODEL.md, "Which expansion").
name: deluca_siciliano_literal
plant:
  links:
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
    - {length: 0.5, mass_per_length: 0.2, EI: 1.0, modes: 2}
  hubs:
    - {mass: 0.0, inertia: 0.1}
    - {mass: 1.0, inertia: 0.1}
  payload: {mass: 0.1, inertia: 0.0005}
  inertia_expansion: de_luca_siciliano
simulation: {t_end: 5.0, control_period: 0.001, rtol: 1.0e-8, atol: 1.0e-10, output_period: 0.01}
run: {controllers: [none]}
