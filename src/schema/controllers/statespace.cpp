// controllers.statespace of a problem file: a user's discrete compensator on sensor readings, with
// optional notches. Listed in src/schema/controller_registry.cpp.
#include <algorithm>

#include <fmt/format.h>

#include "flexarm/control/statespace_controller.hpp"
#include "flexarm/core/error.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& g = p.controllers.statespace;
  s.expect_map({"measurements", "A", "B", "C", "D", "notch"});
  g = {};
  if (s.has("measurements")) {
    const YamlReader m = s.child("measurements");
    m.expect_sequence();
    for (size_t i = 0; i < m.size(); ++i) g.measurements.push_back(m.item(i).as_string());
  }
  auto matrix = [&](const char* key) { return s.has(key) && s.child(key).size() > 0 ? s.get_matrix(key) : Mat(); };
  g.A = matrix("A");
  g.B = matrix("B");
  g.C = matrix("C");
  if (!s.has("D")) s.fail("needs D (2 x the number of measurements; A, B, C may be left out for a static law)");
  g.D = s.get_matrix("D");
  const auto n = g.A.rows(), p_ = g.D.cols();
  if (g.A.cols() != n || g.B.rows() != n || (n > 0 && g.B.cols() != p_) || g.C.cols() != n || (n > 0 && g.C.rows() != 2) ||
      g.D.rows() != 2)
    s.fail(fmt::format("A {}x{}, B {}x{}, C {}x{}, D {}x{} do not fit: A n x n, B n x p, C 2 x n, D 2 x p (p readings)",
                       g.A.rows(), g.A.cols(), g.B.rows(), g.B.cols(), g.C.rows(), g.C.cols(), g.D.rows(), g.D.cols()));
  if (n == 0) {
    g.A = Mat::Zero(0, 0);
    g.B = Mat::Zero(0, p_);
    g.C = Mat::Zero(2, 0);
  }
  if (!(g.A.allFinite() && g.B.allFinite() && g.C.allFinite() && g.D.allFinite())) s.fail("has a value that is not finite");
  if (s.has("notch")) {
    const YamlReader list = s.child("notch");
    auto one = [&](const YamlReader& r) {
      r.expect_map({"frequency_hz", "damping"});
      StateSpaceSpec::Notch nt;
      nt.frequency_hz = positive(r, "frequency_hz");
      nt.damping = positive(r, "damping", nt.damping);
      if (nt.frequency_hz >= 0.5 / p.simulation.control_period)
        r.child("frequency_hz").fail(fmt::format("{} Hz is not below the Nyquist frequency {} Hz", nt.frequency_hz,
                                                 0.5 / p.simulation.control_period));
      g.notches.push_back(nt);
    };
    if (list.is_sequence())
      for (size_t i = 0; i < list.size(); ++i) one(list.item(i));
    else
      one(list);
  }
}

YAML::Node write(const Problem& p) {
  const auto& g = p.controllers.statespace;
  YAML::Node n;
  if (!g.measurements.empty()) n["measurements"] = seq(g.measurements);
  if (g.A.rows() > 0) {
    n["A"] = rows(g.A);
    n["B"] = rows(g.B);
    n["C"] = rows(g.C);
  }
  n["D"] = rows(g.D);
  for (const auto& nt : g.notches) {
    YAML::Node x;
    x["frequency_hz"] = nt.frequency_hz;
    x["damping"] = nt.damping;
    x.SetStyle(YAML::EmitterStyle::Flow);
    n["notch"].push_back(x);
  }
  return n;
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  const auto& g = p.controllers.statespace;
  SensorModel all;
  try {
    all = make_sensor_model(model, p.sensors);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: controllers.statespace reads the sensors: {}", p.source, e.what()));
  }
  // The chosen readings, in the order given.
  SensorModel r;
  const std::vector<std::string> names = g.measurements.empty() ? all.names : g.measurements;
  r.C.resize(static_cast<Eigen::Index>(names.size()), all.C.cols());
  r.noise_std.resize(static_cast<Eigen::Index>(names.size()));
  r.resolution.resize(static_cast<Eigen::Index>(names.size()));
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(all.names.begin(), all.names.end(), names[i]);
    if (it == all.names.end())
      throw InputError(fmt::format("{}: controllers.statespace.measurements: '{}' is not a reading of the sensors (they "
                                   "read: {})",
                                   p.source, names[i], fmt::join(all.names, ", ")));
    const auto k = static_cast<Eigen::Index>(it - all.names.begin());
    const auto ii = static_cast<Eigen::Index>(i);
    r.C.row(ii) = all.C.row(k);
    r.noise_std(ii) = all.noise_std(k);
    r.resolution(ii) = all.resolution(k);
    r.names.push_back(names[i]);
  }
  if (g.D.cols() != r.size())
    throw InputError(fmt::format("{}: controllers.statespace: D has {} columns for {} reading(s) ({})", p.source, g.D.cols(),
                                 r.size(), fmt::join(r.names, ", ")));
  DiscreteSystem law{g.A, g.B, g.C, g.D};
  for (const auto& nt : g.notches) {
    const DiscreteSystem one = tustin_notch(nt.frequency_hz, nt.damping, p.simulation.control_period);
    DiscreteSystem both;  // the same notch on each torque
    both.A = Mat::Zero(4, 4);
    both.A.topLeftCorner(2, 2) = one.A;
    both.A.bottomRightCorner(2, 2) = one.A;
    both.B = Mat::Zero(4, 2);
    both.B.block(0, 0, 2, 1) = one.B;
    both.B.block(2, 1, 2, 1) = one.B;
    both.C = Mat::Zero(2, 4);
    both.C.block(0, 0, 1, 2) = one.C;
    both.C.block(1, 2, 1, 2) = one.C;
    both.D = one.D(0, 0) * Mat::Identity(2, 2);
    law = in_series(law, both);
  }
  // The readings are drawn as the Kalman filter draws them (its seed, channel order).
  return std::make_unique<StateSpaceController>(model, std::move(r), std::move(law), p.seed ^ 0x5e45a7e5ULL, p.sensors.log);
}

}  // namespace

ControllerKind statespace_kind() {
  return {"statespace", "a discrete compensator (A, B, C, D, notches) on sensor readings", false, read, write, make,
          nullptr};
}

}  // namespace flexarm::io::detail
