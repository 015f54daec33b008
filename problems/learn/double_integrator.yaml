# The paper's joint error dynamics (two double integrators, x = [e1, e2, de1, de2], Q = R = I) as a
# learning problem: every learner, checked against the CARE (Kp = 1, Kd = sqrt 3 per joint) or, for the
# discrete-time learners, against the DARE of the plant sampled at 1 ms with cost sum (x'Qx + u'Ru) dt.
# flexarm learn problems/learn/double_integrator.yaml
name: double_integrator
time_domain: continuous
A: [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0]]
B: [[0, 0], [0, 0], [1, 0], [0, 1]]
Q: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
R: [[1, 0], [0, 1]]
initial_gain_K0: [[4.5, 0, 5.5, 0], [0, 4.5, 0, 5.5]]   # Table II's gains as the stabilising start
x0: [1, 1, 0, 0]
sample_time: 0.001
learn:
  algorithms: [off-policy, irl, q-learning, ls-pi, rls-pi]
  seed: 1
