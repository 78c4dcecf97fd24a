// The effect catalog of `ttfit diagnose` (docs/diagnosis.md): physical effects a calibrated
// model may be missing. An Effect looks at the calibrated model (its network and its YAML text)
// and the campaign (the CALIB, the operating points' speeds) and proposes Candidates: the model
// text patched with the effect at one place (a node, a pair of nodes, a friction element, a
// CPA, ...) and the few parameters the fit must free for it. Diagnosis fits each candidate and
// ranks them (estimation/diagnosis/diagnose.hpp).
//
// Adding an effect: one source file in estimation/diagnosis/effects/ defining a class derived
// from Effect and a factory, and one line in effects/registry.cpp. Effects know no measurements
// and no solver: they only patch text and declare parameters.
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "models/network.hpp"

#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ttfit::diagnosis {

// What an effect may look at. All references outlive the Enumerate call.
struct EffectContext {
  const models::Model& model;             // the calibrated model (values: the last fit's)
  const std::string& model_text;          // its YAML text, the values spliced in
  const calibration::CalibConfig& calib;  // the CALIB being diagnosed
  std::vector<double> speeds_rpm;         // operating points' speeds, ascending, distinct
  std::vector<std::string>* skipped = nullptr;  // where Skip writes (the round's `skipped`)

  // An effect leaves `target` out because the model file's text cannot be patched there (an
  // alias, a tag where a value is): "effect on target: not patched: why", so the user sees it.
  void Skip(const std::string& effect, const std::string& target, const std::exception& why) const;

  // True when `path` is a free parameter of the CALIB, or a knot of one of its fitted tables.
  bool IsFree(const std::string& path) const;
  // Index of the CALIB table fitting the knots of `prefix`, if any.
  std::optional<int> FittedTable(const std::string& prefix) const;
  // Index of the CALIB parameter `path`, if any.
  std::optional<int> FittedParameter(const std::string& path) const;
  // `base` if no element or node has that name (in the network, or as a key of the file's
  // `elements` or `nodes`: pinned elements too), else base_2, base_3, ...
  std::string NewElementName(const std::string& base) const;
  // The value of a parameter (SI) and its path's existence.
  double Value(const std::string& path) const { return model.parameters.Get(path); }
  bool Has(const std::string& path) const { return model.parameters.Find(path).has_value(); }
  // Node names of element e's two ports ("" for ground); empty when it has not two ports.
  std::vector<std::string> PortNames(int element) const;

  // Every pair of nodes (neither the ground) joined by at least one two-port element that
  // shares its nodes' mean speed (not a torque converter), in
  // element order: the nodes and the first element between them ("name" for naming a new
  // element). With `across_two`, also the pairs two such elements in series join (a-b-c gives
  // a-c: across both stages of a damper) when both have a stiffness and those lie within a
  // factor of 10 of each other, element "e1+e2", name "a_c".
  struct NodePair {
    std::string a, b, element, name;
  };
  std::vector<NodePair> NodePairs(bool across_two = false) const;
  // True when `pinned` constraints (the model's `pinned:` list, pinned elements) hold nodes a
  // and b together, directly or through a chain of pins: NodePairs skips them.
  bool PinnedTogether(const std::string& a, const std::string& b) const;
  // True when an element of `type` joins nodes a and b (either order).
  bool Joined(const std::string& a, const std::string& b, const std::string& type) const {
    return JoinedBy(a, b, type).has_value();
  }
  // The first element of `type` that joins nodes a and b (either order), if any.
  std::optional<int> JoinedBy(const std::string& a, const std::string& b, const std::string& type) const;
  // True when a friction, damper or structural damper joins nodes a and b: a spring between them
  // is a damper's spring (coils in guides), not a bare shaft.
  bool DamperSpringBetween(const std::string& a, const std::string& b) const {
    return Joined(a, b, "friction") || Joined(a, b, "damper") || Joined(a, b, "structural_damper");
  }
  // The bare rig shafts, in element order: every plain `spring` between two nodes (not the
  // ground, not pinned together) that nothing else joins (a damper's spring has its friction,
  // loss or damping beside it), that no torque sensor reads, and whose stiffness is a constant
  // (no table, no stiffening law) the CALIB does not free.
  std::vector<int> BareShafts() const;
  // The top of the CALIB's fitted bands (Hz), 100 Hz without bands.
  double TopOfBandsHz() const;
  // model_text with the element `name: spec` added to `elements` (a comment on its line).
  std::string WithElement(const std::string& name, const std::string& spec, const std::string& comment) const;
};

// One parameter a candidate frees. Quantity texts are in the user's units ("0.01 Nm/rpm").
struct EffectParameter {
  std::string path;                 // parameter path, or a table prefix when `table`
  bool table = false;               // every knot of the table is fitted
  std::string lower, upper;         // bounds of the fit (the plausible range)
  calibration::Scale scale = calibration::Scale::Linear;
  std::string unit;                 // the user unit the value is reported in
  models::Quantity quantity = models::Quantity::Dimensionless;
  double baseline_si = 0;           // the value that means "no effect" (0, or the node's own
                                    // inertia): the effect's size is value - baseline
  bool monotone = false;            // a new table whose knots are penalised where they fall
                                    // with speed (the CALIB's `monotone: true`)
};

struct Candidate {
  std::string effect;               // registry name, e.g. "viscous_damping"
  std::string target;               // where it attaches, e.g. "pump_turbine-hub"
  std::string change;               // one line: what the patch does to the model
  std::string physics;              // one sentence of physics
  std::vector<std::string> signature;  // features it can move: fn, zeta, level, antiresonance
  std::string model_text;           // the calibrated model's text with the effect added
  std::vector<EffectParameter> parameters;
  // A CALIB table the patch re-knots (index into calib.tables): replaced by the effect's table
  // parameter of the same prefix (its fixed_knots dropped).
  std::optional<int> replaces_table;
  // A CALIB parameter the patch turns into a table, or gives a new meaning and range (a spring's
  // free part; index into calib.parameters): removed from the fit, the effect's parameters fitted
  // instead (its prior and start value do not carry over).
  std::optional<int> replaces_parameter;
  // Parameters of the model the patch changes without freeing them (a shaft split in two keeps
  // its static stiffness with each part twice as stiff): everything else keeps its value.
  std::vector<std::string> rewritten;
};

class Effect {
 public:
  virtual ~Effect() = default;
  virtual std::string name() const = 0;
  // One sentence: what physics the effect stands for.
  virtual std::string physics() const = 0;
  // Every place the effect may attach in this model, as candidates. None where it makes no
  // sense (the effect is there already, its parameters are free already).
  virtual std::vector<Candidate> Enumerate(const EffectContext& context) const = 0;
};

// Every effect of the catalog, in registry order (effects/registry.cpp).
const std::vector<std::unique_ptr<Effect>>& EffectCatalog();

// Helpers for effects.
// "0.01 Nm/rpm" from SI in `unit`, shortest round-trip digits.
std::string QuantityText(double si, const std::string& unit, models::Quantity q);
// A candidate of `effect` at `target`: its name, physics sentence and these fields.
Candidate MakeCandidate(const Effect& effect, std::string target, std::string change, std::vector<std::string> signature,
                        std::string model_text);
// A scalar parameter the candidate frees, bounds in the user's unit.
EffectParameter FreeScalar(std::string path, std::string lower, std::string upper, std::string unit, models::Quantity q,
                           calibration::Scale scale = calibration::Scale::Linear);
// A table (every knot) the candidate frees.
EffectParameter FreeTable(std::string prefix, std::string lower, std::string upper, std::string unit, models::Quantity q);
// A speed table with one knot per speed: "{table: {speed: [750 rpm, ...], <key>: [v unit, ...]}}";
// `values_si` per speed, written in `unit`.
std::string SpeedTable(const std::vector<double>& speeds_rpm, const std::string& key, const std::vector<double>& values_si,
                       const std::string& unit, models::Quantity q);
// "750 rpm, 1250 rpm, ..." (for change texts).
std::string SpeedList(const std::vector<double>& speeds_rpm);
// A candidate that makes `element`.`key` a table over the context's test speeds, starting from
// `values_si` (one per speed, written in `unit`), and fits every knot within [lower, upper]; a
// CALIB parameter or table at that path is replaced. The key is inserted when the element's
// spec does not write it.
Candidate SpeedTableCandidate(const Effect& effect, const EffectContext& ctx, const std::string& element,
                              const std::string& key, const std::vector<double>& values_si, const std::string& unit,
                              models::Quantity q, const std::string& lower, const std::string& upper,
                              std::vector<std::string> signature);

}  // namespace ttfit::diagnosis
