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
/// The result is certified like the direct methods (residual in double-double, stabilising closed loop).
///
/// Gain form: minimise tr(P Sigma0) (Sigma0 = I) over the gain K and a lower-triangular L with P = L L^T,
/// subject to the closed-loop Lyapunov / Stein equation of K (n(n+1)/2 equalities), started from
/// (K0, chol P0). With Q - S R^-1 S^T > 0, P >= 0 on that equation means a stabilising K, so the
/// minimum is the LQR gain; P = L L^T is what keeps the problem bounded (with P free, min tr P s.t.
/// Lyapunov(K, P) = 0 is unbounded below and Ipopt walks to non-stabilising K). X = L L^T is then
/// certified against the ARE itself.
///
/// Dense derivatives: meant for n <= 12 (refused above 40).
#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

enum class IpoptForm { kP, kGain };

RiccatiResult solve_lqr_ipopt(const RiccatiProblem& problem, const RiccatiOptions& options = {},
                              IpoptForm form = IpoptForm::kP);

}  // namespace flexarm
