#include "models/model_loader.hpp"

#include "models/config_node.hpp"
#include "models/element_builder.hpp"
#include "models/elements/pinned.hpp"
#include "models/error.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <numeric>
#include <set>

namespace ttfit::models {
namespace {

class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(static_cast<size_t>(n)) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int a) {
    while (parent_[static_cast<size_t>(a)] != a) a = parent_[static_cast<size_t>(a)] = parent_[static_cast<size_t>(parent_[static_cast<size_t>(a)])];
    return a;
  }
  void Join(int a, int b) { parent_[static_cast<size_t>(Find(a))] = Find(b); }

 private:
  std::vector<int> parent_;
};

std::string KnownTypes() {
  std::vector<std::string> names;
  for (const auto& t : ElementTypes()) names.push_back(t.name);
  return fmt::format("{}", fmt::join(names, ", "));
}

std::string PinnableTypes() {
  std::vector<std::string> names;
  for (const auto& t : ElementTypes()) {
    if (t.pinning != ElementType::Pinning::None) names.push_back(t.name);
  }
  return fmt::format("{}", fmt::join(names, ", "));
}

// Names become parameter paths ("<name>.stiffness", "<name>.torque[2]") and CSV columns: no
// '.', '[', control characters (NUL included), and not empty.
void CheckName(const ConfigNode& where, const std::string& name) {
  if (name.empty()) where.Fail("empty name");
  if (name.find('.') != std::string::npos || name.find('[') != std::string::npos) {
    where.Fail(fmt::format("name '{}' may not contain '.' or '['", name));
  }
  for (const unsigned char ch : name) {
    if (ch < 0x20 || ch == 0x7f) where.Fail(fmt::format("name '{}' may not contain control characters", name));
  }
}

void LoadNodes(const ConfigNode& root, Network& net, ParameterSet& params) {
  const ConfigNode nodes = root.Child("nodes");
  for (const auto& [name, spec] : nodes.Entries()) {
    if (name == "ground") spec.Fail("'ground' is reserved for the fixed reference and cannot be a node");
    CheckName(spec, name);
    Node n;
    n.name = name;
    n.source = fmt::format("{}:{}", spec.file(), spec.line());
    // Constructed, not assigned: assigning a YAML::Node writes through into the tree (it
    // replaced this node's map by its inertia scalar, so angle/speed were silently lost).
    if (spec.IsMap()) spec.CheckKeys({"inertia", "angle", "speed"});
    const ConfigNode inertia_node = spec.IsMap() ? spec.Child("inertia") : spec;
    if (spec.IsMap()) {
      n.initial_angle = spec.Quantity("angle", Quantity::Angle, 0.0);
      n.initial_speed = spec.Quantity("speed", Quantity::AngularSpeed, 0.0);
    }
    const double J = inertia_node.AsQuantity(Quantity::Inertia);
    if (!(J > 0)) inertia_node.Fail(fmt::format("inertia must be > 0 (got {})", inertia_node.Scalar()));
    ParameterInfo info;
    info.path = name + ".inertia";
    info.quantity = Quantity::Inertia;
    info.user_unit = UnitOf(inertia_node.Scalar());
    info.source = fmt::format("{}:{}", inertia_node.file(), inertia_node.line());
    info.location = inertia_node.ScalarLocation();  // `hub: 0.015 kg m^2` or {inertia: ...}
    info.positive = true;
    n.inertia = params.Add(std::move(info), J);
    net.nodes.push_back(std::move(n));
  }
  if (net.nodes.empty()) nodes.Fail("a model needs at least one node");
}

// What variants (docs/model_format.md "Variants") pass down to the base they load: the files
// on the way (a cycle is an error) and their `pinned:` items, which pin elements of the base.
struct Chain {
  std::vector<std::string> files;
  std::vector<ConfigNode> pinned_items;
};

// The model's `pinned:` list with the items of the variants above it: element names of this
// file, each once.
std::set<std::string> LoadPinnedList(const ConfigNode& root, const Chain& chain) {
  std::vector<ConfigNode> items = chain.pinned_items;
  if (const auto list = root.Optional("pinned")) {
    if (!list->IsSequence()) list->Fail("pinned must be a list of element names, e.g. pinned: [straight_spring]");
    for (const auto& item : list->Items()) items.push_back(item);
  }
  std::set<std::string> pinned;
  const auto elements = root.Child("elements");
  for (const auto& item : items) {
    const std::string name = item.Scalar();
    if (!elements.Has(name)) {
      item.Fail(item.file() == root.file() ? fmt::format("pinned: '{}' is not an element of this model", name)
                                           : fmt::format("pinned: '{}' is not an element of the base model {}", name, root.file()));
    }
    if (!pinned.insert(name).second) item.Fail(fmt::format("pinned: '{}' is pinned twice (in this file or the models it builds on)", name));
  }
  return pinned;
}

// A pinned two-port element (ElementType::Pinning::Nodes): the constraint that its nodes turn
// as one, under the element's name. Its other keys are checked by the caller but not read.
void EmitPinnedNodes(const std::string& name, ElementBuilder& b) {
  b.Emit(std::make_unique<Pinned>(name, b.Nodes("between", 2)));
}

void LoadElements(const ConfigNode& root, Network& net, ParameterSet& params, const std::set<std::string>& pinned) {
  const auto lookup = [&net](const ConfigNode& where, const std::string& n) -> int {
    if (n == "ground") return kGround;
    if (auto i = net.FindNode(n)) return *i;
    where.Fail(fmt::format("undefined node '{}'", n));
  };
  const auto find_element = [&net](const std::string& n) -> const Element* {
    auto i = net.FindElement(n);
    return i ? net.elements[static_cast<size_t>(*i)].get() : nullptr;
  };
  auto entries = root.Child("elements").Entries();
  std::set<std::string> names;
  for (const auto& n : net.nodes) names.insert(n.name);
  // Two passes: elements that refer to other elements (built_late) come second.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& [name, spec] : entries) {
      if (!spec.IsMap()) spec.Fail("an element must be a mapping with a 'type'");
      const ConfigNode type_node = spec.Child("type");
      const std::string type = type_node.Scalar();
      const ElementType* et = FindElementType(type);
      if (!et) type_node.Fail(fmt::format("unknown element type '{}' (known: {})", type, KnownTypes()));
      if (et->built_late != (pass == 1)) continue;
      CheckName(spec, name);
      if (!names.insert(name).second) spec.Fail(fmt::format("duplicate name '{}' (already a node or element)", name));
      std::set<std::string> allowed = et->keys;
      allowed.insert("type");
      spec.CheckKeys(allowed);
      // An element acting across pinned hardware (a structural loss across a pinned spring)
      // would carry nothing: it goes with it.
      if (const auto across = spec.Optional("across"); across && pinned.count(across->Scalar())) continue;
      const bool is_pinned = pinned.count(name) > 0;
      if (is_pinned && et->pinning == ElementType::Pinning::None) {
        spec.Fail(fmt::format("pinned: a '{}' element cannot be pinned (pinnable: {})", type, PinnableTypes()));
      }
      ElementBuilder b(name, spec, params, lookup, find_element, is_pinned);
      if (is_pinned && et->pinning == ElementType::Pinning::Nodes) {
        EmitPinnedNodes(name, b);
      } else {
        et->build(b);
      }
      for (auto& e : b.emitted_elements()) net.elements.push_back(std::move(e));
      for (auto& c : b.emitted_constraints()) net.constraints.push_back(std::move(c));
    }
  }
}

void LoadSensors(const ConfigNode& root, Network& net, const std::set<std::string>& pinned) {
  auto sensors = root.Optional("sensors");
  if (!sensors) return;
  for (const auto& [name, spec] : sensors->Entries()) {
    CheckName(spec, name);
    spec.CheckKeys({"torque_of", "speed_of"});
    Sensor s;
    s.name = name;
    if (auto t = spec.Optional("torque_of")) {
      s.kind = Sensor::Kind::Torque;
      std::vector<ConfigNode> items = t->IsSequence() ? t->Items() : std::vector<ConfigNode>{*t};
      for (const auto& it : items) {
        auto e = net.FindElement(it.Scalar());
        if (!e && pinned.count(it.Scalar())) {
          it.Fail(fmt::format("'{}' is pinned: pinned hardware is a constraint and carries no torque of its own to read",
                              it.Scalar()));
        }
        if (!e) it.Fail(fmt::format("undefined element '{}'", it.Scalar()));
        if (net.elements[static_cast<size_t>(*e)]->AsStickSlip()) {
          it.Fail(fmt::format("'{}' is a stick-slip clutch: stuck, it carries a constraint torque no sensor reads; put the sensor on an "
                              "element in series, or sample '{}.tau' in a time simulation", it.Scalar(), it.Scalar()));
        }
        s.elements.push_back(*e);
      }
    } else if (auto sp = spec.Optional("speed_of")) {
      s.kind = Sensor::Kind::Speed;
      auto n = net.FindNode(sp->Scalar());
      if (!n) sp->Fail(fmt::format("undefined node '{}'", sp->Scalar()));
      s.node = *n;
    } else {
      spec.Fail("a sensor needs 'torque_of' (element names) or 'speed_of' (a node)");
    }
    net.sensors.push_back(std::move(s));
  }
}

void CheckConnected(const ConfigNode& root, const Network& net) {
  // Nodes 0..n-1 and ground = n. Every node must reach ground, the excitation node or a
  // source through elements and constraints, or it floats.
  const int n = net.num_nodes();
  UnionFind uf(n + 1);
  auto id = [n](int port) { return port == kGround ? n : port; };
  std::vector<bool> anchored(static_cast<size_t>(n + 1), false);
  anchored[static_cast<size_t>(n)] = true;
  if (net.excitation_node >= 0) anchored[static_cast<size_t>(net.excitation_node)] = true;
  for (const auto& e : net.elements) {
    const auto& p = e->ports();
    if (p.size() == 1) anchored[static_cast<size_t>(id(p[0]))] = true;  // sources, controllers
    for (size_t i = 1; i < p.size(); ++i) uf.Join(id(p[0]), id(p[i]));
  }
  for (const auto& c : net.constraints) {
    const auto& p = c->ports();
    for (size_t i = 1; i < p.size(); ++i) uf.Join(id(p[0]), id(p[i]));
  }
  std::vector<bool> root_anchored(static_cast<size_t>(n + 1), false);
  for (int i = 0; i <= n; ++i) {
    if (anchored[static_cast<size_t>(i)]) root_anchored[static_cast<size_t>(uf.Find(i))] = true;
  }
  std::vector<std::string> floating;
  for (int i = 0; i < n; ++i) {
    if (!root_anchored[static_cast<size_t>(uf.Find(i))]) floating.push_back(net.nodes[static_cast<size_t>(i)].name);
  }
  if (!floating.empty()) {
    const auto node = root.Child("nodes").Child(floating.front());
    node.Fail(fmt::format("floating sub-network {{{}}}: not connected to ground, the excitation or a source",
                          fmt::join(floating, ", ")));
  }
}

struct Loaded {
  std::shared_ptr<Network> net;
  ParameterSet parameters;
};

Loaded Load(const ConfigNode& root, Chain chain);

// A variant: its base loaded with the variant's pins, then every value re-homed (Inherited:
// a new value goes into `set:`), then `set:` applied.
Loaded LoadVariant(const ConfigNode& root, Chain chain) {
  root.CheckKeys({"base", "model", "description", "pinned", "set"});
  const ConfigNode base_node = root.Child("base");
  const std::string written = base_node.Scalar();
  const std::filesystem::path resolved =
      (std::filesystem::path(written).is_absolute() ? std::filesystem::path(written)
                                                    : std::filesystem::path(root.file()).parent_path() / written)
          .lexically_normal();
  const std::string self = std::filesystem::path(root.file()).lexically_normal().string();
  chain.files.push_back(self);
  for (const auto& f : chain.files) {
    if (f == resolved.string()) base_node.Fail(fmt::format("base: '{}' leads back to {} (a cycle of variants)", written, f));
  }
  if (chain.files.size() > 8) base_node.Fail("base: more than 8 variants deep");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(resolved, ec)) {
    base_node.Fail(fmt::format("base: no model file '{}' (looked for {})", written, resolved.string()));
  }
  if (const auto list = root.Optional("pinned")) {
    if (!list->IsSequence()) list->Fail("pinned must be a list of element names, e.g. pinned: [straight_spring]");
    for (const auto& item : list->Items()) chain.pinned_items.push_back(item);
  }
  Loaded m = Load(ConfigNode::LoadFile(resolved.string()), chain);
  Network& net = *m.net;
  net.source_file = root.file();
  net.name = root.String("model", net.name);
  net.description = root.String("description", net.description);
  net.base_written = written;
  net.base_resolved = resolved.string();
  net.base_location = base_node.ScalarLocation();

  if (root.Has("set") && !root.Optional("set")) {  // `set:` with nothing after it: named at its key
    for (auto it = root.yaml().begin(); it != root.yaml().end(); ++it) {
      if (it->first.as<std::string>() == "set") {
        ConfigNode(it->first, root.file(), "set").Fail("no entries: give parameter values (set: {path: value}) or leave the key out");
      }
    }
  }
  const std::optional<ConfigNode> set = root.Optional("set");
  if (set && !set->IsMap()) set->Fail("set must be a mapping of parameter paths to values, e.g. set: {straight_spring.stiffness: 60 Nm/deg}");
  ValueLocation home;
  if (set) home = set->DefaultLocation("");
  for (int i = 0; i < m.parameters.size(); ++i) {
    ParameterInfo& info = m.parameters.mutable_info(i);
    if (info.location.form == ValueLocation::Form::Derived) continue;
    info.location = home;
    info.location.form = ValueLocation::Form::Inherited;
    info.location.key = info.path;
  }
  if (!set) return m;
  for (const auto& [path, value] : set->Entries()) {
    std::optional<int> i = m.parameters.Find(path);
    if (!i) {
      const std::string owner = path.substr(0, path.find_first_of(".["));
      if (std::find(net.pinned.begin(), net.pinned.end(), owner) != net.pinned.end()) {
        value.Fail(fmt::format("'{}': '{}' is pinned in this model, its values are not read", path, owner));
      }
      try {
        (void)m.parameters.Index(path);
      } catch (const std::invalid_argument& e) {
        value.Fail(e.what());
      }
    }
    ParameterInfo& info = m.parameters.mutable_info(*i);
    if (info.location.form == ValueLocation::Form::Derived) {
      value.Fail(fmt::format("'{}' is computed by its element from other values and cannot be set", path));
    }
    const double v = value.AsQuantity(info.quantity);
    try {
      m.parameters.SetByIndex(*i, v);
    } catch (const std::invalid_argument& e) {
      value.Fail(e.what());
    }
    info.location = value.ScalarLocation();
    info.user_unit = UnitOf(value.Scalar());
    info.source = fmt::format("{}:{}", value.file(), value.line());
  }
  return m;
}

Loaded Load(const ConfigNode& root, Chain chain) {
  if (root.Has("base")) return LoadVariant(root, std::move(chain));
  root.CheckKeys({"model", "description", "nodes", "elements", "pinned", "excitation", "sensors", "ttfrf", "operating"});
  auto net = std::make_shared<Network>();
  Loaded model{net, {}};
  net->source_file = root.file();
  net->name = root.String("model", "");
  net->description = root.String("description", "");
  LoadNodes(root, *net, model.parameters);
  const std::set<std::string> pinned = LoadPinnedList(root, chain);
  net->pinned.assign(pinned.begin(), pinned.end());
  LoadElements(root, *net, model.parameters, pinned);
  if (auto ex = root.Optional("excitation")) {
    ex->CheckKeys({"node", "kind"});
    const ConfigNode node = ex->Child("node");
    auto i = net->FindNode(node.Scalar());
    if (!i) node.Fail(fmt::format("undefined node '{}'", node.Scalar()));
    net->excitation_node = *i;
    const std::string kind = ex->String("kind", "torque");
    if (kind == "torque") {
      net->excitation_kind = ExcitationKind::Torque;
    } else if (kind == "speed") {
      net->excitation_kind = ExcitationKind::Speed;
    } else {
      ex->Child("kind").Fail(fmt::format("unknown excitation kind '{}' (torque or speed)", kind));
    }
  }
  LoadSensors(root, *net, pinned);
  if (auto tt = root.Optional("ttfrf")) {
    tt->CheckKeys({"output", "input"});
    net->ttfrf_output = tt->String("output");
    if (!net->FindSensor(net->ttfrf_output)) tt->Child("output").Fail(fmt::format("undefined sensor '{}'", net->ttfrf_output));
    // input: a sensor, or `excitation` (the excitation torque itself). Left out, it is the
    // excitation torque, unless a torque sensor T_in exists: a TTFRF that ignores the input
    // sensor differs from the lab's (T_in is measured behind the actuator), so the model must
    // say which it means.
    if (auto in = tt->Optional("input")) {
      const std::string name = in->Scalar();
      if (name == "excitation") {
        net->ttfrf_input.clear();
      } else if (!net->FindSensor(name)) {
        in->Fail(fmt::format("undefined sensor '{}' (a sensor name, or 'excitation' for the excitation torque)", name));
      } else {
        net->ttfrf_input = name;
      }
    } else {
      const auto t_in = net->FindSensor("T_in");
      if (t_in && net->sensors[static_cast<size_t>(*t_in)].kind == Sensor::Kind::Torque) {
        tt->Fail("no 'input' although the torque sensor 'T_in' exists: write 'input: T_in' (the sensor) or "
                 "'input: excitation' (the excitation torque)");
      }
      net->ttfrf_input.clear();
    }
  }
  // The operating speed is that of the speed-controlled node unless stated.
  if (auto op = root.Optional("operating")) {
    op->CheckKeys({"speed_node"});
    const ConfigNode sn = op->Child("speed_node");
    auto i = net->FindNode(sn.Scalar());
    if (!i) sn.Fail(fmt::format("undefined node '{}'", sn.Scalar()));
    net->speed_node = *i;
  }
  if (net->speed_node < 0) {
    for (const auto& e : net->elements) {
      if (e->type() == "pi_speed_controller") net->speed_node = e->ports()[0];
    }
  }
  if (net->speed_node < 0) net->speed_node = net->nodes.size() > 1 ? net->num_nodes() - 1 : 0;
  net->Finalize();
  CheckConnected(root, *net);
  return model;
}

Model ToModel(Loaded l) {
  Model m;
  m.network = std::move(l.net);
  m.parameters = std::move(l.parameters);
  return m;
}

}  // namespace

Model LoadModel(const std::string& path) { return ToModel(Load(ConfigNode::LoadFile(path), {})); }

Model LoadModelFromString(const std::string& yaml_text, const std::string& source_name) {
  return ToModel(Load(ConfigNode::LoadString(yaml_text, source_name), {}));
}

}  // namespace ttfit::models
