#pragma once
/// @file The ARE as an optimisation problem, solved by Ipopt (the independent second route to P*).
///
/// P-form: maximise tr(P) subject to ARE(P) = 0 (the n(n+1)/2 entries of the upper triangle), over
/// symmetric P, started from the Lyapunov / Stein solution of a stabilising K0 (given, or 0 for a
/// stable A, or Bass's gain in continuous time). The stabilising solution is the maximal solution of
/// the ARE, hence the trace objective. Exact first and second derivatives:
///   continuous: dF[E] = Ac^T E + E Ac,  d2F[E1, E2] = -(E1 G E2 + E2 G E1),  Ac = A - G P (S folded in);
///   discrete:   dF[E] = Ac^T E Ac - E,  d2F[E1, E2] = -(Ac^T E1 B W^-1 B^T E2 Ac + (1 <-> 2)),
///               Ac = A - B K, W = R + B^T P B.
/// The result is certified like the direct methods (residual in long double, stabilising closed loop).
/// Dense derivatives: meant for n <= 12 (refused above 40).
#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

RiccatiResult solve_lqr_ipopt(const RiccatiProblem& problem, const RiccatiOptions& options = {});

}  // namespace flexarm
