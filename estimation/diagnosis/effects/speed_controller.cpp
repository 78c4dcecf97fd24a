// Effect: the dynamometer's PI speed controller, when the model has none: its integral action
// and the dyno inertia make a ~1 Hz mode and shape the TTFRF's low-frequency level. Attached to
// the node with the largest inertia (the dyno), gains fitted on a log scale.
#include "estimation/diagnosis/effect.hpp"

#include "models/units.hpp"

namespace ttfit::diagnosis {
namespace {

class SpeedController final : public Effect {
 public:
  std::string name() const override { return "speed_controller"; }
  std::string physics() const override {
    return "the dyno's PI speed controller holds the output speed; with the dyno inertia its integral gain makes "
           "a low mode (~1 Hz) that sets the TTFRF's level at the lowest tones";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    const auto& net = *ctx.model.network;
    for (const auto& e : net.elements) {
      if (e->type() == "pi_speed_controller" || e->type() == "speed_source") return {};
    }
    int heaviest = -1;
    double j_max = 0;
    for (int n = 0; n < net.num_nodes(); ++n) {
      const std::string path = net.nodes[static_cast<size_t>(n)].name + ".inertia";
      if (ctx.Has(path) && ctx.Value(path) > j_max) j_max = ctx.Value(path), heaviest = n;
    }
    if (heaviest < 0) return {};
    const std::string node = net.nodes[static_cast<size_t>(heaviest)].name;
    const std::string el = ctx.NewElementName("speed_control");
    Candidate c = MakeCandidate(
        *this, node, "adds " + el + ": a PI speed controller on " + node, {"low-frequency level", "fn (low mode)"},
        ctx.WithElement(el, "{type: pi_speed_controller, node: " + node + ", kp: 5 Nm s/rad, ki: 50 Nm/rad}",
                        "added by ttfit diagnose: the dyno's speed controller"));
    c.parameters = {FreeScalar(el + ".kp", "0.1 Nm s/rad", "200 Nm s/rad", "Nm s/rad", models::Quantity::Damping,
                               calibration::Scale::Log),
                    FreeScalar(el + ".ki", "1 Nm/rad", "2000 Nm/rad", "Nm/rad", models::Quantity::ControllerIntegral,
                               calibration::Scale::Log)};
    return {c};
  }
};

}  // namespace

std::unique_ptr<Effect> MakeSpeedController() { return std::make_unique<SpeedController>(); }

}  // namespace ttfit::diagnosis
