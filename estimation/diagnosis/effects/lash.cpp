// Effect: play in a rig shaft's spline or coupling (catalog effect 8): the shaft becomes a `lash`
// of the same stiffness with a backlash to fit (docs/elements.md "lash"). Where the mean torque
// keeps the play closed and the vibration small, nothing changes; where the transmitted dynamic
// torque exceeds the mean torque, the play opens over part of each cycle and the link softens,
// most near a resonance, so the mode's level and frequency depend on the amplitude. The
// backlash starts at 0.02 deg (exactly linear while the vibration stays on the engaged side) and
// is fitted within 0 .. 3 deg. Attaches to the bare rig shafts rig_dof splits (a plain spring
// that nothing else joins and no torque sensor reads: a lash cannot be read by one in the linear
// mode). On a campaign whose records play several tones the linear mode takes the lash's
// multiple-input form (docs/elements.md): as cheap as the spring while the play stays closed.
#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class Lash final : public Effect {
 public:
  std::string name() const override { return "lash"; }
  std::string physics() const override {
    return "play in a spline or coupling opens where the dynamic torque through it exceeds the mean torque that "
           "holds it closed: the shaft softens over part of each cycle, most near a resonance, so the response "
           "depends on the amplitude";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    const auto& net = *ctx.model.network;
    std::vector<Candidate> out;
    for (const int e : ctx.BareShafts()) {
      const auto& el = *net.elements[static_cast<size_t>(e)];
      std::string text;
      try {
        text = yaml_patch::ReplaceValue(ctx.model_text, net.source_file, {"elements", el.name(), "type"}, "lash");
        text = yaml_patch::InsertMapEntry(text, net.source_file, {"elements", el.name()}, "damping", "0 Nm s/rad");
        text = yaml_patch::InsertMapEntry(text, net.source_file, {"elements", el.name()}, "backlash", "0.02 deg");
      } catch (const std::exception& why) {
        ctx.Skip(name(), el.name(), why);  // a layout the patch cannot edit (an alias or a tag where a value is)
        continue;
      }
      Candidate c = MakeCandidate(*this, el.name(),
                                  "makes " + el.name() + " a lash of the same stiffness (backlash fitted, from 0.02 deg)",
                                  {"level", "fn", "amplitude"}, text);
      c.parameters.push_back(FreeScalar(el.name() + ".backlash", "0 deg", "3 deg", "deg", models::Quantity::Angle));
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeLash() { return std::make_unique<Lash>(); }

}  // namespace ttfit::diagnosis
