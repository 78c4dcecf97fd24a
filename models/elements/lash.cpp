#include "models/elements/lash.hpp"

#include <algorithm>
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

namespace {

// The steady-state solver's pass laws (ElementState::steady_branch != 0): the gap closed (b = 0)
// or one side's branch extended across the gap.
Lash::Law BranchLaw(int branch, double k, double c, double b, double phi, double w) {
  const double offset = branch == 2 ? 0.0 : 0.5 * b * branch;
  return {k * (phi - offset) + c * w, k, c};
}

}  // namespace

Lash::Law Lash::At(const ElementState& s) const {
  const double phi = s.phi[0] - s.phi[1], w = s.w[0] - s.w[1];
  return s.steady_branch ? BranchLaw(s.steady_branch, s.p[k_], s.p[c_], s.p[b_], phi, w)
                         : Evaluate(s.p[k_], s.p[c_], s.p[b_], phi, w);
}

void Lash::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const Law law = At(s);
  f[0] -= law.tau;
  f[1] += law.tau;
}

double Lash::CarriedTorque(const ElementState& s) const {
  return Evaluate(s.p[k_], s.p[c_], s.p[b_], s.phi[0] - s.phi[1], s.w[0] - s.w[1]).tau;
}

void Lash::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  const Law law = At(s);
  const double k = law.dtau_dphi, c = law.dtau_dw;
  t.K << k, -k, -k, k;
  t.C << c, -c, -c, c;
}

namespace {

// The engaged part of the cycle beyond one edge at u = (edge distance) / A.
double EdgeFraction(double u) {
  if (u >= 1) return 0.0;
  if (u <= -1) return 1.0;
  return ((0.5 * kPi - std::asin(u)) - u * std::sqrt(1 - u * u)) / kPi;
}

// The share of the cycle spent beyond one edge: d(EdgeMean) / d(mean deflection) per unit k.
double EdgeTime(double u) {
  if (u >= 1) return 0.0;
  if (u <= -1) return 1.0;
  return (0.5 * kPi - std::asin(u)) / kPi;
}

// The mean of the dead zone's output beyond one edge, per unit k and A.
double EdgeMean(double u) {
  if (u >= 1) return 0.0;
  if (u <= -1) return -u;
  return (2 * std::sqrt(1 - u * u) - u * (kPi - 2 * std::asin(u))) / (2 * kPi);
}

}  // namespace

double Lash::EngagedFraction(double h, double p, double A) { return EdgeFraction((h - p) / A) + EdgeFraction((h + p) / A); }

double Lash::MeanTorquePerStiffness(double h, double p, double A) { return A * (EdgeMean((h - p) / A) - EdgeMean((h + p) / A)); }

double Lash::MeanDeflection(double k, double h, double tau0, double A) {
  // The mean torque rises monotonically in p with slope k times the share of the cycle spent
  // engaged: bisection on a bracket that holds the root (beyond h + A the lash is engaged over
  // the whole cycle, M = p - h), refined by Newton steps that stay inside it.
  const double target = tau0 / k;
  double lo = -h - A - std::abs(target), hi = h + A + std::abs(target);
  double p = std::clamp(target > 0 ? h + target : target < 0 ? -h + target : 0.0, lo, hi);
  for (int it = 0; it < 200; ++it) {
    const double r = MeanTorquePerStiffness(h, p, A) - target;
    if (std::abs(r) <= 1e-14 * (std::abs(target) + A)) break;
    (r > 0 ? hi : lo) = p;
    const double slope = EdgeTime((h - p) / A) + EdgeTime((h + p) / A);
    double next = slope > 1e-12 ? p - r / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo <= 1e-15 * (h + A + std::abs(target))) break;
    p = next;
  }
  return p;
}

void Lash::Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const {
  t.Resize(2, 0);
  const double phi = s.phi[0] - s.phi[1];
  const double h = 0.5 * s.p[b_];
  const double A = ctx.rel_speed_amplitude / ctx.frequency_rad_s;
  double f = std::abs(phi) > h ? 1.0 : 0.0;  // the exact tangent (no amplitude yet)
  if (std::isfinite(A) && A > 0) {
    // the mean torque the static state carries through it is kept (continuous in the static
    // angle, and determinate where an unloaded lash leaves its angle free inside the gap)
    const double tau0 = Evaluate(s.p[k_], 0.0, s.p[b_], phi, 0.0).tau;
    f = EngagedFraction(h, MeanDeflection(s.p[k_], h, tau0, A), A);
  }
  const double k = f * s.p[k_], c = f * s.p[c_];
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
