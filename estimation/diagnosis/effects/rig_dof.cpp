// Effect: a torsional degree of freedom of the rig that the model lumps away: a flange, coupling
// or torque meter part way along a shaft, an inertia between two compliances, which adds a mode
// (the output-shaft mode of a test cell). The shaft's spring k becomes two springs in series, the
// first 2k (held), the second (free, with a damping) to a new node whose inertia is free; at the
// start the two give k statically, so below the new mode the model is the calibrated one (with a
// little damping across the shaft, a quarter of the part's 2 % of critical), and
// the new mode starts at the top of the CALIB's bands (where the fit can pull it into them).
#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/units.hpp"

#include <algorithm>
#include <cmath>

namespace ttfit::diagnosis {
namespace {

constexpr double kPi = 3.14159265358979323846;

class RigDof final : public Effect {
 public:
  std::string name() const override { return "rig_dof"; }
  std::string physics() const override {
    return "a part of the rig the model lumps away (a flange, coupling or torque meter part way along a shaft) is an "
           "inertia between two compliances: it adds a torsional mode, and the shaft's response above it";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    const auto& net = *ctx.model.network;
    // where the new mode starts: the top of the fitted bands (100 Hz without bands)
    const double w = 2 * kPi * ctx.TopOfBandsHz();
    std::vector<Candidate> out;
    // a plain spring (a spring_damper's damping would have to be split as well) that no torque
    // sensor reads (a split would move the meter to one side of the new part), bare (a damper's
    // spring has its friction, loss or damping beside it, which a split would leave on one part)
    for (const int e : ctx.BareShafts()) {
      const auto& el = *net.elements[static_cast<size_t>(e)];
      const auto ports = ctx.PortNames(e);
      const std::string k_path = el.name() + ".stiffness";
      const double k = ctx.Value(k_path);
      const std::string ja = ports[0] + ".inertia", jb = ports[1] + ".inertia";
      if (!(k > 0) || !ctx.Has(ja) || !ctx.Has(jb)) continue;
      const double j_side = std::min(ctx.Value(ja), ctx.Value(jb)), j_max = std::max(ctx.Value(ja), ctx.Value(jb));
      if (!(j_side > 0)) continue;
      // the new node's inertia that puts its mode (on springs 2k and 2k) at the top of the bands;
      // when that would take more than half the heavier neighbour's inertia (a stiff shaft: its
      // part's mode lies above the bands whatever it is), a light part, a hundredth of the
      // lighter neighbour, so the start is the calibrated model but for a little mass
      const double j_lo = 1e-3 * j_side, j_hi = j_max;
      const double j_top = 4 * k / (w * w);
      const double j0 = j_top <= 0.5 * j_hi ? std::max(j_top, 2 * j_lo) : 1e-2 * j_side;
      const double c0 = 2 * 0.02 * std::sqrt(4 * k * j0);  // 2 % of critical on the new mode
      const auto& kinfo = ctx.model.parameters.info(ctx.model.parameters.Index(k_path));
      const std::string k_unit = kinfo.user_unit.empty() ? "Nm/rad" : kinfo.user_unit;
      const std::string node = ctx.NewElementName(el.name() + "_mid");
      const std::string spring = ctx.NewElementName(el.name() + "_rig");
      const std::string source = net.source_file;
      std::string text;
      try {
        text = yaml_patch::ReplaceValue(ctx.model_text, source, {"elements", el.name(), "between"},
                                        "[" + ports[0] + ", " + node + "]");
        text = yaml_patch::ReplaceValue(text, source, {"elements", el.name(), "stiffness"},
                                        QuantityText(2 * k, k_unit, models::Quantity::Stiffness));
        text = yaml_patch::InsertMapEntry(text, source, {"nodes"}, node,
                                          "{inertia: " + QuantityText(j0, "kg m^2", models::Quantity::Inertia) + "}",
                                          "added by ttfit diagnose: a rig part along " + el.name());
        text = yaml_patch::InsertMapEntry(
            text, source, {"elements"}, spring,
            "{type: spring_damper, between: [" + node + ", " + ports[1] + "], stiffness: " +
                QuantityText(2 * k, k_unit, models::Quantity::Stiffness) +
                ", damping: " + QuantityText(c0, "Nm s/rad", models::Quantity::Damping) + "}",
            "added by ttfit diagnose: the rest of " + el.name() + " (" + el.name() + " holds the first part)");
      } catch (const std::exception& why) {
        ctx.Skip(name(), el.name(), why);  // a layout the patch cannot edit (an alias or a tag where a value is)
        continue;
      }
      Candidate c = MakeCandidate(*this, el.name(),
                                  "splits " + el.name() + " (" + QuantityText(k, k_unit, models::Quantity::Stiffness) +
                                      ") at a new node " + node + " (inertia and the second part's stiffness and damping free)",
                                  {"fn (an added mode)", "level above it"}, text);
      EffectParameter pj = FreeScalar(node + ".inertia", QuantityText(j_lo, "kg m^2", models::Quantity::Inertia),
                                      QuantityText(j_hi, "kg m^2", models::Quantity::Inertia), "kg m^2", models::Quantity::Inertia,
                                      calibration::Scale::Log);
      pj.baseline_si = 0;
      EffectParameter pk = FreeScalar(spring + ".stiffness", QuantityText(0.2 * k, k_unit, models::Quantity::Stiffness),
                                      QuantityText(100 * k, k_unit, models::Quantity::Stiffness), k_unit,
                                      models::Quantity::Stiffness, calibration::Scale::Log);
      pk.baseline_si = 2 * k;
      EffectParameter pc = FreeScalar(spring + ".damping", QuantityText(1e-3 * c0, "Nm s/rad", models::Quantity::Damping),
                                      QuantityText(1e3 * c0, "Nm s/rad", models::Quantity::Damping), "Nm s/rad",
                                      models::Quantity::Damping, calibration::Scale::Log);
      pc.baseline_si = 0;
      c.parameters = {pj, pk, pc};
      c.rewritten = {k_path};  // 2k, in series with the new 2k: k statically
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeRigDof() { return std::make_unique<RigDof>(); }

}  // namespace ttfit::diagnosis
