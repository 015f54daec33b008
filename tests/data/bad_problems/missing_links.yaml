plant:
  hubs:
    - {mass: 0.0, inertia: 0.1}
    - {mass: 1.0, inertia: 0.1}
