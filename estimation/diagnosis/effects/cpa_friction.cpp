// Effect: Coulomb friction of the CPA's pendulums (rollers that stick at low excitation:
// dissertation chapter 5, the anti-resonance that moves in order and narrows at low dynamic
// torque). Adds (or frees) the absorber's `friction`.
#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class CpaFriction final : public Effect {
 public:
  std::string name() const override { return "cpa_friction"; }
  std::string physics() const override {
    return "dry friction of the pendulums' rollers holds them at low excitation, so the anti-resonance moves and "
           "narrows as the dynamic torque falls";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    const auto& net = *ctx.model.network;
    for (const auto& e : net.elements) {
      // A pinned CPA (the model's `pinned:` list) has no pendulum coordinate: nothing to hold.
      if (e->type() != "cpa" || e->NumExtraDofs() == 0) continue;
      const std::string path = e->name() + ".friction";
      if (ctx.IsFree(path) || (ctx.Has(path) && ctx.Value(path) > 0)) continue;
      const bool has_key = yaml_patch::Has(ctx.model_text, {"elements", e->name(), "friction"});
      Candidate c = MakeCandidate(
          *this, e->name(), "adds Coulomb friction to the pendulums of " + e->name(),
          {"antiresonance order", "antiresonance depth", "amplitude"},
          has_key ? yaml_patch::ReplaceValue(ctx.model_text, net.source_file, {"elements", e->name(), "friction"}, "0.01 Nm")
                  : yaml_patch::InsertMapEntry(ctx.model_text, net.source_file, {"elements", e->name()}, "friction",
                                               "0.01 Nm"));
      c.parameters.push_back(FreeScalar(path, "0 Nm", "5 Nm", "Nm", models::Quantity::Torque));
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeCpaFriction() { return std::make_unique<CpaFriction>(); }

}  // namespace ttfit::diagnosis
