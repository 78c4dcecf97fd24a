#include "estimation/diagnosis/effect.hpp"

#include "common/yaml_patch.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <algorithm>

namespace ttfit::diagnosis {

bool EffectContext::IsFree(const std::string& path) const {
  for (const auto& p : calib.parameters) {
    if (p.path == path) return true;
  }
  for (const auto& t : calib.tables) {
    if (path == t.prefix || path.rfind(t.prefix + "[", 0) == 0) return true;
  }
  return false;
}

std::optional<int> EffectContext::FittedTable(const std::string& prefix) const {
  for (size_t i = 0; i < calib.tables.size(); ++i) {
    if (calib.tables[i].prefix == prefix) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> EffectContext::FittedParameter(const std::string& path) const {
  for (size_t i = 0; i < calib.parameters.size(); ++i) {
    if (calib.parameters[i].path == path) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::string EffectContext::NewElementName(const std::string& base) const {
  const auto& net = *model.network;
  // the network's names, and the keys of the file's own maps: elements the loader leaves out
  // (pinned ones, a loss across pinned hardware) still hold their names there
  const auto taken = [&](const std::string& n) {
    return net.FindElement(n) || net.FindNode(n) || net.FindSensor(n) || yaml_patch::Has(model_text, {"elements", n}) ||
           yaml_patch::Has(model_text, {"nodes", n});
  };
  if (!taken(base)) return base;
  for (int i = 2;; ++i) {
    const std::string n = base + "_" + std::to_string(i);
    if (!taken(n)) return n;
  }
}

std::vector<std::string> EffectContext::PortNames(int element) const {
  const auto& net = *model.network;
  const auto& ports = net.elements[static_cast<size_t>(element)]->ports();
  if (ports.size() != 2) return {};
  std::vector<std::string> names;
  for (int p : ports) names.push_back(p >= 0 && p < net.num_nodes() ? net.nodes[static_cast<size_t>(p)].name : "");
  return names;
}

std::vector<int> EffectContext::BareShafts() const {
  const auto& net = *model.network;
  std::vector<int> out;
  for (int e = 0; e < static_cast<int>(net.elements.size()); ++e) {
    const auto& el = *net.elements[static_cast<size_t>(e)];
    if (el.type() != "spring") continue;
    bool sensed = false;
    for (const auto& sensor : net.sensors) {
      sensed = sensed || (sensor.kind == models::Sensor::Kind::Torque &&
                          std::find(sensor.elements.begin(), sensor.elements.end(), e) != sensor.elements.end());
    }
    if (sensed) continue;
    const auto ports = PortNames(e);
    if (ports.size() != 2 || ports[0].empty() || ports[1].empty() || PinnedTogether(ports[0], ports[1])) continue;
    bool bare = true;
    for (int o = 0; o < static_cast<int>(net.elements.size()) && bare; ++o) {
      if (o == e) continue;
      const auto op = PortNames(o);
      bare = !(op.size() == 2 && ((op[0] == ports[0] && op[1] == ports[1]) || (op[0] == ports[1] && op[1] == ports[0])));
    }
    if (!bare) continue;
    const std::string k_path = el.name() + ".stiffness";
    if (!Has(k_path) || IsFree(k_path) || !model.parameters.TableKnots(k_path).empty()) continue;
    if (Has(el.name() + ".stiffening.a")) continue;  // a speed law: a damper's arc spring, not a shaft
    out.push_back(e);
  }
  return out;
}

bool EffectContext::PinnedTogether(const std::string& a, const std::string& b) const {
  const auto& net = *model.network;
  const auto ia = net.FindNode(a), ib = net.FindNode(b);
  if (!ia || !ib) return false;
  // the nodes reached from a through pinned constraints (a chain of pins joins its ends too)
  std::vector<char> seen(static_cast<size_t>(net.num_nodes()), 0);
  std::vector<int> stack = {*ia};
  seen[static_cast<size_t>(*ia)] = 1;
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    for (const auto& c : net.constraints) {
      const auto& p = c->ports();
      if (c->type() != "pinned" || std::find(p.begin(), p.end(), n) == p.end()) continue;
      for (int m : p) {
        if (m >= 0 && !seen[static_cast<size_t>(m)]) seen[static_cast<size_t>(m)] = 1, stack.push_back(m);
      }
    }
  }
  return seen[static_cast<size_t>(*ib)] != 0;
}

std::vector<EffectContext::NodePair> EffectContext::NodePairs(bool across_two) const {
  std::vector<NodePair> out;
  const auto& net = *model.network;
  const auto seen = [&out](const std::string& a, const std::string& b) {
    return std::any_of(out.begin(), out.end(),
                       [&](const NodePair& p) { return (p.a == a && p.b == b) || (p.a == b && p.b == a); });
  };
  for (int e = 0; e < static_cast<int>(net.elements.size()); ++e) {
    const auto ports = PortNames(e);
    if (ports.size() != 2 || ports[0].empty() || ports[1].empty() || ports[0] == ports[1]) continue;
    // a torque converter's members turn at different mean speeds: no link of one speed joins them
    if (!net.elements[static_cast<size_t>(e)]->SharesMeanSpeed()) continue;
    // pinned hardware (the model's `pinned:` list): the two nodes turn as one, a link between
    // them carries nothing
    if (PinnedTogether(ports[0], ports[1])) continue;
    const std::string& name = net.elements[static_cast<size_t>(e)]->name();
    if (!seen(ports[0], ports[1])) out.push_back({ports[0], ports[1], name, name});
  }
  if (!across_two) return out;
  const std::vector<NodePair> direct = out;
  for (const auto& p : direct) {
    for (const auto& q : direct) {
      // p and q share exactly one node: the pair of their other ends
      std::string a, c;
      if (p.b == q.a && p.a != q.b) a = p.a, c = q.b;
      else if (p.b == q.b && p.a != q.a) a = p.a, c = q.a;
      else if (p.a == q.a && p.b != q.b) a = p.b, c = q.b;
      else if (p.a == q.b && p.b != q.a) a = p.b, c = q.a;
      else continue;
      if (&p >= &q || seen(a, c)) continue;
      // only across two compliant elements of one device in series (the two stages of a damper:
      // stiffnesses within a factor of 10); a stiff rig shaft in series with a soft damper spans
      // a shaft and a device, which no fluid film does
      // the stiffness of the springs that join a pair (any element between them with one)
      const auto stiffness = [this, &net](const std::string& n1, const std::string& n2) {
        for (int e = 0; e < static_cast<int>(net.elements.size()); ++e) {
          const auto ports = PortNames(e);
          if (ports.size() != 2 || !((ports[0] == n1 && ports[1] == n2) || (ports[0] == n2 && ports[1] == n1))) continue;
          const std::string& name = net.elements[static_cast<size_t>(e)]->name();
          for (const std::string& path : {name + ".stiffness", name + ".stiffness[0]"}) {
            if (const auto i = model.parameters.Find(path)) return model.parameters[*i];
          }
        }
        return 0.0;
      };
      const double kp = stiffness(p.a, p.b), kq = stiffness(q.a, q.b);
      if (!(kp > 0 && kq > 0 && std::max(kp, kq) <= 10 * std::min(kp, kq))) continue;
      out.push_back({a, c, p.element + "+" + q.element, a + "_" + c});
    }
  }
  return out;
}

std::optional<int> EffectContext::JoinedBy(const std::string& a, const std::string& b, const std::string& type) const {
  const auto& net = *model.network;
  for (int e = 0; e < static_cast<int>(net.elements.size()); ++e) {
    if (net.elements[static_cast<size_t>(e)]->type() != type) continue;
    const auto ports = PortNames(e);
    if (ports.size() == 2 && ((ports[0] == a && ports[1] == b) || (ports[0] == b && ports[1] == a))) return e;
  }
  return std::nullopt;
}

void EffectContext::Skip(const std::string& effect, const std::string& target, const std::exception& why) const {
  if (skipped) skipped->push_back(effect + " on " + target + ": not patched: " + why.what());
}

double EffectContext::TopOfBandsHz() const {
  double f_top = 0;
  for (const auto& b : calib.bands) f_top = std::max(f_top, b.hi_Hz);
  return f_top > 0 ? f_top : 100;
}

std::string EffectContext::WithElement(const std::string& name, const std::string& spec,
                                       const std::string& comment) const {
  return yaml_patch::InsertMapEntry(model_text, model.network->source_file, {"elements"}, name, spec, comment);
}

std::string QuantityText(double si, const std::string& unit, models::Quantity q) {
  const double v = unit.empty() ? si : models::FromSi(si, unit, q);
  return models::RoundTripNumber(v) + (unit.empty() ? "" : " " + unit);
}

Candidate MakeCandidate(const Effect& effect, std::string target, std::string change, std::vector<std::string> signature,
                        std::string model_text) {
  Candidate c;
  c.effect = effect.name();
  c.physics = effect.physics();
  c.target = std::move(target);
  c.change = std::move(change);
  c.signature = std::move(signature);
  c.model_text = std::move(model_text);
  return c;
}

EffectParameter FreeScalar(std::string path, std::string lower, std::string upper, std::string unit, models::Quantity q,
                           calibration::Scale scale) {
  EffectParameter p;
  p.path = std::move(path);
  p.lower = std::move(lower);
  p.upper = std::move(upper);
  p.unit = std::move(unit);
  p.quantity = q;
  p.scale = scale;
  return p;
}

EffectParameter FreeTable(std::string prefix, std::string lower, std::string upper, std::string unit, models::Quantity q) {
  EffectParameter p = FreeScalar(std::move(prefix), std::move(lower), std::move(upper), std::move(unit), q);
  p.table = true;
  return p;
}

std::string SpeedList(const std::vector<double>& speeds_rpm) {
  std::string out;
  for (double s : speeds_rpm) out += (out.empty() ? "" : ", ") + models::RoundTripNumber(s) + " rpm";
  return out;
}

std::string SpeedTable(const std::vector<double>& speeds_rpm, const std::string& key, const std::vector<double>& values_si,
                       const std::string& unit, models::Quantity q) {
  std::string values;
  for (double v : values_si) values += (values.empty() ? "" : ", ") + QuantityText(v, unit, q);
  return "{table: {speed: [" + SpeedList(speeds_rpm) + "], " + key + ": [" + values + "]}}";
}

Candidate SpeedTableCandidate(const Effect& effect, const EffectContext& ctx, const std::string& element,
                              const std::string& key, const std::vector<double>& values_si, const std::string& unit,
                              models::Quantity q, const std::string& lower, const std::string& upper,
                              std::vector<std::string> signature) {
  const std::string& source = ctx.model.network->source_file;
  const std::string table = SpeedTable(ctx.speeds_rpm, key, values_si, unit, q);
  const yaml_patch::KeyPath at = {"elements", element, key};
  const std::string path = element + "." + key;
  Candidate c = MakeCandidate(
      effect, element,
      "makes " + path + " a table over the test speeds (" + SpeedList(ctx.speeds_rpm) + ") and fits every knot",
      std::move(signature),
      yaml_patch::Has(ctx.model_text, at) ? yaml_patch::ReplaceValue(ctx.model_text, source, at, table)
                                          : yaml_patch::InsertMapEntry(ctx.model_text, source, {"elements", element}, key,
                                                                       table));
  c.replaces_table = ctx.FittedTable(path);
  c.replaces_parameter = ctx.FittedParameter(path);
  c.parameters.push_back(FreeTable(path, lower, upper, unit, q));
  return c;
}

}  // namespace ttfit::diagnosis
