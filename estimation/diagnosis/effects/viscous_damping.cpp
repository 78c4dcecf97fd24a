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
      Candidate c = MakeCandidate(
          *this, pair.a + "-" + pair.b,
          "adds " + el + ": a viscous damper between " + pair.a + " and " + pair.b + " (across " + pair.element + ")",
          {"zeta", "level"},
          ctx.WithElement(el, "{type: damper, between: [" + pair.a + ", " + pair.b + "], damping: 0.001 Nm/rpm}",
                          "added by ttfit diagnose: viscous damping across " + pair.element));
      c.parameters.push_back(FreeScalar(el + ".damping", "0 Nm/rpm", "2 Nm/rpm", "Nm/rpm", models::Quantity::Damping));
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeViscousDamping() { return std::make_unique<ViscousDamping>(); }

}  // namespace ttfit::diagnosis
