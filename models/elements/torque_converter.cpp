#include "models/elements/torque_converter.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace ttfit::models {

TorqueConverter::TorqueConverter(std::string name, int pump, int turbine, ScalarOrTable capacity,
                                 ScalarOrTable torque_ratio, int lag_index)
    : Element(std::move(name), {pump, turbine}),
      capacity_(std::move(capacity)),
      torque_ratio_(std::move(torque_ratio)),
      lag_(lag_index) {
  capacity_x_ = capacity_.x;
  capacity_x_.push_back(1.0);
  for (const ScalarOrTable* t : {&capacity_, &torque_ratio_}) {
    if (t->is_table) {
      for (int i : t->y_indices) UseParameter(i);
    } else {
      UseParameter(t->scalar_index);
    }
  }
  if (lag_ >= 0) UseParameter(lag_);
}

namespace {

// Monotone piecewise-cubic Hermite interpolation through (x_i, y_i) (Fritsch and Carlson 1980;
// interior slopes by the weighted harmonic mean of Fritsch and Butland 1984, as MATLAB's pchip):
// C1, with no overshoot between knots, so the linearisation at an operating point on a knot is
// the slope the time simulation sees on both sides of it. Value and slope at xq inside
// [x_0, x_n]; two knots give the straight line.
void Pchip(const std::vector<double>& x, const std::vector<double>& y, double xq, double& v, double& dv) {
  const size_t n = x.size();
  auto delta = [&](size_t i) { return (y[i + 1] - y[i]) / (x[i + 1] - x[i]); };
  auto slope = [&](size_t i) -> double {  // the knot slope d_i
    if (n == 2) return delta(0);
    if (i == 0 || i == n - 1) {
      const size_t a = i == 0 ? 0 : n - 2, b = i == 0 ? 1 : n - 3;  // the end interval, its neighbour
      const double h0 = x[a + 1] - x[a], h1 = x[b + 1] - x[b], d0 = delta(a), d1 = delta(b);
      double d = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
      if (d * d0 <= 0) return 0.0;
      if (d0 * d1 < 0 && std::abs(d) > 3 * std::abs(d0)) d = 3 * d0;
      return d;
    }
    const double dl = delta(i - 1), dr = delta(i);
    if (dl * dr <= 0) return 0.0;
    const double hl = x[i] - x[i - 1], hr = x[i + 1] - x[i];
    const double w1 = 2 * hr + hl, w2 = hr + 2 * hl;
    return (w1 + w2) / (w1 / dl + w2 / dr);
  };
  size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), xq) - x.begin());
  i = std::min(std::max<size_t>(i, 1), n - 1) - 1;
  const double h = x[i + 1] - x[i], t = (xq - x[i]) / h;
  const double d0 = slope(i), d1 = slope(i + 1);
  const double h00 = (1 + 2 * t) * (1 - t) * (1 - t), h10 = t * (1 - t) * (1 - t), h01 = t * t * (3 - 2 * t),
               h11 = t * t * (t - 1);
  v = h00 * y[i] + h10 * h * d0 + h01 * y[i + 1] + h11 * h * d1;
  dv = (6 * t * t - 6 * t) / h * (y[i] - y[i + 1]) + (3 * t * t - 4 * t + 1) * d0 + (3 * t * t - 2 * t) * d1;
}

}  // namespace

void TorqueConverter::Capacity(const double* p, double sr, double& c, double& dc) const {
  // C = 1/K^2 at the knots, and C = 0 at SR = 1, interpolated monotonically
  const size_t n = capacity_.x.size();
  const std::vector<double>& xs = capacity_x_;  // the K knots and SR = 1
  thread_local std::vector<double> cs;           // no allocation once sized (time-integration RHS)
  cs.resize(n + 1);
  for (size_t i = 0; i < n; ++i) {
    const double k = p[capacity_.y_indices[i]];
    cs[i] = 1.0 / (k * k);
  }
  cs[n] = 0.0;
  if (sr <= xs.front()) {  // below the first knot: held
    c = cs.front();
    dc = 0.0;
    return;
  }
  Pchip(xs, cs, std::min(sr, 1.0), c, dc);
  if (sr > 1.0) dc = 0.0;
}

void TorqueConverter::TorqueRatio(const double* p, double sr, double& tr, double& dtr) const {
  if (!torque_ratio_.is_table || torque_ratio_.x.size() == 1 || sr <= torque_ratio_.x.front() ||
      sr >= torque_ratio_.x.back()) {
    tr = torque_ratio_.Evaluate(p, sr);  // a value, or a table's end value held
    dtr = 0.0;
  } else {
    thread_local std::vector<double> ys;
    ys.clear();
    for (int i : torque_ratio_.y_indices) ys.push_back(p[i]);
    Pchip(torque_ratio_.x, ys, sr, tr, dtr);
  }
  if (tr <= 1.0) {  // the stator's one-way clutch freewheels: a fluid coupling
    tr = 1.0;
    dtr = 0.0;
  }
}

TorqueConverter::Torques TorqueConverter::Steady(const double* p, double wp, double wt) const {
  Torques out;
  if (wp > 0 && wt <= wp) {  // drive: the pump turns faster
    const double sr = std::max(wt / wp, 0.0);
    const double dsr_dwp = wt > 0 ? -wt / (wp * wp) : 0.0, dsr_dwt = wt > 0 ? 1.0 / wp : 0.0;
    double c, dc, tr, dtr;
    Capacity(p, sr, c, dc);
    TorqueRatio(p, sr, tr, dtr);
    out.pump = c * wp * wp;
    out.pump_dwp = 2.0 * c * wp + dc * dsr_dwp * wp * wp;
    out.pump_dwt = dc * dsr_dwt * wp * wp;
    out.turbine = tr * out.pump;
    out.turbine_dwp = dtr * dsr_dwp * out.pump + tr * out.pump_dwp;
    out.turbine_dwt = dtr * dsr_dwt * out.pump + tr * out.pump_dwt;
  } else if (wt > 0) {  // overrun: the turbine drives the pump through a fluid coupling
    const double rho = std::max(wp / wt, 0.0);
    const double drho_dwt = wp > 0 ? -wp / (wt * wt) : 0.0, drho_dwp = wp >= 0 ? 1.0 / wt : 0.0;
    double c, dc;
    Capacity(p, rho, c, dc);
    out.pump = out.turbine = -c * wt * wt;
    out.pump_dwt = out.turbine_dwt = -(2.0 * c * wt + dc * drho_dwt * wt * wt);
    out.pump_dwp = out.turbine_dwp = -dc * drho_dwp * wt * wt;
  }
  return out;
}

void TorqueConverter::AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const {
  const Torques st = Steady(s.p, s.w[0], s.w[1]);
  if (lag_ < 0) {
    f[0] -= st.pump;
    f[1] += st.turbine;
    return;
  }
  const double tf = s.p[lag_];
  f[0] -= s.z[0];
  f[1] += s.z[1];
  zdot[0] = (st.pump - s.z[0]) / tf;
  zdot[1] = (st.turbine - s.z[1]) / tf;
}

void TorqueConverter::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, NumStates());
  const Torques st = Steady(s.p, s.w[0], s.w[1]);
  if (lag_ < 0) {
    t.C(0, 0) = st.pump_dwp;
    t.C(0, 1) = st.pump_dwt;
    t.C(1, 0) = -st.turbine_dwp;
    t.C(1, 1) = -st.turbine_dwt;
    return;
  }
  const double tf = s.p[lag_];
  t.Kz(0, 0) = 1.0;
  t.Kz(1, 1) = -1.0;
  t.Zv(0, 0) = st.pump_dwp / tf;
  t.Zv(0, 1) = st.pump_dwt / tf;
  t.Zv(1, 0) = st.turbine_dwp / tf;
  t.Zv(1, 1) = st.turbine_dwt / tf;
  t.Zz(0, 0) = t.Zz(1, 1) = -1.0 / tf;
}

double TorqueConverter::Signal(const std::string& name, const ElementState& s) const {
  const Torques st = Steady(s.p, s.w[0], s.w[1]);
  const double pump = lag_ >= 0 ? s.z[0] : st.pump, turbine = lag_ >= 0 ? s.z[1] : st.turbine;
  if (name == "speed_ratio") return s.w[0] != 0 ? s.w[1] / s.w[0] : 0.0;
  if (name == "pump_torque") return pump;
  if (name == "turbine_torque") return turbine;
  if (name == "stator_torque") return turbine - pump;
  return 0.0;
}

void BuildTorqueConverter(ElementBuilder& b) {
  const int pump = b.Node("pump");
  const int turbine = b.Node("turbine");
  if (pump == kGround) b.spec().Child("pump").Fail("the pump must be a node, not ground");
  if (pump == turbine) b.spec().Child("turbine").Fail("the turbine must be another node than the pump");
  if (!b.spec().Has("capacity_factor")) b.spec().Fail("missing required key 'capacity_factor'");
  ScalarOrTable k = b.ParameterOrTable("capacity_factor", Quantity::CapacityFactor, Sign::Positive, "speed_ratio",
                                       Quantity::Dimensionless);
  if (!k.is_table) {
    b.spec().Child("capacity_factor").Fail(
        "must be a table against speed_ratio (the capacity falls to zero at coupling), e.g. {table: {speed_ratio: "
        "[0, 0.9], capacity_factor: {values: [150, 260], unit: rpm/sqrt(Nm)}}}");
  }
  ScalarOrTable tr;  // without the key: 1, a fluid coupling
  if (b.spec().Has("torque_ratio")) {
    tr = b.ParameterOrTable("torque_ratio", Quantity::Dimensionless, Sign::Positive, "speed_ratio",
                            Quantity::Dimensionless);
  } else {
    tr.scalar_index = b.Parameter("torque_ratio", Quantity::Dimensionless, Sign::Positive, 1.0);
  }
  for (const auto* t : {&k, &tr}) {
    if (t->is_table && (t->x.front() < 0 || t->x.back() >= 1)) {
      b.spec().Child(t == &k ? "capacity_factor" : "torque_ratio")
          .Fail(fmt::format("speed_ratio knots must lie in [0, 1) (got {} to {})", t->x.front(), t->x.back()));
    }
  }
  const int lag = b.spec().Has("lag") ? b.Parameter("lag", Quantity::Time, Sign::Positive) : -1;
  b.Emit(std::make_unique<TorqueConverter>(b.name(), pump, turbine, std::move(k), std::move(tr), lag));
}

}  // namespace ttfit::models
