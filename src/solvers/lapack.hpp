#pragma once
// Private adapter: LAPACK (OpenBLAS's build) for what Eigen lacks — the *ordered* real Schur and
// generalized Schur (QZ) decompositions, and the triangular Sylvester solver.
#include <string>

#include "flexarm/core/types.hpp"

namespace flexarm::solvers {

/// LAPACK's complaint about an argument (its XERBLA, e.g. "DGEBAL: parameter 3 had an illegal value",
/// typically a NaN or an overflow reaching a routine), recorded on this thread since the last call and
/// cleared; empty when none. flexarm defines XERBLA itself (src/solvers/lapack.cpp), so the message is
/// never printed on stdout (where OpenBLAS's would break --json) but reported in a result's message.
std::string take_lapack_error();

/// Which eigenvalues an ordered decomposition moves to the top-left block.
enum class Select {
  kNone,               ///< no ordering
  kOpenLeftHalfPlane,  ///< Re(lambda) < 0
  kOpenUnitDisk,       ///< |lambda| < 1
  kClearlyDecayingContinuous,  ///< Re(lambda) < -1e-10 (1 + |lambda|): the stabilisability test's margin
  kClearlyDecayingDiscrete,    ///< |lambda| < 1 - 1e-10
};

/// A = U T U^T, T quasi-triangular, the selected eigenvalues first (dgees). On return A holds T.
/// @return LAPACK's INFO (0 ok); `selected` = how many eigenvalues satisfy the selection.
int real_schur(Mat& A, Mat& U, Vec& wr, Vec& wi, Select sel, int& selected);

/// (A, B) = (Q S Z^T, Q T Z^T), the selected generalized eigenvalues first (dgges). On return A, B hold
/// S, T; Z the right Schur vectors. Eigenvalue j is (alphar + i alphai) / beta.
int generalized_schur(Mat& A, Mat& B, Mat& Q, Mat& Z, Vec& alphar, Vec& alphai, Vec& beta, Select sel,
                      int& selected);

/// Eigenvalues of a general real matrix (dgeev, no eigenvectors): blocked Hessenberg QR, several times
/// faster than Eigen's EigenSolver above n ~ 20. @return LAPACK's INFO.
int eigenvalues(const Mat& A, Vec& wr, Vec& wi);

/// Solves op(T1) X + sign X op(T2) = scale C for quasi-triangular T1, T2 (dtrsyl); C is overwritten by X.
int triangular_sylvester(bool transpose_t1, bool transpose_t2, int sign, const Mat& T1, const Mat& T2, Mat& C,
                         double& scale);

}  // namespace flexarm::solvers
