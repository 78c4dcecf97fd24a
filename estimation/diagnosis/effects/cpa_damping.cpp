// Effect: CPA viscous damping that changes with speed (dissertation Tables 5.2-5.4): the
// absorber's damping becomes a table with one knot per test speed, started from its present
// value there, and every knot is fitted. Moves the depth and width of the anti-resonance at the
// tuning order.
#include "estimation/diagnosis/effect.hpp"

#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <algorithm>

namespace ttfit::diagnosis {
namespace {

class CpaDamping final : public Effect {
 public:
  std::string name() const override { return "cpa_damping"; }
  std::string physics() const override {
    return "the pendulums' viscous damping (rollers on their tracks, ATF) sets the depth and width of the "
           "anti-resonance at the tuning order and changes with speed";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    if (ctx.speeds_rpm.size() < 2) return out;
    const auto& net = *ctx.model.network;
    const auto& ps = ctx.model.parameters;
    for (const auto& e : net.elements) {
      // A pinned CPA (the model's `pinned:` list) has no pendulum coordinate: nothing to damp.
      if (e->type() != "cpa" || e->NumExtraDofs() == 0) continue;
      const std::string prefix = e->name() + ".damping";
      if (ctx.IsFree(prefix + "[0]")) continue;  // a fitted table already
      double value = 0;
      if (ps.Find(prefix)) {
        value = ps.Get(prefix);
      } else if (!ps.TableKnots(prefix).empty()) {
        for (int i : ps.TableKnots(prefix)) value = std::max(value, ps[i]);
      }
      const double start = std::max(value, 1e-4);
      out.push_back(SpeedTableCandidate(
          *this, ctx, e->name(), "damping", std::vector<double>(ctx.speeds_rpm.size(), start), "Nm s/rad",
          models::Quantity::Damping, "0 Nm s/rad",
          QuantityText(std::max(0.05, 20 * start), "Nm s/rad", models::Quantity::Damping),
          {"antiresonance depth", "antiresonance width"}));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeCpaDamping() { return std::make_unique<CpaDamping>(); }

}  // namespace ttfit::diagnosis
