// Effect: inertia a node carries that the model does not count (ATF dragged along with a shell,
// reflected fluid inertia on the turbine, a flange the lumping left out). Frees the node's
// inertia between its own value and twice it: the added part may not exceed the node's own.
#include "estimation/diagnosis/effect.hpp"

namespace ttfit::diagnosis {
namespace {

class AddedInertia final : public Effect {
 public:
  std::string name() const override { return "added_inertia"; }
  std::string physics() const override {
    return "inertia the model does not count on a node (ATF carried with a shell, reflected fluid inertia, a part "
           "left out of the lumping) lowers the modes that node takes part in";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    for (const auto& node : ctx.model.network->nodes) {
      const std::string path = node.name + ".inertia";
      if (!ctx.Has(path) || ctx.IsFree(path)) continue;
      const double j = ctx.Value(path);
      if (!(j > 0)) continue;
      const auto& info = ctx.model.parameters.info(ctx.model.parameters.Index(path));
      const std::string unit = info.user_unit.empty() ? "kg m^2" : info.user_unit;
      Candidate c = MakeCandidate(*this, node.name,
                                  "frees the inertia of node " + node.name + " (from its own " +
                                      QuantityText(j, unit, models::Quantity::Inertia) + " up to twice that)",
                                  {"fn", "level"}, ctx.model_text);
      EffectParameter p = FreeScalar(path, QuantityText(j, unit, models::Quantity::Inertia),
                                     QuantityText(2 * j, unit, models::Quantity::Inertia), unit, models::Quantity::Inertia);
      p.baseline_si = j;
      c.parameters.push_back(p);
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeAddedInertia() { return std::make_unique<AddedInertia>(); }

}  // namespace ttfit::diagnosis
