// Effect: Coulomb friction between two nodes that have none (spring coils rubbing in their
// guides, a seal): a constant `friction` element. Its describing function makes the damping
// depend on the excitation amplitude, which viscous damping does not.
#include "estimation/diagnosis/effect.hpp"

#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class CoulombFriction final : public Effect {
 public:
  std::string name() const override { return "coulomb_friction"; }
  std::string physics() const override {
    return "dry friction between two nodes (coils rubbing in their guides, a seal) dissipates per cycle in "
           "proportion to the slip, so its damping falls as the amplitude rises";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    for (const auto& pair : ctx.NodePairs()) {
      if (ctx.Joined(pair.a, pair.b, "friction")) continue;
      const std::string el = ctx.NewElementName("friction_" + pair.name);
      Candidate c = MakeCandidate(
          *this, pair.a + "-" + pair.b,
          "adds " + el + ": a constant Coulomb friction between " + pair.a + " and " + pair.b + " (across " +
              pair.element + ")",
          {"zeta", "level", "amplitude"},
          ctx.WithElement(el,
                          "{type: friction, between: [" + pair.a + ", " + pair.b + "], torque: 0.2 Nm, slip_speed: 0.3 rad/s}",
                          "added by ttfit diagnose: Coulomb friction across " + pair.element));
      c.parameters.push_back(FreeScalar(el + ".torque", "0 Nm", "50 Nm", "Nm", models::Quantity::Torque));
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeCoulombFriction() { return std::make_unique<CoulombFriction>(); }

}  // namespace ttfit::diagnosis
