#include "flexarm/model/arm_model.hpp"

#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

void require(bool ok, const std::string& key, double value, const char* rule) {
  if (!ok) throw InputError(fmt::format("plant parameter '{}' {}, got {}", key, rule, value));
}

Mat sym(const Vec& x, const Vec& y) { return x * y.transpose() + y * x.transpose(); }

}  // namespace

const char* to_string(InertiaExpansion e) {
  return e == InertiaExpansion::kDeLucaSiciliano ? "de_luca_siciliano" : "consistent";
}

void validate(const ArmParams& p) {
  for (int i = 0; i < 2; ++i) {
    const auto& l = p.links[static_cast<size_t>(i)];
    const std::string k = fmt::format("plant.links[{}]", i);
    require(std::isfinite(l.length) && l.length > 0, k + ".length", l.length, "must be positive");
    require(std::isfinite(l.mass_per_length) && l.mass_per_length > 0, k + ".mass_per_length", l.mass_per_length,
            "must be positive");
    require(std::isfinite(l.EI) && l.EI > 0, k + ".EI", l.EI, "must be positive");
    require(l.modes >= 0 && l.modes <= 4, k + ".modes", l.modes, "must be an integer from 0 (rigid) to 4");
    const auto& h = p.hubs[static_cast<size_t>(i)];
    require(std::isfinite(h.mass) && h.mass >= 0, fmt::format("plant.hubs[{}].mass", i), h.mass, "must be >= 0");
    require(std::isfinite(h.inertia) && h.inertia >= 0, fmt::format("plant.hubs[{}].inertia", i), h.inertia,
            "must be >= 0");
    require(std::isfinite(h.stator_inertia) && h.stator_inertia >= 0, fmt::format("plant.hubs[{}].stator_inertia", i),
            h.stator_inertia, "must be >= 0");
    const double b = p.damping.joint_viscous[static_cast<size_t>(i)];
    require(std::isfinite(b) && b >= 0, fmt::format("plant.damping.joint_viscous[{}]", i), b, "must be >= 0");
  }
  require(std::isfinite(p.payload.mass) && p.payload.mass >= 0, "plant.payload.mass", p.payload.mass, "must be >= 0");
  require(std::isfinite(p.payload.inertia) && p.payload.inertia >= 0, "plant.payload.inertia", p.payload.inertia,
          "must be >= 0");
  require(std::isfinite(p.damping.modal_zeta) && p.damping.modal_zeta >= 0, "plant.damping.modal_zeta",
          p.damping.modal_zeta, "must be >= 0");
}

ArmModel::ArmModel(const ArmParams& params) : params_(params) {
  validate(params_);
  const auto& L1 = params_.links[0];
  const auto& L2 = params_.links[1];
  const auto& pl = params_.payload;
  const double m2 = L2.mass_per_length * L2.length;
  // Link 2 carries the payload; link 1 carries hub 2 + link 2 + payload, link 2 taken as rigid.
  BeamSpec s2{L2.length, L2.mass_per_length, L2.EI, pl.mass, pl.inertia, L2.modes};
  BeamSpec s1{L1.length, L1.mass_per_length, L1.EI, params_.hubs[1].mass + m2 + pl.mass,
              params_.hubs[1].inertia + params_.hubs[1].stator_inertia +
                  L2.mass_per_length * std::pow(L2.length, 3) / 3.0 + pl.inertia + pl.mass * L2.length * L2.length,
              L1.modes};
  // A link with 0 modes is rigid: no deflection coordinates.
  auto modes_of = [](const BeamSpec& s) {
    if (s.modes > 0) return compute_clamped_mass_modes(s);
    BeamModes rigid;
    rigid.spec = s;
    rigid.modal_mass = s.mass_per_length * s.length;
    return rigid;
  };
  modes_[0] = modes_of(s1);
  modes_[1] = modes_of(s2);
  nq_ = 2 + modes_[0].count() + modes_[1].count();

  K_ = Mat::Zero(nq_, nq_);
  D_ = Mat::Zero(nq_, nq_);
  D_(0, 0) = params_.damping.joint_viscous[0];
  D_(1, 1) = params_.damping.joint_viscous[1];
  for (int i = 0; i < 2; ++i) {
    const auto& m = modes_[static_cast<size_t>(i)];
    for (int j = 0; j < m.count(); ++j) {
      const double w = m.omega[static_cast<size_t>(j)];
      const int k = delta_index(i, j);
      K_(k, k) = m.modal_mass * w * w;
      D_(k, k) = 2.0 * params_.damping.modal_zeta * m.modal_mass * w;
    }
  }
  nominal_ = inertia_terms(pl);
}

InertiaTerms ArmModel::inertia_terms(const PayloadParams& payload) const {
  FLEXARM_CHECK(std::isfinite(payload.mass) && payload.mass >= 0 && std::isfinite(payload.inertia) &&
                    payload.inertia >= 0,
                "payload must be finite and non-negative");
  const auto& L1 = params_.links[0];
  const auto& L2 = params_.links[1];
  const auto& M1 = modes_[0];
  const auto& M2m = modes_[1];
  const int n1 = M1.count(), n2 = M2m.count();
  const int d1 = 2, d2 = 2 + n1;
  const double l1 = L1.length, l2 = L2.length, r1 = L1.mass_per_length, r2 = L2.mass_per_length;
  const double mp = payload.mass, Jp = payload.inertia;
  const double Jh1 = params_.hubs[0].inertia, Jh2 = params_.hubs[1].inertia, mh2 = params_.hubs[1].mass;

  // Lumped data of everything beyond joint 2 (hub 2 + beam 2 + payload), in the link-2 frame.
  const double M2 = mh2 + r2 * l2 + mp;                      // mass
  const double sx = r2 * l2 * l2 / 2.0 + mp * l2;             // first moment along the link
  const double I2 = r2 * l2 * l2 * l2 / 3.0 + mp * l2 * l2 + Jp;  // inertia about joint 2 (hub 2 excluded)
  const Vec& e1 = M1.phi_tip;
  const Vec& g1 = M1.dphi_tip;
  const Vec& e2 = M2m.phi_tip;
  const Vec& g2 = M2m.dphi_tip;
  const Vec cbar = M2m.int_rho_phi + mp * e2;                        // deflection first moment
  const Vec xi = M2m.int_rho_x_phi + mp * l2 * e2 + Jp * g2;          // rotation-deflection coupling
  const Mat mbar = M2m.int_rho_phi_phi + mp * e2 * e2.transpose() + Jp * g2 * g2.transpose();

  const int n = nq_;
  const Vec ut1 = Vec::Unit(n, 0), ut2 = Vec::Unit(n, 1);
  Vec Ew = Vec::Zero(n), Ea = Vec::Zero(n), Ec = Vec::Zero(n), Exi = Vec::Zero(n), V1 = Vec::Zero(n);
  Ew.segment(d1, n1) = e1;
  Ea.segment(d1, n1) = g1;
  V1.segment(d1, n1) = M1.int_rho_x_phi;
  Ec.segment(d2, n2) = cbar;
  Exi.segment(d2, n2) = xi;
  const Vec EO = ut1 + ut2 + Ea;  // absolute angular velocity of the link-2 frame: qd . EO

  InertiaTerms t;
  t.payload = payload;
  Mat& B = t.B_const;
  B = (Jh1 + r1 * l1 * l1 * l1 / 3.0 + M2 * l1 * l1) * ut1 * ut1.transpose();
  B += sym(ut1, V1);
  B.block(d1, d1, n1, n1) += M1.int_rho_phi_phi;
  B += M2 * l1 * sym(ut1, Ew);
  B += M2 * Ew * Ew.transpose();
  B += (I2 + Jh2) * EO * EO.transpose();
  // Hub 2's stator rotates with the tangent at link 1's tip: angular rate qd . (ut1 + Ea).
  const Vec Es = ut1 + Ea;
  B += params_.hubs[1].stator_inertia * Es * Es.transpose();
  B += sym(EO, Exi);
  B.block(d2, d2, n2, n2) += mbar;

  auto term = [&](double a_c, const Vec& b_s, const Vec& x, const Vec& y) {
    InertiaTerm m;
    m.a_c = a_c;
    m.a_s = 0.0;
    m.b_c = Vec::Zero(n);
    m.b_s = b_s;
    m.x = x;
    m.y = y;
    m.S = sym(x, y);
    t.terms.push_back(std::move(m));
  };
  Vec bs = Vec::Zero(n);
  // P_c = l1 cos th2 + sin th2 (w1e - l1 w1e')            on sym(Ec, ut1)
  bs.setZero();
  bs.segment(d1, n1) = e1 - l1 * g1;
  term(l1, bs, Ec, ut1);
  // R_c = cos th2 - sin th2 w1e'                          on sym(Ec, Ew)
  bs.setZero();
  bs.segment(d1, n1) = -g1;
  term(1.0, bs, Ec, Ew);
  // P = sx P_c - l1 sin th2 (cbar . delta2)               on sym(EO, ut1)
  bs.setZero();
  bs.segment(d1, n1) = sx * (e1 - l1 * g1);
  bs.segment(d2, n2) = -l1 * cbar;
  term(sx * l1, bs, EO, ut1);
  // R = sx R_c - sin th2 (cbar . delta2)                  on sym(EO, Ew)
  bs.setZero();
  bs.segment(d1, n1) = -sx * g1;
  bs.segment(d2, n2) = -cbar;
  term(sx, bs, EO, Ew);
  if (params_.inertia_expansion == InertiaExpansion::kDeLucaSiciliano && n1 > 0) {
    // The linearised E1 = I + w1e' J inside the positions: d/dt E1 = (w1e')' J where the rotation
    // R(w1e') has (w1e')' J R(w1e'), so each link-2 point moves by an extra w1e' (w1e')' R2 (x, 0)
    // (first order), whose work against the velocity (l1 th1', w1e') of link 1's tip adds
    //   sx sin th2 (g1 . delta1) (g1 . delta1') (l1 th1' + e1 . delta1')   to T:
    // alpha = sin th2 sx (g1 . delta1) on sym(Ea, l1 ut1 + Ew). Zero at zero deflection.
    bs.setZero();
    bs.segment(d1, n1) = sx * g1;
    InertiaTerm m;
    m.a_c = 0.0;
    m.a_s = 0.0;
    m.b_c = Vec::Zero(n);
    m.b_s = bs;
    m.x = Ea;
    m.y = l1 * ut1 + Ew;
    m.S = sym(m.x, m.y);
    t.terms.push_back(std::move(m));
  }
  return t;
}

Vec2 ArmModel::tip_deflections(const Eigen::Ref<const Vec>& q) const {
  const int n1 = n_modes(0), n2 = n_modes(1);
  return Vec2(modes_[0].phi_tip.dot(q.segment(2, n1)), modes_[1].phi_tip.dot(q.segment(2 + n1, n2)));
}

Vec2 ArmModel::tip_position(const Eigen::Ref<const Vec>& q) const {
  const int n1 = n_modes(0);
  const Vec2 w = tip_deflections(q);
  const double a = modes_[0].dphi_tip.dot(q.segment(2, n1));
  auto R = [](double th) {
    Mat2 r;
    r << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
    return r;
  };
  Mat2 E1;  // the rotation by link 1's tip slope, or De Luca–Siciliano's linearisation of it
  if (params_.inertia_expansion == InertiaExpansion::kDeLucaSiciliano)
    E1 << 1.0, -a, a, 1.0;
  else
    E1 = R(a);
  const Mat2 R1 = R(q(0));
  return R1 * Vec2(params_.links[0].length, w(0)) + R1 * E1 * R(q(1)) * Vec2(params_.links[1].length, w(1));
}

}  // namespace flexarm
