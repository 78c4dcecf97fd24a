#include "models/elements/clutch.hpp"

#include "models/error.hpp"

#include <fmt/core.h>

#include <cmath>
#include <limits>

namespace ttfit::models {

namespace {
// Modelica's OneWayClutch: the forward break-away torque while disengaged, relative to
// cgeo mu(0) fn_max (its tau0_max_low).
constexpr double kDisengagedBreakAway = 1e-4;
}  // namespace

Clutch::Clutch(std::string name, std::vector<int> ports, Indices idx, double engagement, std::vector<Waveform> waveforms,
               bool one_way)
    : Element(std::move(name), std::move(ports)), idx_(std::move(idx)), engagement_(engagement), waveforms_(std::move(waveforms)),
      one_way_(one_way) {
  if (idx_.mu.is_table) {
    for (int i : idx_.mu.y_indices) UseParameter(i);
  } else {
    UseParameter(idx_.mu.scalar_index);
  }
  UseParameter(idx_.peak);
  UseParameter(idx_.cgeo);
  UseParameter(idx_.fn_max);
}

double Clutch::NormalForce(const double* p, double t) const {
  return p[idx_.fn_max] * (engagement_ + WaveformsValue(waveforms_, t));
}

double Clutch::SlidingTorque(const double* p, double t, double slip) const {
  const double fn = EngagedForce(p, t);
  return fn > 0 ? p[idx_.cgeo] * idx_.mu.Evaluate(p, std::abs(slip)) * fn : 0.0;
}

double Clutch::SlidingSlope(const double* p, double t, double slip) const {
  const double fn = EngagedForce(p, t);
  return fn > 0 ? p[idx_.cgeo] * idx_.mu.Slope(p, std::abs(slip)) * fn : 0.0;
}

double Clutch::BreakAwayTorque(const double* p, double t, int direction) const {
  if (one_way_ && direction < 0) return std::numeric_limits<double>::infinity();
  const double mu0 = idx_.mu.Evaluate(p, 0.0);
  const double fn = EngagedForce(p, t);
  if (!(fn > 0)) return one_way_ ? kDisengagedBreakAway * p[idx_.cgeo] * mu0 * p[idx_.fn_max] : 0.0;
  return std::max(1.0, p[idx_.peak]) * p[idx_.cgeo] * mu0 * fn;
}

void Clutch::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const double w = s.w[0] - s.w[1];
  const double tau = w > 0 ? SlidingTorque(s.p, s.t, w) : w < 0 ? -SlidingTorque(s.p, s.t, w) : 0.0;
  f[0] -= tau;
  f[1] += tau;
}

void Clutch::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  const double c = SlidingSlope(s.p, s.t, s.w[0] - s.w[1]);
  t.C << c, -c, -c, c;
}

void Clutch::Linearize(const ElementState& s, const LinearizationContext&, ElementTangent& t) const {
  if (one_way_) {
    throw ModelError(fmt::format("{} '{}': the linear analysis does not take a one-way clutch (stuck or overrunning depends on the "
                                 "sign of the torque it carries); simulate the model in time, or use `pinned` for the linear analysis",
                                 type(), name()));
  }
  // Engaged, it is held by its HeldClutch constraint (the slope acts on no relative motion);
  // disengaged, the slope is zero: it carries nothing.
  ComputeTangent(s, t);
}

double Clutch::Signal(const std::string& name, const ElementState& s) const {
  if (name == "fn") return NormalForce(s.p, s.t);
  if (name == "mode") {
    const double w = s.w[0] - s.w[1];
    if (!one_way_ && !Engaged(s.p, s.t)) return 2.0;
    return w > 0 ? 1.0 : w < 0 ? -1.0 : 0.0;
  }
  return 0.0;
}

namespace {

void Build(ElementBuilder& b, bool one_way) {
  auto ports = b.Nodes("between", 2);
  Clutch::Indices idx;
  idx.mu = b.ParameterOrTable("mu", Quantity::Dimensionless, Sign::NonNegative, "slip_speed", Quantity::AngularSpeed);
  idx.peak = b.Parameter("peak", Quantity::Dimensionless, Sign::Positive, 1.0);
  if (b.parameters()[idx.peak] < 1.0) b.spec().Child("peak").Fail("must be >= 1 (the static friction is at least the sliding one)");
  idx.cgeo = b.Parameter("cgeo", Quantity::Length, Sign::Positive, 1.0);
  idx.fn_max = b.Parameter("fn_max", Quantity::Force, Sign::NonNegative);
  double engagement = 1.0;
  std::vector<Waveform> waveforms;
  if (auto e = b.spec().Optional("engagement")) {
    if (e->IsScalar()) {
      engagement = b.spec().Number("engagement");
    } else {
      engagement = 0.0;
      waveforms = ParseWaveforms(*e, Quantity::Dimensionless);
    }
  }
  auto clutch = std::make_unique<Clutch>(b.name(), ports, std::move(idx), engagement, std::move(waveforms), one_way);
  const Clutch* law = clutch.get();
  b.Emit(std::move(clutch));
  if (!one_way) b.Emit(std::make_unique<HeldClutch>(b.name(), ports, law));
}

}  // namespace

void BuildClutch(ElementBuilder& b) { Build(b, false); }
void BuildOneWayClutch(ElementBuilder& b) { Build(b, true); }

}  // namespace ttfit::models
