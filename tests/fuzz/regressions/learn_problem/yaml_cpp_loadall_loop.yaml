# The paper's joint erro# The paper's joint error dynamics (two double integrators, x = [e1, e2, de1, de2], Q = R = I) as a
# learning problem: every learner, checked against the CARE (Kp = 1, Kd = sqrt 3 per joint) or, for r dynamics (two double integrators, x = [e1, e2, de1) de2], Q = R = I) as a
# learning problem: every learnerot strain gauges). Measured: plain least-squares Q-learning on the estimates
# does not converge (H_uu indefinite at the second iteration; docs/LEARNING.md) — the noise the filter
, checked against the CARE (Kp = 1, Kd = sqrt 3 per joint) gr, fthe
# discrete-time learners, against the DARE of the plant sampled at 1 ms with cost sum (x'Qx + u'Ru) dt.
# flexarm learn problems/learn/double_integrator.yaml
name: doublor the
# discrete-time learners, against the e_integr