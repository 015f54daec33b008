#pragma once
/// @file Output-error fit of the modal model (identification/modal_model.hpp) with Ceres: minimise
/// sum_t ||y(t) - yhat(t)||^2 of the free-run simulation from the estimated x0, over every modal
/// parameter, exact derivatives by automatic differentiation (Ceres Jets), Levenberg–Marquardt.
/// The formal covariance is sigma^2 (J^T J)^-1 with sigma^2 = SSR / (residuals - parameters), from the
/// Jacobian at the solution (column-scaled, QR, SVD; refused below a scaled reciprocal condition of
/// 1e-10): valid only for independent N(0, sigma^2) output errors, which a real record seldom has.
#include <cmath>
#include <string>
#include <vector>

#include "flexarm/identification/modal_model.hpp"

namespace flexarm {

/// One uniformly sampled piece of a record (a segment): its own initial state.
struct Experiment {
  Mat u, y;
};

struct ModalFitOptions {
  int max_iterations{500};
  double function_tolerance{1e-14};
  bool covariance{true};
};

struct ModalFit {
  bool converged{false};
  std::string message;    ///< Ceres' termination in words
  Vec theta;              ///< fitted parameters (layout of modal_model.hpp; x0 of experiment 0)
  std::vector<Vec> extra_x0;  ///< initial states of experiments 1, 2, ...
  Mat covariance;         ///< of theta, scaled by sigma^2; empty when the Jacobian is rank deficient
  std::string covariance_note;
  double scaled_condition{NAN};  ///< of the column-scaled Jacobian at the solution
  Vec null_direction;     ///< when rank deficient: the parameter combination the data do not determine
  double sigma{0.0};      ///< residual standard deviation
  double cost{0.0};       ///< 0.5 SSR
  int iterations{0};
  double time_s{0.0};
};

/// u: N x m, y: N x p on the estimation segment; theta0 e.g. from state_space_to_modal(po_moesp(...)).
ModalFit fit_modal_output_error(const ModalLayout& layout, const Mat& u, const Mat& y, const Vec& theta0,
                                const ModalFitOptions& options = {});
/// Several experiments (segments) sharing the model, each with its own x0 (extra_x0 starts experiments
/// 1, 2, ...; zero if missing). The covariance is that of theta, the extra initial states marginalised.
ModalFit fit_modal_output_error(const ModalLayout& layout, const std::vector<Experiment>& experiments,
                                const Vec& theta0, const std::vector<Vec>& extra_x0,
                                const ModalFitOptions& options = {});

}  // namespace flexarm
