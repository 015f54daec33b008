#pragma once
/// @file The frequency response from data: Welch's averaged H1 estimate (or the ETFE of the whole record)
/// of a multi-input system, with the multiple coherence of each output and confidence bounds.
///
/// Segments of L samples (overlap, window, each segment's mean removed) give the DFTs U_k(f), Y_k(f);
///   S_uu = Σ U_k U_kᴴ,  S_yu = Σ Y_k U_kᴴ,  H(f) = S_yu S_uu⁻¹  (ny × nu),
///   γ²_i(f) = S_yu,i S_uu⁻¹ S_yu,iᴴ / S_yy,ii   (the share of output i's power the inputs explain linearly).
/// The normalised random error of |H_ij| (Bendat & Piersol: the residual spectrum S_nn,i = (1 − γ²_i) S_yy,ii
/// over the input's conditioned power) is ε_ij = √(S_nn,i [S_uu⁻¹]_jj / (2 (n_d − q + 1) |H_ij|²)), q the inputs
/// that excite the frequency, n_d the number of segments; for one input √((1 − γ²) / (2 n_d γ²)): 95 % bounds
/// |H|(1 ± 1.96 ε) and the phase ± 1.96 ε rad, meaningful where 1.96 ε < 0.5 (a coherence well above its
/// bias floor 1/n_d; below, |H| is noise and biased upward). On white noise through a resonance they
/// cover the true |H| at 92 % of such frequencies (experiment_test: overlapped segments are not independent). The DFT is Eigen's (unsupported/Eigen/FFT, kissfft).
/// At each frequency only the inputs that excite it enter (power above 1e-10 of their largest: a
/// multisine's lines, a PRBS's nulls); the others' columns are NaN, and so is every column where the
/// inputs that excite it are not independent over the segments (the smallest eigenvalue of their
/// correlation matrix below 0.1 of the largest, for two inputs a mutual coherence above 0.67: a single
/// segment of several inputs, delayed copies of one signal within a segment, or a feedback torque that
/// follows the excited one in a closed loop). The bounds are the random error only: the leakage of a
/// non-stationary input (a chirp through a resonance) and nonlinearity are biases they do not show.
/// The ETFE (method etfe) is one segment, the whole record: no averaging, so no coherence (NaN) and no
/// bounds; with a rectangular window over whole periods of a multisine it is exact at the lines.
#include <string>
#include <vector>

#include "flexarm/analysis/linear_system.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm {

enum class FrfMethod { kWelch, kEtfe };
enum class FrfWindow { kHann, kRectangular };
const char* to_string(FrfMethod m);
const char* to_string(FrfWindow w);
bool parse_frf_method(const std::string& name, FrfMethod& out);
bool parse_frf_window(const std::string& name, FrfWindow& out);

struct FrfOptions {
  FrfMethod method{FrfMethod::kWelch};
  FrfWindow window{FrfWindow::kHann};
  long segment{0};        ///< samples per segment; 0: the largest power of two with 16 half-overlapped segments
  double overlap{0.5};    ///< fraction of a segment, in [0, 1)
  double confidence_z{1.96};  ///< the bounds' multiple of ε (1.96: 95 %)
  /// Empty if the options fit a record of `samples` samples and `inputs` inputs, else the option and why.
  std::string invalid_reason(long samples, int inputs) const;
};

struct FrfEstimate {
  std::vector<double> frequency_hz;  ///< k / (L dt), k = 1 .. L/2 (DC left out)
  std::vector<CMat> H;               ///< per frequency, ny × nu (NaN columns: inputs that do not excite it)
  Mat coherence;                     ///< frequencies × ny: multiple coherence γ² (NaN for the ETFE)
  std::vector<Mat> relative_error;   ///< per frequency, ny × nu: ε of |H_ij| (NaN for the ETFE)
  long segment{0}, segments{0};      ///< L and n_d
  double confidence_z{1.96};         ///< the options' multiple of ε for the bounds
  double dt{0.0};
};

/// The estimate from inputs u (samples × nu) and outputs y (samples × ny) sampled every dt.
/// @throws InputError with invalid_reason() for options that do not fit, or for sizes that disagree.
FrfEstimate estimate_frf(const Mat& u, const Mat& y, double dt, const FrfOptions& options);

/// 20 log10 |h| and the phase in degrees in (−180, 180].
double magnitude_db(Complex h);
double phase_deg(Complex h);

}  // namespace flexarm
