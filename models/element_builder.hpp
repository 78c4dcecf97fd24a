// What an element factory gets while a model file is loaded: its YAML, node lookup, and
// parameter registration (path "<element>.<key>", in SI, remembering the user's unit).
#pragma once

#include "models/config_node.hpp"
#include "models/element.hpp"
#include "models/parameters.hpp"

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ttfit::models {

enum class Sign { Any, Positive, NonNegative };

// A parameter that is either one value or a table of values against mean speed (or another
// abscissa). Table knots are parameters "<element>.<key>[i]"; the abscissae are fixed.
struct ScalarOrTable {
  bool is_table = false;
  int scalar_index = -1;
  std::vector<double> x;        // abscissae (SI), strictly increasing
  std::vector<int> y_indices;   // parameter indices of the knot values
  // Value at abscissa xq: linear interpolation, clamped at the ends.
  double Evaluate(const double* p, double xq) const;
  // d value / d xq (0 outside the table).
  double Slope(const double* p, double xq) const;
};

// The centrifugal stiffening law of arc springs pressed into their guides (optional key
// `stiffening: {a: 0.3, ref_speed: 2000 rpm}` of spring and staged_spring): the stiffness is
// multiplied by 1 + a (Omega / Omega_ref)^2, Omega the element's mean speed at the operating
// point; a >= 0 (dimensionless, the relative rise at Omega_ref), Omega_ref > 0. Both are
// parameters "<name>.stiffening.a" and "<name>.stiffening.ref_speed".
struct Stiffening {
  int a = -1, ref = -1;  // parameter indices; -1: no law (factor 1)
  bool present() const { return a >= 0; }
  double Factor(const double* p, double omega) const {
    if (a < 0) return 1.0;
    const double r = omega / p[ref];
    return 1.0 + p[a] * r * r;
  }
};

class ElementBuilder {
 public:
  using NodeLookup = std::function<int(const ConfigNode& where, const std::string& name)>;

  ElementBuilder(std::string name, ConfigNode spec, ParameterSet& params, NodeLookup lookup,
                 std::function<const Element*(const std::string&)> find_element, bool pinned = false)
      : name_(std::move(name)), spec_(std::move(spec)), params_(params), lookup_(std::move(lookup)),
        find_element_(std::move(find_element)), pinned_(pinned) {}

  const std::string& name() const { return name_; }
  // The model's `pinned:` list names this element (ElementType::Pinning::Builder): the factory
  // builds the pinned hardware (a CPA: pendulums held, their inertia lumped into the host).
  bool pinned() const { return pinned_; }
  const ConfigNode& spec() const { return spec_; }
  ParameterSet& parameters() { return params_; }

  // Node named by spec[key] (a string); "ground" gives kGround.
  int Node(const std::string& key) const;
  // Nodes named by the list spec[key], e.g. between: [a, b]; checks the count.
  std::vector<int> Nodes(const std::string& key, size_t count) const;
  int NodeByName(const ConfigNode& where, const std::string& node_name) const { return lookup_(where, node_name); }

  // Registers the required parameter spec[key] as "<name>.<key>".
  int Parameter(const std::string& key, Quantity q, Sign sign);
  // Optional parameter with a default in SI.
  int Parameter(const std::string& key, Quantity q, Sign sign, double default_si);
  // Registers a parameter under "<name>.<sub_path>" with a value computed by the factory (not
  // written in the file: ValueLocation::Form::Derived).
  int DerivedParameter(const std::string& sub_path, Quantity q, Sign sign, double value_si,
                       const std::string& user_unit, const ConfigNode& where);
  // Registers a parameter under "<name>.<sub_path>" whose value the factory read itself from
  // the file at `location` (a list item, a key of a nested map: ConfigNode::ScalarLocation,
  // ListItemLocation, DefaultLocation); the user unit is the location's.
  int ParameterAt(const std::string& sub_path, Quantity q, Sign sign, double value_si, const ValueLocation& location,
                  const ConfigNode& where);
  // spec[key] is a value ("2 Nm") or {table: {speed: [...] rpm, <key>: [...] Nm}}.
  ScalarOrTable ParameterOrTable(const std::string& key, Quantity q, Sign sign,
                                 const std::string& x_key = "speed", Quantity xq = Quantity::AngularSpeed);
  // The optional spec[stiffening] law (none without the key).
  Stiffening OptionalStiffening();

  const Element* FindElement(const std::string& element_name) const { return find_element_(element_name); }

  void Emit(std::unique_ptr<Element> e) { elements_.push_back(std::move(e)); }
  void Emit(std::unique_ptr<Constraint> c) { constraints_.push_back(std::move(c)); }
  std::vector<std::unique_ptr<Element>>& emitted_elements() { return elements_; }
  std::vector<std::unique_ptr<Constraint>>& emitted_constraints() { return constraints_; }

 private:
  ParameterInfo Info(const std::string& sub_path, Quantity q, Sign sign, const ConfigNode& where,
                     const std::string& unit, ValueLocation location) const;

  std::string name_;
  ConfigNode spec_;
  ParameterSet& params_;
  NodeLookup lookup_;
  std::function<const Element*(const std::string&)> find_element_;
  std::vector<std::unique_ptr<Element>> elements_;
  std::vector<std::unique_ptr<Constraint>> constraints_;
  bool pinned_ = false;
};

// The element registry: type name -> factory. Adding an element type is one line in
// element_registry.cpp.
struct ElementType {
  // What the model's `pinned:` list (docs/model_format.md "Pinned hardware") does to it:
  //   None    - cannot be pinned (a one-line error);
  //   Nodes   - a two-port element `between: [a, b]`: replaced by the constraint that a and b
  //             turn as one; its values are not read (no parameters), and elements acting
  //             `across` it go with it (they would carry nothing);
  //   Builder - the factory builds it pinned (ElementBuilder::pinned()).
  enum class Pinning { None, Nodes, Builder };
  std::string name;
  std::string summary;
  std::set<std::string> keys;   // keys the factory accepts besides 'type'
  std::function<void(ElementBuilder&)> build;
  bool built_late = false;      // built after all others (refers to other elements)
  Pinning pinning = Pinning::None;
};

const std::vector<ElementType>& ElementTypes();
const ElementType* FindElementType(const std::string& name);

}  // namespace ttfit::models
