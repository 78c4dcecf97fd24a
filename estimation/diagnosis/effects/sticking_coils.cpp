// Effect: arc-spring coils that stick in their guides (dissertation section 3.5.4, the hypothesis
// for the one-stage CD's fn rising with speed, Table 3.8). Centrifugal force presses the coils
// into their guides; where friction holds them, that part of the spring stops deflecting, so the
// spring stiffens as speed rises, and while the coils slip part of each cycle they add hysteresis.
// speed_stiffness and stiffening_law describe the stiffening alone; this effect is the mechanism:
// the damper spring k becomes a free part (2k, from the spring's first node to a new node of
// coils) in series with a segment (2k) that a friction holds, its slip torque a table with one
// knot per test speed. Both parts' stiffnesses and every knot are fitted; the coils' inertia is
// held (a hundredth of the heavier neighbour, so that splitting a part again keeps the scale,
// lowered so that their local mode on 2k + 2k lies at least three times above the fitted bands).
// The segment gets the spring's structural loss when one is across it, held at its value (so
// statically and without friction the two parts are the calibrated spring) even where the CALIB
// fits the spring's: freed as well, it lets the split fit the describing function's error on the
// one-stage TD campaign (its held variant reached a twentieth of the friction law's RSS there,
// and the split with the copy free did worse than the friction law in the virtual test, 0.111
// against 0.088). The slip torques start at what half a degree of the spring holds: a start, not
// a neutral point (the friction adds hysteresis from the first evaluation); not 0, where the
// friction's describing function has no slope to start from. They are fitted within [0, the
// torque of 60 deg of the spring] (far beyond a damper's travel: a knot there would mean fully
// stuck), the segment within [0.5 k, 4 k]: a stiffer segment could hardly stiffen the spring when
// it sticks, and would be a friction with a compliance instead (on the one-stage TD campaign,
// with its loss factor held, a 120 Nm/deg segment beside a 17 Nm/deg spring fitted the friction
// law that way).
#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace ttfit::diagnosis {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

class StickingCoils final : public Effect {
 public:
  std::string name() const override { return "sticking_coils"; }
  std::string physics() const override {
    return "centrifugal force presses arc-spring coils into their guides; where friction holds them, part of the "
           "spring stops deflecting, so the spring stiffens as speed rises and adds hysteresis while it slips";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    if (ctx.speeds_rpm.size() < 2) return out;
    const auto& net = *ctx.model.network;
    const auto& ps = ctx.model.parameters;
    const double w_local = 2 * kPi * 3 * ctx.TopOfBandsHz();
    for (const auto& e : net.elements) {
      if (e->type() != "spring") continue;
      const int index = static_cast<int>(&e - net.elements.data());
      const auto ports = ctx.PortNames(index);
      if (ports.size() != 2 || ports[0].empty() || ports[1].empty()) continue;
      if (!ctx.DamperSpringBetween(ports[0], ports[1])) continue;
      const std::string k_path = e->name() + ".stiffness";
      if (!ps.Find(k_path) || ctx.Has(e->name() + ".stiffening.a")) continue;  // a table or a law: another form
      const std::string ja = ports[0] + ".inertia", jb = ports[1] + ".inertia";
      if (!ctx.Has(ja) || !ctx.Has(jb)) continue;
      const double k = ctx.Value(k_path), j_heavy = std::max(ctx.Value(ja), ctx.Value(jb));
      if (!(k > 0) || !(j_heavy > 0)) continue;
      const double j0 = std::min(1e-2 * j_heavy, 4 * k / (w_local * w_local));
      // the spring's structural loss and the slip speed of the first friction beside it, if any
      // (by the nodes they join: a structural damper across another spring between the same
      // nodes would be taken as this one's)
      std::string loss_factor, loss_reference;
      if (const auto sd = ctx.JoinedBy(ports[0], ports[1], "structural_damper")) {
        const std::string& name = net.elements[static_cast<size_t>(*sd)]->name();
        loss_factor = models::RoundTripNumber(ctx.Value(name + ".loss_factor"));
        loss_reference = QuantityText(ctx.Value(name + ".reference"), "Hz", models::Quantity::AngularSpeed);
      }
      std::optional<double> beside_slip;
      if (const auto fr = ctx.JoinedBy(ports[0], ports[1], "friction")) {
        beside_slip = ctx.Value(net.elements[static_cast<size_t>(*fr)]->name() + ".slip_speed");
      }
      const double slip_speed = beside_slip.value_or(0.3);  // rad/s: the shipped dampers' value
      const auto& kinfo = ps.info(*ps.Find(k_path));
      const std::string k_unit = kinfo.user_unit.empty() ? "Nm/rad" : kinfo.user_unit;
      const auto qk = models::Quantity::Stiffness, qt = models::Quantity::Torque;
      const std::string node = ctx.NewElementName(e->name() + "_coils");
      const std::string segment = ctx.NewElementName(e->name() + "_stuck");
      const std::string friction = ctx.NewElementName(e->name() + "_stick");
      const std::string loss = ctx.NewElementName(e->name() + "_stuck_loss");
      const std::string& source = net.source_file;
      const std::vector<double> start(ctx.speeds_rpm.size(), k * 0.5 * kDeg);
      std::string text;
      try {
        text = yaml_patch::ReplaceValue(ctx.model_text, source, {"elements", e->name(), "between"},
                                        "[" + ports[0] + ", " + node + "]");
        text = yaml_patch::ReplaceValue(text, source, {"elements", e->name(), "stiffness"}, QuantityText(2 * k, k_unit, qk));
        text = yaml_patch::InsertMapEntry(text, source, {"nodes"}, node,
                                          "{inertia: " + QuantityText(j0, "kg m^2", models::Quantity::Inertia) + "}",
                                          "added by ttfit diagnose: coils of " + e->name() + " that can stick");
        text = yaml_patch::InsertMapEntry(text, source, {"elements"}, segment,
                                          "{type: spring, between: [" + node + ", " + ports[1] +
                                              "], stiffness: " + QuantityText(2 * k, k_unit, qk) + "}",
                                          "added by ttfit diagnose: the part of " + e->name() + " that can stick");
        if (!loss_factor.empty()) {
          text = yaml_patch::InsertMapEntry(text, source, {"elements"}, loss,
                                            "{type: structural_damper, across: " + segment + ", loss_factor: " + loss_factor +
                                                ", reference: " + loss_reference + "}",
                                            "added by ttfit diagnose: " + e->name() + "'s loss on its sticking part");
        }
        text = yaml_patch::InsertMapEntry(
            text, source, {"elements"}, friction,
            "{type: friction, between: [" + node + ", " + ports[1] + "], slip_speed: " +
                QuantityText(slip_speed, "rad/s", models::Quantity::AngularSpeed) +
                ", torque: " + SpeedTable(ctx.speeds_rpm, "torque", start, "Nm", qt) + "}",
            "added by ttfit diagnose: what holds " + segment + "'s coils in their guides");
      } catch (const std::exception& why) {
        ctx.Skip(name(), e->name(), why);  // a layout the patch cannot edit (an alias or a tag where a value is)
        continue;
      }
      Candidate c = MakeCandidate(*this, e->name(),
                                  "splits " + e->name() + " (" + QuantityText(k, k_unit, qk) + ") into a free part and " +
                                      segment + ", held by a friction " + friction + " with a knot at every test speed (" +
                                      SpeedList(ctx.speeds_rpm) + "); both stiffnesses and every knot fitted",
                                  {"fn", "zeta", "speed trend"}, text);
      c.replaces_parameter = ctx.FittedParameter(k_path);  // the free part: its own range, from 2k
      c.parameters.push_back(FreeScalar(k_path, QuantityText(k, k_unit, qk), QuantityText(50 * k, k_unit, qk), k_unit, qk,
                                        calibration::Scale::Log));
      c.parameters.push_back(FreeScalar(segment + ".stiffness", QuantityText(0.5 * k, k_unit, qk),
                                        QuantityText(4 * k, k_unit, qk), k_unit, qk, calibration::Scale::Log));
      EffectParameter slip = FreeTable(friction + ".torque", "0 Nm", QuantityText(k * 60 * kDeg, "Nm", qt), "Nm", qt);
      slip.monotone = true;  // the coils' normal force, centrifugal, grows with speed
      c.parameters.push_back(std::move(slip));
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeStickingCoils() { return std::make_unique<StickingCoils>(); }

}  // namespace ttfit::diagnosis
