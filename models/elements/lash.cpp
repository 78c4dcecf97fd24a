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
  if (ctx.HasGain()) {  // a multi-tone record's equivalent complex damping G: c = Re G, k = -w Im G
    const double k = -ctx.frequency_rad_s * ctx.gain.imag(), c = ctx.gain.real();
    t.K << k, -k, -k, k;
    t.C << c, -c, -c, c;
    return;
  }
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

namespace {

// The dead zone's law integrated exactly over one sampling interval s in [0, 1] along which the
// deflection y and the relative speed v are linear: the spring torque k dz(y) (dz(y) = y -+ h
// beyond the edges, 0 inside), the damping torque c v over the engaged part, and the engaged
// share of the interval.
struct IntervalIntegral {
  double spring = 0, damping = 0, engaged = 0;
  double edge = 0.5;  // where in the interval the edges fall (their mean)
};
IntervalIntegral Integrate(double y0, double y1, double v0, double v1, double h, double k, double c) {
  double cut[4] = {0.0, 0.0, 0.0, 1.0};
  int nc = 1;
  const double dy = y1 - y0;
  if (dy != 0) {
    for (double edge : {-h, h}) {
      const double sc = (edge - y0) / dy;
      if (sc > 0 && sc < 1) cut[nc++] = sc;
    }
  }
  cut[nc] = 1.0;
  if (nc == 3 && cut[2] < cut[1]) std::swap(cut[1], cut[2]);  // the two edges in order
  IntervalIntegral r;
  if (nc > 1) r.edge = nc == 2 ? cut[1] : 0.5 * (cut[1] + cut[2]);
  for (int i = 0; i < nc; ++i) {
    const double a = cut[i], b = cut[i + 1];
    if (!(b > a)) continue;
    const double ym = y0 + dy * 0.5 * (a + b);  // the state of the piece, from its middle
    if (std::abs(ym) <= h) continue;
    const double len = b - a, lin = 0.5 * (b * b - a * a);
    r.spring += k * (y0 * len + dy * lin - (ym > 0 ? h : -h) * len);
    r.damping += c * (v0 * len + (v1 - v0) * lin);
    r.engaged += len;
  }
  return r;
}

}  // namespace

void Lash::SampledTorque(const ElementState& s, std::span<const double> x, std::span<const double> v,
                         std::span<double> tau) const {
  const double k = s.p[k_], c = s.p[c_], h = 0.5 * s.p[b_];
  const double phi0 = s.phi[0] - s.phi[1];
  const double tau0 = Evaluate(k, 0.0, s.p[b_], phi0, 0.0).tau;
  const size_t N = x.size();
  double X = 0;
  for (double xj : x) X = std::max(X, std::abs(xj));
  // The samples are uniform over one period: between two of them the angle and speed are taken
  // as linear, and the law is integrated exactly there (its kinks and the damping's step at the
  // gap's edges would make plain sampling first order).
  // The mean spring torque at mean deflection p, and its slope (k times the engaged share).
  auto crosses = [h](double y0, double y1) {
    const bool inside0 = std::abs(y0) <= h, inside1 = std::abs(y1) <= h;
    return inside0 != inside1 || (!inside0 && (y0 > 0) != (y1 > 0));
  };
  auto dz = [h](double y) { return y > h ? y - h : y < -h ? y + h : 0.0; };
  auto mean = [&](double p, double& slope) {
    double sum = 0, engaged = 0;
    for (size_t j = 0; j < N; ++j) {
      const double y0 = p + x[j], y1 = p + x[(j + 1) % N];
      if (crosses(y0, y1)) {
        const IntervalIntegral r = Integrate(y0, y1, 0.0, 0.0, h, k, 0.0);
        sum += r.spring, engaged += r.engaged;
      } else if (std::abs(y0) > h) {  // engaged on one side all along: the trapezoid is exact
        sum += 0.5 * k * (dz(y0) + dz(y1)), engaged += 1;
      }
    }
    slope = k * engaged / static_cast<double>(N);
    return sum / static_cast<double>(N);
  };
  // The mean deflection keeps the mean torque tau0, as MeanDeflection does for one tone (the
  // spring's part: it rises monotonically in p); an unloaded lash stays centred. Beyond
  // h + X + |tau0| / k on either side the lash is engaged everywhere, so that bracket holds the
  // root; Newton steps that leave it are replaced by bisection.
  double p = 0;
  if (tau0 != 0 && X > 0) {
    double lo = -(h + X + std::abs(tau0) / k), hi = -lo;
    p = std::clamp(phi0, lo, hi);
    for (int it = 0; it < 200; ++it) {
      double slope = 0;
      const double r = mean(p, slope) - tau0;
      if (std::abs(r) <= 1e-13 * (std::abs(tau0) + k * X)) break;
      (r > 0 ? hi : lo) = p;
      double next = slope > 0 ? p - r / slope : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (hi - lo <= 1e-15 * (h + X + std::abs(tau0) / k)) break;
      p = next;
    }
  } else if (X == 0) {
    p = phi0;
  }
  auto at = [&](double y, double vj) { return y > h ? k * (y - h) + c * vj : y < -h ? k * (y + h) + c * vj : 0.0; };
  for (size_t j = 0; j < N; ++j) tau[j] = at(p + x[j], v[j]);
  // Where an edge falls inside an interval, the trapezoidal rule's share of it, (tau_j +
  // tau_j+1) / 2, is replaced by the exact integral: the difference goes to the two samples in
  // the proportions that place it at the edge (so that it carries the edge's phase into the
  // transform at every harmonic).
  for (size_t j = 0; j < N; ++j) {
    const size_t j1 = (j + 1) % N;
    const double y0 = p + x[j], y1 = p + x[j1];
    if (!crosses(y0, y1)) continue;
    const IntervalIntegral r = Integrate(y0, y1, v[j], v[j1], h, k, c);
    const double delta = r.spring + r.damping - 0.5 * (at(y0, v[j]) + at(y1, v[j1]));
    tau[j] += (1.0 - r.edge) * delta;
    tau[j1] += r.edge * delta;
  }
}

bool Lash::SampledLawIsLinear(const ElementState& s, double X, double& k, double& c) const {
  const double h = 0.5 * s.p[b_], phi0 = s.phi[0] - s.phi[1];
  const double tau0 = Evaluate(s.p[k_], 0.0, s.p[b_], phi0, 0.0).tau;
  if (h == 0 || (tau0 != 0 && std::abs(phi0) - h > X)) {  // no play, or engaged all along (p the static angle)
    k = s.p[k_], c = s.p[c_];
    return true;
  }
  if (tau0 == 0 && X < h) {  // unloaded, centred, and never reaching an edge
    k = 0, c = 0;
    return true;
  }
  return false;
}

void BuildLash(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const int k = b.Parameter("stiffness", Quantity::Stiffness, Sign::Positive);
  const int c = b.Parameter("damping", Quantity::Damping, Sign::NonNegative);
  const int bl = b.Parameter("backlash", Quantity::Angle, Sign::NonNegative);
  b.Emit(std::make_unique<Lash>(b.name(), ports, k, c, bl));
}

}  // namespace ttfit::models
