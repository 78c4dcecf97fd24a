#include "models/elements/cpa.hpp"

#include "models/elements/friction.hpp"

#include <fmt/core.h>

#include <cmath>

namespace ttfit::models {

Cpa::Cpa(std::string name, int host, Indices idx) : Element(std::move(name), {host}), idx_(std::move(idx)) {
  UseParameter(idx_.mass);
  UseParameter(idx_.pivot_radius);
  UseParameter(idx_.arm >= 0 ? idx_.arm : idx_.order);
  if (idx_.damping.is_table) {
    for (int i : idx_.damping.y_indices) UseParameter(i);
  } else if (idx_.damping.scalar_index >= 0) {
    UseParameter(idx_.damping.scalar_index);
  }
  if (idx_.friction >= 0) {
    UseParameter(idx_.friction);
    UseParameter(idx_.slip_speed);
  }
}

double Cpa::Arm(const double* p) const {
  if (idx_.arm >= 0) return p[idx_.arm];
  const double n = p[idx_.order];
  return p[idx_.pivot_radius] / (n * n);
}

double Cpa::Order(const double* p) const {
  if (idx_.order >= 0) return p[idx_.order];
  return std::sqrt(p[idx_.pivot_radius] / p[idx_.arm]);
}

void Cpa::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  if (idx_.pinned) return;
  const double m = TotalMass(s.p), R = PivotRadius(s.p), r = Arm(s.p);
  const double w = s.w[0], psi = s.phi[1], psid = s.w[1];
  const double sp = std::sin(psi);
  f[0] += m * R * r * sp * (2.0 * w * psid + psid * psid);
  double fp = -m * R * r * w * w * sp - Damping(s.p, s.mean_w[0]) * psid;
  if (idx_.friction >= 0) fp -= FrictionTorque(s.p) * std::tanh(psid / s.p[idx_.slip_speed]);
  f[1] += fp;
}

void Cpa::AddMass(const ElementState& s, LocalMatrix& M) const {
  const double m = TotalMass(s.p), R = PivotRadius(s.p), r = Arm(s.p);
  if (idx_.pinned) {
    M(0, 0) += m * (R + r) * (R + r);
    return;
  }
  const double cp = std::cos(s.phi[1]);
  M(0, 0) += m * (R * R + r * r + 2.0 * R * r * cp);
  M(0, 1) += m * (r * r + R * r * cp);
  M(1, 0) += m * (r * r + R * r * cp);
  M(1, 1) += m * r * r;
}

void Cpa::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  if (idx_.pinned) {
    t.Resize(1, 0);
    return;
  }
  t.Resize(2, 0);
  const double m = TotalMass(s.p), R = PivotRadius(s.p), r = Arm(s.p);
  const double w = s.w[0], psi = s.phi[1], psid = s.w[1];
  const double sp = std::sin(psi), cp = std::cos(psi);
  const double mRr = m * R * r;
  // K = -df/dphi (the host angle does not enter), C = -df/dw.
  t.K(0, 1) = -mRr * cp * (2.0 * w * psid + psid * psid);
  t.K(1, 1) = mRr * w * w * cp;
  t.C(0, 0) = -2.0 * mRr * sp * psid;
  t.C(0, 1) = -2.0 * mRr * sp * (w + psid);
  t.C(1, 0) = 2.0 * mRr * w * sp;
  double c = Damping(s.p, s.mean_w[0]);
  if (idx_.friction >= 0) {
    const double th = std::tanh(psid / s.p[idx_.slip_speed]);
    c += FrictionTorque(s.p) / s.p[idx_.slip_speed] * (1.0 - th * th);
  }
  t.C(1, 1) = c;
}

void Cpa::Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const {
  ComputeTangent(s, t);
  if (IsAmplitudeDependent()) {
    const double th = std::tanh(s.w[1] / s.p[idx_.slip_speed]);
    t.C(1, 1) -= FrictionTorque(s.p) / s.p[idx_.slip_speed] * (1.0 - th * th);
    if (ctx.HasGain()) {
      t.C(1, 1) += ctx.gain.real();
      t.K(1, 1) -= ctx.frequency_rad_s * ctx.gain.imag();
    } else {
      t.C(1, 1) += TanhFrictionDescribingDamping(FrictionTorque(s.p), s.p[idx_.slip_speed], ctx.rel_speed_amplitude);
    }
  }
  AddMass(s, t.M);
}

double Cpa::Signal(const std::string& name, const ElementState& s) const {
  if (name == "psi") return s.phi[1];
  if (name == "psi_rate") return s.w[1];
  return 0.0;
}

void BuildCpa(ElementBuilder& b) {
  const int host = b.Node("host");
  if (host == kGround) b.spec().Child("host").Fail("a pendulum absorber needs a host node, not ground");
  Cpa::Indices idx;
  idx.mass = b.Parameter("mass", Quantity::Mass, Sign::Positive);
  idx.pivot_radius = b.Parameter("pivot_radius", Quantity::Length, Sign::Positive);
  const bool has_arm = b.spec().Has("arm"), has_order = b.spec().Has("order");
  if (has_arm == has_order) {
    b.spec().Fail(has_arm ? "give either 'arm' or 'order', not both" : "needs 'arm' (pendulum length) or 'order' (tuning order)");
  }
  if (has_arm) {
    idx.arm = b.Parameter("arm", Quantity::Length, Sign::Positive);
  } else {
    idx.order = b.Parameter("order", Quantity::Dimensionless, Sign::Positive);
  }
  if (auto c = b.spec().Optional("count")) {
    const std::string text = c->Scalar();
    char* end = nullptr;
    const double n = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(n >= 1) || n != std::floor(n)) {
      c->Fail(fmt::format("count must be a whole number >= 1 (got {})", text));
    }
    idx.count = n;
  }
  // Pinned, the pendulums do not move: their damping and friction act on nothing and are not
  // read (as a pinned spring's stiffness), so a fit cannot free a parameter without effect.
  if (b.pinned()) {
    idx.pinned = true;
    b.Emit(std::make_unique<Cpa>(b.name(), host, std::move(idx)));
    return;
  }
  if (b.spec().Has("damping")) {
    idx.damping = b.ParameterOrTable("damping", Quantity::Damping, Sign::NonNegative);
  } else {
    idx.damping.scalar_index = b.Parameter("damping", Quantity::Damping, Sign::NonNegative, 0.0);
  }
  if (b.spec().Has("friction")) {
    idx.friction = b.Parameter("friction", Quantity::Torque, Sign::NonNegative);
    idx.slip_speed = b.Parameter("slip_speed", Quantity::AngularSpeed, Sign::Positive, 0.05);
  } else if (b.spec().Has("slip_speed")) {
    b.spec().Child("slip_speed").Fail("slip_speed needs a 'friction' torque");
  }
  b.Emit(std::make_unique<Cpa>(b.name(), host, std::move(idx)));
}

}  // namespace ttfit::models
