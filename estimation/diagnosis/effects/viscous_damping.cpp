// Effect: viscous damping between two nodes the model lacks (ATF shear across a locked damper,
// bearing and seal drag): a `damper` element across a pair of nodes that an element joins, or
// two elements in series do (across both stages of a damper), and no damper does yet.
#include "estimation/diagnosis/effect.hpp"

#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class ViscousDamping final : public Effect {
 public:
  std::string name() const override { return "viscous_damping"; }
  std::string physics() const override {
    return "viscous torque proportional to the relative speed of two nodes (ATF shear across a locked damper, drag "
           "of bearings and seals) damps the modes whose shape twists that pair, at every amplitude alike";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    for (const auto& pair : ctx.NodePairs(/*across_two=*/true)) {
      if (ctx.Joined(pair.a, pair.b, "damper")) continue;
      const std::string el = ctx.NewElementName("damping_" + pair.name);
      Candidate c;
      c.effect = name();
      c.target = pair.a + "-" + pair.b;
      c.change = "adds " + el + ": a viscous damper between " + pair.a + " and " + pair.b + " (across " +
                 pair.element + ")";
      c.physics = physics();
      c.signature = {"zeta", "level"};
      c.model_text = ctx.WithElement(
          el, "{type: damper, between: [" + pair.a + ", " + pair.b + "], damping: 0.001 Nm/rpm}",
          "added by ttfit diagnose: viscous damping across " + pair.element);
      EffectParameter p;
      p.path = el + ".damping";
      p.lower = "0 Nm/rpm";
      p.upper = "2 Nm/rpm";
      p.unit = "Nm/rpm";
      p.quantity = models::Quantity::Damping;
      c.parameters.push_back(p);
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeViscousDamping() { return std::make_unique<ViscousDamping>(); }

}  // namespace ttfit::diagnosis
