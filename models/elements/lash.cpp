#include "models/elements/lash.hpp"

#include <cmath>

namespace ttfit::models {

Lash::Lash(std::string name, std::vector<int> ports, int k_index, int c_index, int b_index)
    : Element(std::move(name), std::move(ports)), k_(UseParameter(k_index)), c_(UseParameter(c_index)), b_(UseParameter(b_index)) {}

Lash::Law Lash::Evaluate(double k, double c, double b, double phi, double w) {
  Law law;
  const double half = 0.5 * b;
  const double tau_d = c * w;
  if (phi > half) {
    const double tau_c = k * (phi - half);
    if (tau_c + tau_d <= 0) return law;
    if (tau_d < tau_c) {
      law = {tau_c + tau_d, k, c};
    } else {
      law = {2 * tau_c, 2 * k, 0};
    }
  } else if (phi < -half) {
    const double tau_c = k * (phi + half);
    if (tau_c + tau_d >= 0) return law;
    if (tau_d > tau_c) {
      law = {tau_c + tau_d, k, c};
    } else {
      law = {2 * tau_c, 2 * k, 0};
    }
  }
  return law;
}

void Lash::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const Law law = Evaluate(s.p[k_], s.p[c_], s.p[b_], s.phi[0] - s.phi[1], s.w[0] - s.w[1]);
  f[0] -= law.tau;
  f[1] += law.tau;
}

double Lash::CarriedTorque(const ElementState& s) const {
  return Evaluate(s.p[k_], s.p[c_], s.p[b_], s.phi[0] - s.phi[1], s.w[0] - s.w[1]).tau;
}

void Lash::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  const Law law = Evaluate(s.p[k_], s.p[c_], s.p[b_], s.phi[0] - s.phi[1], s.w[0] - s.w[1]);
  const double k = law.dtau_dphi, c = law.dtau_dw;
  t.K << k, -k, -k, k;
  t.C << c, -c, -c, c;
}

void Lash::Linearize(const ElementState& s, const LinearizationContext&, ElementTangent& t) const {
  t.Resize(2, 0);
  const double phi = s.phi[0] - s.phi[1];
  const bool engaged = std::abs(phi) > 0.5 * s.p[b_];
  const double k = engaged ? s.p[k_] : 0.0, c = engaged ? s.p[c_] : 0.0;
  t.K << k, -k, -k, k;
  t.C << c, -c, -c, c;
}

void BuildLash(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const int k = b.Parameter("stiffness", Quantity::Stiffness, Sign::Positive);
  const int c = b.Parameter("damping", Quantity::Damping, Sign::NonNegative);
  const int bl = b.Parameter("backlash", Quantity::Angle, Sign::NonNegative);
  b.Emit(std::make_unique<Lash>(b.name(), ports, k, c, bl));
}

}  // namespace ttfit::models
