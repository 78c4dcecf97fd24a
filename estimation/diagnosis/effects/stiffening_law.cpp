// Effect: the centrifugal stiffening law of arc springs, k(Omega) = k (1 + a (Omega /
// Omega_ref)^2) (models::Stiffening, docs/elements.md): the same mechanism as speed_stiffness
// (dissertation section 3.5.4) with two parameters instead of one knot per test speed, so it
// costs less in the BIC and predicts the speeds it was not fitted at. Omega_ref is the highest
// test speed, so `a` reads as the rise there ("+27 % at 2000 rpm"); `a` starts at 0.02 and is
// fitted within [0, 9] (at most ten times as stiff, as speed_stiffness allows). On a `spring`
// its stiffness is freed with it (half to twice its value) when the CALIB holds it: the law's k
// is the stiffness at rest, below the constant a fit found. A `staged_spring`'s stages keep
// whatever the CALIB does with them. Attaches to the damper springs speed_stiffness attaches to
// (a friction, damper or structural damper across the same nodes) with a constant stiffness,
// and to every staged spring (a damper's stage by construction); not where a law is already.
#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <algorithm>
#include <cmath>

namespace ttfit::diagnosis {
namespace {

class StiffeningLaw final : public Effect {
 public:
  std::string name() const override { return "stiffening_law"; }
  std::string physics() const override {
    return "the centrifugal force pressing arc springs into their guides grows with the square of speed, and so "
           "does the part of the coils that sticks: the stiffness rises as k (1 + a (speed / top speed)^2)";
  }
  std::vector<Candidate> Enumerate(const EffectContext& ctx) const override {
    std::vector<Candidate> out;
    if (ctx.speeds_rpm.size() < 2) return out;
    const auto& net = *ctx.model.network;
    const auto& ps = ctx.model.parameters;
    const double top_rpm = std::round(ctx.speeds_rpm.back());
    if (!(top_rpm > 0)) return out;
    for (const auto& e : net.elements) {
      const bool staged = e->type() == "staged_spring";
      if (e->type() != "spring" && !staged) continue;
      if (ctx.Has(e->name() + ".stiffening.a")) continue;
      const auto ports = ctx.PortNames(static_cast<int>(&e - net.elements.data()));
      if (ports.size() != 2) continue;
      if (!staged && !ctx.DamperSpringBetween(ports[0], ports[1])) continue;
      const std::string k_path = e->name() + ".stiffness";
      if (!staged && !ps.Find(k_path)) continue;  // a table: speed_stiffness's form already
      const std::string top = models::RoundTripNumber(top_rpm) + " rpm";
      std::string text;
      try {
        text = yaml_patch::InsertMapEntry(ctx.model_text, net.source_file, {"elements", e->name()}, "stiffening",
                                          "{a: 0.02, ref_speed: " + top + "}");
      } catch (const std::exception& why) {
        ctx.Skip(name(), e->name(), why);  // a layout the patch cannot edit (an alias or a tag where a value is)
        continue;
      }
      Candidate c = MakeCandidate(
          *this, e->name(),
          "adds stiffening: {a, ref_speed: " + top + "} to " + e->name() + " (k (1 + a (speed / " + top + ")^2), a fitted)",
          {"fn", "speed trend"}, text);
      c.parameters.push_back(
          FreeScalar(e->name() + ".stiffening.a", "0", "9", "", models::Quantity::Dimensionless));
      if (!staged && !ctx.IsFree(k_path)) {
        const auto idx = *ps.Find(k_path);
        const double k = ps[idx];
        const std::string unit = ps.info(idx).user_unit.empty() ? "Nm/rad" : ps.info(idx).user_unit;
        const auto q = models::Quantity::Stiffness;
        EffectParameter pk = FreeScalar(k_path, QuantityText(0.5 * k, unit, q), QuantityText(2 * k, unit, q), unit, q);
        pk.baseline_si = k;
        c.parameters.push_back(std::move(pk));
      }
      out.push_back(std::move(c));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Effect> MakeStiffeningLaw() { return std::make_unique<StiffeningLaw>(); }

}  // namespace ttfit::diagnosis
