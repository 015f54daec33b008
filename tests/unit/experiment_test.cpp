// Experiment design and the frequency response from data: the excitation signals against their
// defining properties (m-sequence period and autocorrelation, chirp derivatives, multisine lines and
// RMS) and the FRF estimate against closed forms (a sampled resonance's exact response, the coherence
// of a noisy output, the bounds' coverage, two inputs on interleaved lines).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <unsupported/Eigen/FFT>

#include "flexarm/analysis/frf.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/simulation/excitation.hpp"

namespace flexarm {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A spec of this type, amplitude per joint and band [Hz].
ExcitationSpec spec(ExcitationType type, std::array<double, 2> amplitude, std::array<double, 2> band_hz) {
  ExcitationSpec s;
  s.type = type;
  s.amplitude = amplitude;
  s.band_hz = band_hz;
  return s;
}

TEST(Excitation, MSequenceIsMaximalWithTwoValuedAutocorrelation) {
  for (int n = ExcitationSpec::kMinOrder; n <= ExcitationSpec::kMaxOrder; ++n) {
    const auto s = m_sequence(n, 1);
    const long N = (1L << n) - 1;
    ASSERT_EQ(static_cast<long>(s.size()), N) << n;
    long ones = 0;
    for (auto b : s) ones += b > 0;
    EXPECT_EQ(ones, 1L << (n - 1)) << "order " << n;
    // Circular autocorrelation -1 at every lag but 0 (all lags up to order 10, a sample beyond).
    std::vector<long> lags;
    if (n <= 10)
      for (long l = 1; l < N; ++l) lags.push_back(l);
    else
      lags = {1, 2, 3, N / 3, N / 2, N - 1};
    for (long lag : lags) {
      long c = 0;
      for (long i = 0; i < N; ++i) c += s[static_cast<size_t>(i)] * s[static_cast<size_t>((i + lag) % N)];
      ASSERT_EQ(c, -1) << "order " << n << " lag " << lag;
    }
  }
  // Another start is the same sequence, shifted.
  const auto a = m_sequence(9, 1), b = m_sequence(9, 77);
  bool found = false;
  for (size_t shift = 0; shift < a.size() && !found; ++shift) {
    bool same = true;
    for (size_t i = 0; i < a.size() && same; ++i) same = a[(i + shift) % a.size()] == b[i];
    found = same;
  }
  EXPECT_TRUE(found);
  EXPECT_THROW(m_sequence(2, 1), InputError);
  EXPECT_THROW(m_sequence(8, 0), InputError);
}

TEST(Excitation, PrbsIsHeldPerClockShiftedPerJointAndZeroOutsideItsWindow) {
  ExcitationSpec s;
  s.type = ExcitationType::kPrbs;
  s.amplitude = {0.3, 0.02};
  s.order = 7;
  s.clock_period = 0.003;
  s.t_start = 1.0;
  s.duration = 2.0;
  s.seed = 11;
  const Excitation e(s, 0.001, 10.0);
  EXPECT_EQ(e.value(0.999), Vec2::Zero());
  EXPECT_EQ(e.value(3.0), Vec2::Zero());
  const double dt = 0.001;
  for (int k = 0; k < 600; ++k) {  // held over each 3 ms clock, +-a
    const double t = 1.0 + k * dt;
    EXPECT_EQ(e.value(t), e.value(1.0 + (k / 3) * 0.003)) << t;
    EXPECT_DOUBLE_EQ(std::abs(e.value(t)(0)), 0.3);
    EXPECT_DOUBLE_EQ(std::abs(e.value(t)(1)), 0.02);
  }
  // The joints over a full period: cross-correlation -1/N (normalised), as good as uncorrelated.
  const long N = 127;
  double c = 0;
  for (long k = 0; k < N; ++k) {
    const Vec2 v = e.value(1.0 + (static_cast<double>(k) + 0.5) * 0.003);
    c += v(0) * v(1) / (0.3 * 0.02);
  }
  EXPECT_NEAR(c, -1.0, 1e-9);
  // The seed picks the start: another seed, another shift of the same sequence.
  s.seed = 12;
  const Excitation f(s, 0.001, 10.0);
  bool differs = false;
  for (int k = 0; k < 127 && !differs; ++k) differs = f.value(1.0 + (k + 0.5) * 0.003) != e.value(1.0 + (k + 0.5) * 0.003);
  EXPECT_TRUE(differs);
}

TEST(Excitation, ChirpSweepsItsBandWithConsistentDerivatives) {
  ExcitationSpec s = spec(ExcitationType::kChirp, {2.0, 1.0}, {0.5, 20.0});
  s.duration = 8.0;
  const Excitation e(s, 0.001, 10.0);
  // Central differences of the value and of the first derivative.
  const double h = 1e-6;
  for (double t : {0.1, 1.3, 4.0, 7.2}) {
    const auto d = e.value_with_derivatives(t);
    EXPECT_NEAR((e.value(t + h)(0) - e.value(t - h)(0)) / (2 * h), d[1](0), 1e-5 * std::max(1.0, std::abs(d[1](0))));
    EXPECT_NEAR((e.value_with_derivatives(t + h)[1](0) - e.value_with_derivatives(t - h)[1](0)) / (2 * h), d[2](0),
                1e-4 * std::max(1.0, std::abs(d[2](0))));
    EXPECT_DOUBLE_EQ(d[0](1), d[0](0) / 2);
  }
  // Zero crossings: 2 per cycle, the cycles being the integral of f = f0 D (k - 1) / ln k, k = f1 / f0.
  int crossings = 0;
  for (double t = 0.0001; t < 8.0; t += 0.0001)
    crossings += (e.value(t)(0) > 0) != (e.value(t + 0.0001)(0) > 0);
  const double cycles = 0.5 * 8.0 * (40.0 - 1.0) / std::log(40.0);
  EXPECT_NEAR(crossings, 2 * cycles, 2.0);
  EXPECT_EQ(e.value(8.0), Vec2::Zero());
}

TEST(Excitation, MultisineHasInterleavedLinesInsideItsBandAndTheRmsOfASine) {
  ExcitationSpec s = spec(ExcitationType::kMultisine, {1.5, 0.5}, {1.0, 10.0});
  s.period = 2.0;
  s.seed = 5;
  const double dt = 0.001;
  const Excitation e(s, dt, 20.0);
  ASSERT_EQ(e.lines(0).size(), 10u);  // k / 2 Hz, k = 2 .. 20: 19 lines, alternately
  ASSERT_EQ(e.lines(1).size(), 9u);
  EXPECT_DOUBLE_EQ(e.lines(0).front(), 1.0);
  EXPECT_DOUBLE_EQ(e.lines(1).front(), 1.5);
  EXPECT_DOUBLE_EQ(e.lines(0).back(), 10.0);
  const int N = 2000;  // one period
  for (int j = 0; j < 2; ++j) {
    std::vector<double> x(N);
    double sq = 0;
    for (int k = 0; k < N; ++k) {
      x[static_cast<size_t>(k)] = e.value(k * dt)(j);
      sq += x[static_cast<size_t>(k)] * x[static_cast<size_t>(k)];
    }
    EXPECT_NEAR(std::sqrt(sq / N), s.amplitude[static_cast<size_t>(j)] / std::sqrt(2.0), 1e-12);
    Eigen::FFT<double> fft;
    std::vector<std::complex<double>> X;
    fft.fwd(X, x);
    const double line_amp = s.amplitude[static_cast<size_t>(j)] / std::sqrt(static_cast<double>(e.lines(j).size()));
    for (int k = 1; k < N / 2; ++k) {
      const double f = k / 2.0;
      const bool is_line = std::find(e.lines(j).begin(), e.lines(j).end(), f) != e.lines(j).end();
      EXPECT_NEAR(2.0 * std::abs(X[static_cast<size_t>(k)]) / N, is_line ? line_amp : 0.0, 1e-9) << "joint " << j << " " << f;
    }
  }
}

TEST(Excitation, InvalidSpecsNameTheirKey) {
  auto why = [](ExcitationSpec s) { return s.invalid_reason(0.001, 10.0); };
  ExcitationSpec s;
  s.type = ExcitationType::kChirp;
  s.amplitude = {1, 0};
  EXPECT_EQ(why(s), "");
  s.band_hz = {1, 600};
  EXPECT_EQ(why(s).rfind("band_hz: 600 Hz is above the Nyquist frequency 500 Hz", 0), 0u) << why(s);
  s.band_hz = {5, 1};
  EXPECT_EQ(why(s).rfind("band_hz:", 0), 0u);
  s.band_hz = {1, 10};
  s.amplitude = {0, 0};
  EXPECT_EQ(why(s).rfind("amplitude:", 0), 0u);
  s.amplitude = {1, 1};
  s.t_start = 10;
  EXPECT_EQ(why(s).rfind("t_start:", 0), 0u);
  s.t_start = 0;
  s.type = ExcitationType::kPrbs;
  s.clock_period = 0.0025;
  EXPECT_EQ(why(s).rfind("clock_period:", 0), 0u) << why(s);
  s.clock_period = 0.002;
  EXPECT_EQ(why(s), "");
  s.type = ExcitationType::kMultisine;
  s.band_hz = {0.01, 0.05};
  s.period = 10;
  EXPECT_EQ(why(s).rfind("period: no line", 0), 0u) << why(s);
  EXPECT_THROW(Excitation(s, 0.001, 10.0), InputError);
}

TEST(Excitation, OnTheReferenceItAddsDegreesWithItsDerivatives) {
  ExcitationSpec s = spec(ExcitationType::kChirp, {2.0, 0.0}, {0.2, 2.0});
  s.on = ExcitationTarget::kReference;
  auto e = std::make_shared<const Excitation>(s, 0.001, 10.0);
  auto base = std::make_shared<SineTrajectory>();
  const ExcitedReference r(base, e);
  for (double t : {0.5, 3.3}) {
    const auto d = e->value_with_derivatives(t);
    const JointReference b = base->at(t), x = r.at(t);
    EXPECT_NEAR(x.pos(0) - b.pos(0), d[0](0) * kPi / 180, 1e-15);
    EXPECT_NEAR(x.vel(0) - b.vel(0), d[1](0) * kPi / 180, 1e-14);
    EXPECT_NEAR(x.acc(0) - b.acc(0), d[2](0) * kPi / 180, 1e-12);
    EXPECT_EQ(x.pos(1), b.pos(1));
  }
}

/// A mass-spring-damper x'' + 2 zeta wn x' + wn^2 x = u, ZOH-sampled at dt; y = x.
struct Resonance {
  Mat Ad, Bd, C;
  Resonance(double fn, double zeta, double dt) {
    const double wn = 2 * kPi * fn;
    Mat A(2, 2), B(2, 1);
    A << 0, 1, -wn * wn, -2 * zeta * wn;
    B << 0, 1;
    zoh_discretize(A, B, dt, Ad, Bd);
    C = Mat::Zero(1, 2);
    C(0, 0) = 1;
  }
  Complex at(double f, double dt) const {
    const Complex z = std::exp(Complex(0, 2 * kPi * f * dt));
    const CMat G = C.cast<Complex>() * (z * CMat::Identity(2, 2) - Ad.cast<Complex>()).inverse() * Bd.cast<Complex>();
    return G(0, 0);
  }
  Vec run(const Vec& u) const {
    Vec y(u.size()), x = Vec::Zero(2);
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      y(k) = (C * x)(0);
      x = Ad * x + Bd * u(k);
    }
    return y;
  }
};

TEST(Frf, PeriodicPrbsGivesTheExactSampledResponseOfAResonance) {
  const double dt = 0.001;
  const Resonance sys(5.0, 0.2, dt);
  const auto bits = m_sequence(10, 3);
  const long P = static_cast<long>(bits.size()), periods = 20, skip = 6;  // 6 s of transient: e^-38
  Vec u(P * periods);
  for (long k = 0; k < u.size(); ++k) u(k) = bits[static_cast<size_t>(k % P)];
  const Vec y = sys.run(u);
  FrfOptions o;
  o.window = FrfWindow::kRectangular;
  o.segment = P;
  o.overlap = 0;
  const FrfEstimate e = estimate_frf(u.tail(P * (periods - skip)), y.tail(P * (periods - skip)), dt, o);
  ASSERT_EQ(e.segments, periods - skip);
  double worst = 0, worst_coh = 1;
  for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
    const Complex exact = sys.at(e.frequency_hz[k], dt);
    worst = std::max(worst, std::abs(e.H[k](0, 0) - exact) / std::abs(exact));
    worst_coh = std::min(worst_coh, e.coherence(static_cast<Eigen::Index>(k), 0));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(worst_coh, 1 - 1e-9);
  EXPECT_NEAR(e.frequency_hz.front(), 1.0 / (static_cast<double>(P) * dt), 1e-12);
}

TEST(Frf, CoherenceAndBoundsOfANoisyOutputFollowTheTheory) {
  const double dt = 0.001, sigma_u = 1.0, sigma_n = 3e-5;  // coherence 0.8 at DC to 0.01 at 100 Hz
  const Resonance sys(20.0, 0.05, dt);
  std::mt19937_64 g(7);
  std::normal_distribution<double> n01(0, 1);
  const long N = 1L << 18;
  Vec u(N);
  for (long k = 0; k < N; ++k) u(k) = sigma_u * n01(g);
  Vec y = sys.run(u);
  for (long k = 0; k < N; ++k) y(k) += sigma_n * n01(g);
  FrfOptions o;
  o.segment = 1024;
  const FrfEstimate e = estimate_frf(u, y, dt, o);
  EXPECT_GT(e.segments, 500);
  // White input and noise: gamma^2 = |G|^2 s_u^2 / (|G|^2 s_u^2 + s_n^2), at frequencies away from the
  // window's leakage at the resonance. Where the bounds are given (1.96 eps < 0.5; below that the
  // estimate is noise, biased upward) they cover the true |G| at about their 95 % (measured 92 %: the
  // half-overlapped segments are not independent).
  double sum_diff = 0;
  long counted = 0, covered = 0, bounded = 0;
  for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
    const double f = e.frequency_hz[k];
    const auto kk = static_cast<Eigen::Index>(k);
    const double G2 = std::norm(sys.at(f, dt));
    const double theory = G2 * sigma_u * sigma_u / (G2 * sigma_u * sigma_u + sigma_n * sigma_n);
    if (std::abs(f - 20.0) > 3.0) {
      sum_diff += e.coherence(kk, 0) - theory;
      ++counted;
      EXPECT_NEAR(e.coherence(kk, 0), theory, 0.08) << f;
    }
    const double eps = e.relative_error[k](0, 0);
    if (1.96 * eps < 0.5 && std::abs(f - 20.0) > 3.0) {
      ++bounded;
      covered += std::abs(std::abs(e.H[k](0, 0)) - std::sqrt(G2)) <= 1.96 * eps * std::abs(e.H[k](0, 0));
    }
  }
  EXPECT_LT(std::abs(sum_diff / static_cast<double>(counted)), 0.01);
  ASSERT_GT(bounded, 60);
  const double coverage = static_cast<double>(covered) / static_cast<double>(bounded);
  std::printf("bounds cover the true |G| at %ld of %ld frequencies (%.3f)\n", covered, bounded, coverage);
  EXPECT_GT(coverage, 0.88);
  EXPECT_LT(coverage, 0.995);
}

TEST(Frf, TwoInputsOnInterleavedMultisineLinesAreEachExactAtTheirLines) {
  const double dt = 0.001;
  const Resonance a(3.0, 0.3, dt), b(11.0, 0.3, dt);
  ExcitationSpec s = spec(ExcitationType::kMultisine, {1.0, 1.0}, {0.5, 40.0});
  s.period = 2.0;
  const Excitation x(s, dt, 40.0);
  const long P = 2000, periods = 12, skip = 4;
  Mat u(P * periods, 2);
  for (long k = 0; k < u.rows(); ++k) u.row(k) = x.value(static_cast<double>(k) * dt).transpose();
  // y1 = a u1 + b u2, y2 = b u1 (a 2 x 2 system with a zero entry).
  const Vec au1 = a.run(u.col(0)), bu2 = b.run(u.col(1)), bu1 = b.run(u.col(0));
  Mat y(u.rows(), 2);
  y.col(0) = au1 + bu2;
  y.col(1) = bu1;
  FrfOptions o;
  o.window = FrfWindow::kRectangular;
  o.segment = P;
  o.overlap = 0;
  const long n = P * (periods - skip);
  const FrfEstimate e = estimate_frf(u.bottomRows(n), y.bottomRows(n), dt, o);
  long lines = 0;
  for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
    const double f = e.frequency_hz[k];
    for (int j = 0; j < 2; ++j) {
      const bool line = std::find(x.lines(j).begin(), x.lines(j).end(), f) != x.lines(j).end();
      const Complex h0 = e.H[k](0, j), h1 = e.H[k](1, j);
      if (!line) {
        EXPECT_TRUE(std::isnan(h0.real())) << f << " input " << j;
        continue;
      }
      ++lines;
      const Complex g0 = j == 0 ? a.at(f, dt) : b.at(f, dt), g1 = j == 0 ? b.at(f, dt) : Complex(0, 0);
      EXPECT_LT(std::abs(h0 - g0), 1e-9 * std::abs(g0)) << f;
      EXPECT_LT(std::abs(h1 - g1), 1e-9 * std::abs(b.at(f, dt))) << f;
    }
  }
  EXPECT_EQ(lines, static_cast<long>(x.lines(0).size() + x.lines(1).size()));
}

TEST(Frf, TheEtfeOfOnePeriodIsExactAndHasNoCoherence) {
  const double dt = 0.001;
  const Resonance sys(7.0, 0.25, dt);
  ExcitationSpec s = spec(ExcitationType::kMultisine, {1.0, 0.0}, {1.0, 50.0});
  s.period = 1.0;
  const Excitation x(s, dt, 20.0);
  Vec u(10000);
  for (long k = 0; k < u.size(); ++k) u(k) = x.value(static_cast<double>(k) * dt)(0);
  const Vec y = sys.run(u);
  FrfOptions o;
  o.method = FrfMethod::kEtfe;
  o.window = FrfWindow::kRectangular;
  const FrfEstimate e = estimate_frf(u.tail(5000), y.tail(5000), dt, o);
  EXPECT_EQ(e.segments, 1);
  long lines = 0;
  for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
    EXPECT_TRUE(std::isnan(e.coherence(static_cast<Eigen::Index>(k), 0)));
    const double f = e.frequency_hz[k];
    if (std::find(x.lines(0).begin(), x.lines(0).end(), f) == x.lines(0).end()) continue;
    ++lines;
    EXPECT_LT(std::abs(e.H[k](0, 0) - sys.at(f, dt)) / std::abs(sys.at(f, dt)), 1e-9) << f;
  }
  EXPECT_EQ(lines, 50);
}

TEST(Frf, OptionsThatDoNotFitTheRecordNameTheOption) {
  FrfOptions o;
  o.segment = 5000;
  EXPECT_EQ(o.invalid_reason(4000, 1).rfind("segment:", 0), 0u);
  o.segment = 2500;  // 2 half-overlapped segments: 3 are needed for 2 inputs
  EXPECT_EQ(o.invalid_reason(4000, 2).rfind("segment:", 0), 0u) << o.invalid_reason(4000, 2);
  EXPECT_EQ(o.invalid_reason(4000, 1), "");
  o.segment = 0;
  o.overlap = 1.0;
  EXPECT_EQ(o.invalid_reason(4000, 1).rfind("overlap:", 0), 0u);
  EXPECT_THROW(estimate_frf(Mat::Zero(100, 1), Mat::Zero(99, 1), 0.001, FrfOptions{}), InputError);
}

}  // namespace
}  // namespace flexarm
