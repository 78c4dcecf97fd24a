#include "models/elements/friction.hpp"

#include <fmt/core.h>

#include <cmath>
#include <vector>

namespace ttfit::models {

namespace {

// 16-point Gauss-Legendre nodes and weights on [-1, 1] (positive half).
constexpr double kGlX[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274, 0.6178762444026438,
                            0.7554044083550030, 0.8656312023878318, 0.9445750230732326, 0.9894009349916499};
constexpr double kGlW[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025, 0.1495959888165767,
                            0.1246289712555339, 0.0951585116824928, 0.0622535239386479, 0.0271524594117541};

template <class F>
double GaussLegendre(F&& f, double lo, double hi) {
  const double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  double acc = 0;
  for (int i = 0; i < 8; ++i) acc += kGlW[i] * (f(c - h * kGlX[i]) + f(c + h * kGlX[i]));
  return acc * h;
}

// Starting amplitude for the describing-function fixed point when no amplitude is known yet:
// ten slip speeds (c_eq = 0.4 F / w_s * g(10) ~ 0.127 F / w_s, well below the stuck value F/w_s
// so the first linear solve is not locked solid, but still a sliding-friction level).
constexpr double kStartSlipMultiple = 10.0;

}  // namespace

double TanhDescribingIntegral(double a) {
  a = std::abs(a);
  if (a == 0) return 0.0;
  const double half_pi = 0.5 * kPi;
  auto f = [a](double x) { return std::tanh(a * std::sin(x)) * std::sin(x); };
  // Panels [0, x0], [x0, 2 x0], [2 x0, 4 x0], ... with x0 = 0.5 / a (the integrand's poles sit
  // at x ~ i pi / (2 a)), the last one ending at pi/2.
  double lo = 0, hi = std::min(half_pi, 0.5 / a), acc = 0;
  while (true) {
    acc += GaussLegendre(f, lo, hi);
    if (hi >= half_pi) break;
    lo = hi;
    hi = std::min(half_pi, 2.0 * hi);
  }
  return acc;
}

namespace {

// g(a) and its first two derivatives in x = ln a, by the quadrature of TanhDescribingIntegral
// (one pass: the integrands share tanh(a sin x)):
//   g_a = int sech^2(a s) s^2,  g_aa = -2 int tanh(a s) sech^2(a s) s^3,  s = sin x.
struct GDerivatives {
  double g, gx, gxx;
};

GDerivatives TanhDescribingDerivatives(double a) {
  const double half_pi = 0.5 * kPi;
  double g = 0, ga = 0, gaa = 0;
  double lo = 0, hi = std::min(half_pi, 0.5 / a);
  while (true) {
    const double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    for (int i = 0; i < 8; ++i) {
      for (double x : {c - h * kGlX[i], c + h * kGlX[i]}) {
        const double sn = std::sin(x), th = std::tanh(a * sn), sech2 = 1.0 - th * th, wgt = kGlW[i] * h;
        g += wgt * th * sn;
        ga += wgt * sech2 * sn * sn;
        gaa += wgt * (-2.0) * th * sech2 * sn * sn * sn;
      }
    }
    if (hi >= half_pi) break;
    lo = hi;
    hi = std::min(half_pi, 2.0 * hi);
  }
  return {g, a * ga, a * ga + a * a * gaa};
}

// g tabulated in x = ln a on [ln 1e-3, ln 1e6] (step 0.02) with g, g_x, g_xx at every node and
// quintic Hermite interpolation between them (error ~ h^6 / 46080 |g^(6)|, below 1e-13
// relative); outside, the series pi a / 4 (1 - a^2 / 4 + a^4 / 12) and the asymptote
// 1 - pi^2 / (24 a^2), both exact to < 1e-20 there. Built once per process (~1000 nodes).
class DescribingTable {
 public:
  static constexpr double kLo = -6.907755278982137;  // ln 1e-3
  static constexpr double kHi = 13.815510557964274;  // ln 1e6
  static constexpr double kStep = 0.02;
  DescribingTable() {
    const int n = static_cast<int>(std::ceil((kHi - kLo) / kStep)) + 1;
    nodes_.reserve(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) nodes_.push_back(TanhDescribingDerivatives(std::exp(kLo + i * kStep)));
  }
  double operator()(double a) const {
    const double x = std::log(a);
    const double pos = (x - kLo) / kStep;
    const size_t i = std::min(static_cast<size_t>(pos), nodes_.size() - 2);
    const double t = pos - static_cast<double>(i), t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
    const GDerivatives& p = nodes_[i];
    const GDerivatives& q = nodes_[i + 1];
    const double h0 = 1 - 10 * t3 + 15 * t4 - 6 * t5, h1 = 10 * t3 - 15 * t4 + 6 * t5;
    const double h2 = t - 6 * t3 + 8 * t4 - 3 * t5, h3 = -4 * t3 + 7 * t4 - 3 * t5;
    const double h4 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5), h5 = 0.5 * (t3 - 2 * t4 + t5);
    return p.g * h0 + q.g * h1 + kStep * (p.gx * h2 + q.gx * h3) + kStep * kStep * (p.gxx * h4 + q.gxx * h5);
  }

 private:
  std::vector<GDerivatives> nodes_;
};

}  // namespace

double TanhDescribingIntegralFast(double a) {
  a = std::abs(a);
  if (a < 1e-3) return 0.25 * kPi * a * (1.0 - 0.25 * a * a + a * a * a * a / 12.0);
  if (a > 1e6) return 1.0 - kPi * kPi / (24.0 * a * a);
  static const DescribingTable table;
  return table(a);
}

double TanhFrictionDescribingDamping(double F, double w_s, double V) {
  if (std::isnan(V)) V = kStartSlipMultiple * w_s;
  V = std::abs(V);
  const double a = V / w_s;
  if (a < 1e-6) return F / w_s;  // g(a) = pi a / 4 (1 - a^2 / 4.5 ...) -> c = F / w_s
  return 4.0 * F / (kPi * V) * TanhDescribingIntegralFast(a);
}

Friction::Friction(std::string name, std::vector<int> ports, ScalarOrTable torque, int slip_speed_index)
    : Element(std::move(name), std::move(ports)), torque_(std::move(torque)), ws_(slip_speed_index) {
  if (torque_.is_table) {
    for (int i : torque_.y_indices) UseParameter(i);
  } else {
    UseParameter(torque_.scalar_index);
  }
  UseParameter(ws_);
}

void Friction::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const double F = FrictionTorque(s.p, MeanSpeed(s));
  const double tau = F * std::tanh((s.w[0] - s.w[1]) / s.p[ws_]);
  f[0] -= tau;
  f[1] += tau;
}

void Friction::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  const double F = FrictionTorque(s.p, MeanSpeed(s));
  const double th = std::tanh((s.w[0] - s.w[1]) / s.p[ws_]);
  const double c = F / s.p[ws_] * (1.0 - th * th);  // F / w_s sech^2
  // The mean speed is a property of the operating point, not of the state: no K term.
  t.C << c, -c, -c, c;
}

double Friction::EquivalentDamping(const double* p, double omega_rad_s, double V) const {
  return TanhFrictionDescribingDamping(FrictionTorque(p, omega_rad_s), p[ws_], V);
}

void Friction::Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const {
  t.Resize(2, 0);
  if (ctx.HasGain()) {
    const double c = ctx.gain.real(), k = -ctx.frequency_rad_s * ctx.gain.imag();
    t.K << k, -k, -k, k;
    t.C << c, -c, -c, c;
    return;
  }
  const double c = EquivalentDamping(s.p, MeanSpeed(s), ctx.rel_speed_amplitude);
  t.C << c, -c, -c, c;
}

void BuildFriction(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  ScalarOrTable torque = b.ParameterOrTable("torque", Quantity::Torque, Sign::NonNegative);
  const int ws = b.Parameter("slip_speed", Quantity::AngularSpeed, Sign::Positive);
  b.Emit(std::make_unique<Friction>(b.name(), ports, std::move(torque), ws));
}

}  // namespace ttfit::models
