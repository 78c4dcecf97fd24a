// Effect: friction that depends on speed with a knot at every test speed (spring coils pressed
// into their cages by centrifugal force: dissertation Table 3.10). For each friction element
// whose torque is a constant, or a table whose knots are not the campaign's test speeds, the
// torque becomes a table with one knot per test speed, started from the present law there, and
// every knot is fitted.
#include "estimation/diagnosis/effect.hpp"

#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <algorithm>
#include <cmath>

namespace ttfit::diagnosis {
namespace {

// The friction law F(speed) of the model at `rpm`: linear between knots, clamped at the ends.
double Interpolate(const std::vector<std::pair<double, double>>& knots, double rpm) {
  if (rpm <= knots.front().first) return knots.front().second;
  if (rpm >= knots.back().first) return knots.back().second;
  for (size_t i = 1; i < knots.size(); ++i) {
    if (rpm <= knots[i].first) {
      const double t = (rpm - knots[i - 1].first) / (knots[i].first - knots[i - 1].first);
      return knots[i - 1].second + t * (knots[i].second - knots[i - 1].second);
    }
  }
  return knots.back().second;
}

class SpeedFriction final : public Effect {
 public:
  std::string name() const override { return "speed_friction"; }
  std::string physics() const override {
    return "friction that changes with speed (coils pressed into their guides by centrifugal force) damps the "
           "mode differently at each speed, which no constant friction or viscous damping reproduces";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    if (ctx.speeds_rpm.size() < 2) return out;
    const auto& net = *ctx.model.network;
    const auto& ps = ctx.model.parameters;
    for (const auto& e : net.elements) {
      if (e->type() != "friction") continue;
      const std::string prefix = e->name() + ".torque";
      std::vector<std::pair<double, double>> knots;  // rpm, Nm
      std::string unit = "Nm";
      if (ps.Find(prefix)) {
        knots.push_back({0.0, ps.Get(prefix)});
        if (!ps.info(ps.Index(prefix)).user_unit.empty()) unit = ps.info(ps.Index(prefix)).user_unit;
      } else {
        for (int i : ps.TableKnots(prefix)) {
          if (!ps.info(i).table_x) continue;
          knots.push_back({*ps.info(i).table_x / models::kRpmToRadPerS, ps[i]});
          if (!ps.info(i).user_unit.empty()) unit = ps.info(i).user_unit;
        }
      }
      if (knots.empty()) continue;
      // already a fitted table at exactly the test speeds: nothing to add
      const bool at_speeds =
          knots.size() == ctx.speeds_rpm.size() &&
          std::equal(knots.begin(), knots.end(), ctx.speeds_rpm.begin(), [](const auto& k, double s) {
            return std::abs(k.first - s) <= 1e-6 * std::max(1.0, s);
          });
      if (at_speeds && ctx.IsFree(prefix + "[0]")) continue;
      std::vector<double> torques;
      for (double sp : ctx.speeds_rpm) torques.push_back(Interpolate(knots, sp));
      const double largest = *std::max_element(torques.begin(), torques.end());
      out.push_back(SpeedTableCandidate(*this, ctx, e->name(), "torque", torques, unit, models::Quantity::Torque,
                                        "0 Nm",
                                        QuantityText(std::max(20.0, 5 * largest), "Nm", models::Quantity::Torque),
                                        {"zeta", "level", "speed trend"}));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeSpeedFriction() { return std::make_unique<SpeedFriction>(); }

}  // namespace ttfit::diagnosis
