// Effect: stiffness that rises with speed (arc springs pressed into their guides by centrifugal
// force, dissertation section 3.5.4: the one-stage CD whose fn rises with speed). The stiffness
// of a `spring` becomes a table with one knot per test speed, started from its present value,
// and every knot is fitted (from half to ten times that value: coils that stick can stiffen a
// soft damper several-fold); a fitted constant stiffness of
// the CALIB is replaced. Only damper springs attach: springs with a friction, damper or
// structural damper across the same nodes (coils that rub in guides); a bare rig shaft has none
// and no centrifugal mechanism to stiffen.
#include "estimation/diagnosis/effect.hpp"

#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class SpeedStiffness final : public Effect {
 public:
  std::string name() const override { return "speed_stiffness"; }
  std::string physics() const override {
    return "springs pressed into their guides by centrifugal force stiffen as speed rises (part of the coils "
           "stick), so the mode's fn rises with speed where a constant stiffness keeps it";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    if (ctx.speeds_rpm.size() < 2) return out;
    const auto& net = *ctx.model.network;
    const auto& ps = ctx.model.parameters;
    for (const auto& e : net.elements) {
      if (e->type() != "spring") continue;
      const auto ports = ctx.PortNames(static_cast<int>(&e - net.elements.data()));
      if (ports.size() != 2 ||
          !ctx.DamperSpringBetween(ports[0], ports[1])) {
        continue;
      }
      const std::string path = e->name() + ".stiffness";
      const auto idx = ps.Find(path);
      if (!idx) continue;  // already a table
      const double k = ps[*idx];
      const std::string unit = ps.info(*idx).user_unit.empty() ? "Nm/rad" : ps.info(*idx).user_unit;
      const auto q = models::Quantity::Stiffness;
      out.push_back(SpeedTableCandidate(*this, ctx, e->name(), "stiffness",
                                        std::vector<double>(ctx.speeds_rpm.size(), k), unit, q,
                                        QuantityText(0.5 * k, unit, q), QuantityText(10 * k, unit, q),
                                        {"fn", "speed trend"}));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeSpeedStiffness() { return std::make_unique<SpeedStiffness>(); }

}  // namespace ttfit::diagnosis
