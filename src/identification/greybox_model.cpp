#include "flexarm/identification/greybox_model.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {
namespace {

const char* kEstimable =
    "plant.links[0].EI, plant.links[1].EI, plant.damping.modal_zeta, plant.damping.joint_viscous[0], "
    "plant.damping.joint_viscous[1], plant.payload.mass, plant.payload.inertia";

/// A parameter of this kind at its nominal value, scaled by max(nominal, floor), boxed in [lower, upper].
GreyParameter described(const std::string& key, GreyParameter::Kind kind, int index, double nominal, double floor,
                        double lower, double upper) {
  GreyParameter g;
  g.key = key;
  g.kind = kind;
  g.index = index;
  g.nominal = nominal;
  g.scale = std::max(nominal, floor);
  g.lower = lower;
  g.upper = upper;
  return g;
}

GreyParameter parse(const std::string& key, const ArmParams& pl) {
  using K = GreyParameter::Kind;
  if (key == "plant.links[0].EI" || key == "plant.links[1].EI") {
    const int i = key[12] - '0';
    const double ei = pl.links[static_cast<size_t>(i)].EI;
    return described(key, K::kEI, i, ei, 0.0, 0.1 * ei, 10 * ei);
  }
  if (key == "plant.damping.modal_zeta") return described(key, K::kModalZeta, 0, pl.damping.modal_zeta, 0.01, 0.0, 0.5);
  if (key == "plant.damping.joint_viscous[0]" || key == "plant.damping.joint_viscous[1]") {
    const int i = key[28] - '0';
    const double c = pl.damping.joint_viscous[static_cast<size_t>(i)];
    return described(key, K::kJointViscous, i, c, 0.01, 0.0, std::max(10 * c, 1.0));
  }
  if (key == "plant.payload.mass")
    return described(key, K::kPayloadMass, 0, pl.payload.mass, 0.1, 0.0, std::max(10 * pl.payload.mass, 1.0));
  if (key == "plant.payload.inertia")
    return described(key, K::kPayloadInertia, 0, pl.payload.inertia, 1e-3, 0.0, std::max(10 * pl.payload.inertia, 0.1));
  throw InputError(fmt::format("option estimate: '{}' cannot be estimated by the grey-box fit (it would change the "
                               "assumed-mode basis or is not a plant parameter); estimable: {}",
                               key, kEstimable));
}

}  // namespace

GreyBoxModel::GreyBoxModel(const ArmParams& plant, const std::vector<std::string>& keys)
    : plant_(plant), model_(plant) {
  if (keys.empty()) throw InputError(fmt::format("option estimate: no keys (estimable: {})", kEstimable));
  for (const auto& k : keys) {
    for (const auto& g : params_)
      if (g.key == k) throw InputError(fmt::format("option estimate: '{}' is given twice", k));
    params_.push_back(parse(k, plant));
    mass_free_ = mass_free_ || params_.back().kind == GreyParameter::Kind::kPayloadMass;
    inertia_free_ = inertia_free_ || params_.back().kind == GreyParameter::Kind::kPayloadInertia;
  }
  const auto& pl = plant.payload;
  base_ = model_.inertia_terms({0.0, pl.inertia});
  mass_one_ = model_.inertia_terms({1.0, pl.inertia});
  inertia_one_ = model_.inertia_terms({0.0, pl.inertia + 1.0});
  const int n = nq();
  k0_ = model_.stiffness().diagonal();
  m_omega0_ = Vec::Zero(n);
  link_of_.assign(static_cast<size_t>(n), -1);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < model_.n_modes(i); ++j) {
      const int k = model_.delta_index(i, j);
      link_of_[static_cast<size_t>(k)] = i;
      m_omega0_(k) = model_.modes(i).modal_mass * model_.modes(i).omega[static_cast<size_t>(j)];
    }
}

GreyBoxModel::GreyBoxModel(const ArmParams& plant, const std::vector<std::string>& keys,
                           const std::vector<GreyParameter>& box)
    : GreyBoxModel(plant, keys) {
  FLEXARM_CHECK(box.size() == params_.size(), "GreyBoxModel: the box has another parameter list");
  for (size_t i = 0; i < params_.size(); ++i) {
    FLEXARM_CHECK(box[i].key == params_[i].key, "GreyBoxModel: the box has another parameter list");
    params_[i].lower = box[i].lower;
    params_[i].upper = box[i].upper;
    params_[i].scale = box[i].scale;
  }
}

Vec GreyBoxModel::nominal_values() const {
  Vec v(np());
  for (int i = 0; i < np(); ++i) v(i) = params_[static_cast<size_t>(i)].nominal;
  return v;
}

const std::vector<std::string>& GreyBoxModel::output_names() {
  static const std::vector<std::string> names = {"theta1", "theta2", "dtheta1", "dtheta2", "tip_defl1", "tip_defl2"};
  return names;
}

Mat GreyBoxModel::output_matrix(const std::vector<std::string>& outputs) const {
  const int n = nq();
  Mat C = Mat::Zero(static_cast<Eigen::Index>(outputs.size()), 2 * n);
  for (size_t r = 0; r < outputs.size(); ++r) {
    const auto& o = outputs[r];
    const auto row = static_cast<Eigen::Index>(r);
    if (o == "theta1") {
      C(row, 0) = 1;
    } else if (o == "theta2") {
      C(row, 1) = 1;
    } else if (o == "dtheta1") {
      C(row, n) = 1;
    } else if (o == "dtheta2") {
      C(row, n + 1) = 1;
    } else if (o == "tip_defl1" || o == "tip_defl2") {
      const int link = o.back() - '1';
      for (int j = 0; j < model_.n_modes(link); ++j)
        C(row, model_.delta_index(link, j)) = model_.modes(link).phi_tip(j);
    } else {
      std::string list;
      for (const auto& k : output_names()) list += (list.empty() ? "" : ", ") + k;
      throw InputError(fmt::format("option outputs: '{}' is not an output of the grey-box model ({})", o, list));
    }
  }
  return C;
}

GreyBoxModel::Point GreyBoxModel::point(const double* p) const {
  const int n = nq();
  const Values<double> v = values_of(p);
  const double(&ei_ratio)[2] = v.ei_ratio;
  const double zeta = v.zeta;
  Point pt;
  pt.terms = mass_free_ || inertia_free_ ? model_.inertia_terms({std::max(0.0, v.mp), std::max(0.0, v.Jp)})
                                         : model_.nominal_inertia();
  pt.k = Vec::Zero(n);
  pt.d = Vec::Zero(n);
  pt.d(0) = v.visc[0];
  pt.d(1) = v.visc[1];
  for (int k = 2; k < n; ++k) {
    const double r = ei_ratio[link_of_[static_cast<size_t>(k)]];
    pt.k(k) = k0_(k) * r;
    pt.d(k) = 2.0 * zeta * m_omega0_(k) * std::sqrt(r);
  }
  pt.dk = Mat::Zero(n, np());
  pt.dd = Mat::Zero(n, np());
  for (int i = 0; i < np(); ++i) {
    const auto& g = params_[static_cast<size_t>(i)];
    for (int k = 2; k < n; ++k) {
      const int link = link_of_[static_cast<size_t>(k)];
      const double r = ei_ratio[link];
      if (g.kind == GreyParameter::Kind::kEI && g.index == link) {
        pt.dk(k, i) = k0_(k) / g.nominal;
        pt.dd(k, i) = zeta * m_omega0_(k) / (std::sqrt(r) * g.nominal);
      } else if (g.kind == GreyParameter::Kind::kModalZeta) {
        pt.dd(k, i) = 2.0 * m_omega0_(k) * std::sqrt(r);
      }
    }
    if (g.kind == GreyParameter::Kind::kJointViscous) pt.dd(g.index, i) = 1.0;
  }
  return pt;
}

GreyBoxModel::Workspace::Workspace(const GreyBoxModel& m)
    : arm(m.nominal_model()), dr(m.nq()), h0(m.nq()), h1(m.nq()), qdd(m.nq()), B0(m.nq(), m.nq()), B1(m.nq(), m.nq()) {}

bool GreyBoxModel::jacobians(const Point& pt, const Vec& x, const Vec2& tau, Workspace& w, Vec& xdot, Mat* A,
                             Mat* F) const {
  const int n = nq();
  const auto q = x.head(n), qd = x.tail(n);
  ArmWorkspace& ws = w.arm;
  if (!forward_dynamics(pt.terms, pt.k, pt.d, q, qd, tau, ws)) return false;
  xdot.resize(2 * n);
  xdot.head(n) = qd;
  xdot.tail(n) = ws.qdd;
  if (A) {
    A->resize(2 * n, 2 * n);
    state_jacobian(pt.terms, pt.k, pt.d, q, qd, ws, *A);
  }
  if (F) {
    F->setZero(2 * n, np());
    w.qdd = ws.qdd;
    Vec &dr = w.dr, &h0 = w.h0, &h1 = w.h1, &qdd = w.qdd;
    Mat &B0 = w.B0, &B1 = w.B1;
    bool base_done = false;
    for (int i = 0; i < np(); ++i) {
      const auto kind = params_[static_cast<size_t>(i)].kind;
      dr = -pt.dk.col(i).cwiseProduct(q) - pt.dd.col(i).cwiseProduct(qd);
      if (kind == GreyParameter::Kind::kPayloadMass || kind == GreyParameter::Kind::kPayloadInertia) {
        // B and h are affine in the tip body: their derivative is the unit set minus the base set.
        // (bias_forces overwrites the workspace's term records: A is done.)
        if (!base_done) {
          mass_matrix(base_, q, B0);
          bias_forces(base_, q, qd, ws, h0);
          base_done = true;
        }
        const InertiaTerms& unit = kind == GreyParameter::Kind::kPayloadMass ? mass_one_ : inertia_one_;
        mass_matrix(unit, q, B1);
        bias_forces(unit, q, qd, ws, h1);
        dr.noalias() -= B1 * qdd;
        dr.noalias() += B0 * qdd;
        dr -= h1 - h0;
      }
      ws.llt.solve_in_place(dr);
      F->col(i).tail(n) = dr;
    }
  }
  return true;
}

double GreyBoxModel::max_rate() const {
  const int n = nq();
  const Vec q = Vec::Zero(n);
  const Linearization lin = linearize(model_, model_.nominal_inertia(), q, q, Vec2::Zero());
  return lin.A.eigenvalues().cwiseAbs().maxCoeff();
}

ArmParams GreyBoxModel::plant_with(const Vec& values) const {
  FLEXARM_CHECK(values.size() == np(), "GreyBoxModel::plant_with: one value per parameter");
  ArmParams a = plant_;
  for (int i = 0; i < np(); ++i) {
    const GreyParameter& g = params_[static_cast<size_t>(i)];
    const auto k = static_cast<size_t>(g.index);
    switch (g.kind) {
      case GreyParameter::Kind::kEI: a.links[k].EI = values(i); break;
      case GreyParameter::Kind::kModalZeta: a.damping.modal_zeta = values(i); break;
      case GreyParameter::Kind::kJointViscous: a.damping.joint_viscous[k] = values(i); break;
      case GreyParameter::Kind::kPayloadMass: a.payload.mass = values(i); break;
      case GreyParameter::Kind::kPayloadInertia: a.payload.inertia = values(i); break;
    }
  }
  return a;
}

}  // namespace flexarm
