// TUNE.yaml parsing and validation against the model (docs/tune_format.md).
#include "estimation/config_values.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/tune/tune.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/config_node.hpp"
#include "models/error.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace ttfit::tune {
namespace {

using models::ConfigNode;
using estimation::Spelling;
using estimation::TextOf;

constexpr Spelling<ObjectiveKind> kObjectives[] = {
    {"peak", ObjectiveKind::Peak}, {"rms", ObjectiveKind::Rms}, {"orders", ObjectiveKind::Orders}};
constexpr Spelling<GlobalAlgorithm> kGlobals[] = {{"none", GlobalAlgorithm::None},
                                                  {"direct", GlobalAlgorithm::Direct},
                                                  {"crs2", GlobalAlgorithm::Crs2},
                                                  {"isres", GlobalAlgorithm::Isres}};
constexpr Spelling<LocalAlgorithm> kLocals[] = {{"slsqp", LocalAlgorithm::Slsqp}, {"cobyla", LocalAlgorithm::Cobyla}};

template <class E, size_t N>
E Choice(const ConfigNode& n, const Spelling<E> (&table)[N]) {
  const std::string s = n.Scalar();
  std::vector<std::string> names;
  for (const auto& e : table) {
    if (s == e.text) return e.value;
    names.push_back(fmt::format("'{}'", e.text));
  }
  n.Fail(fmt::format("must be one of {} (got '{}')", fmt::join(names, ", "), s));
}

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

double Number(const ConfigNode& n) { return estimation::ParseNumber(n); }

int Integer(const ConfigNode& n, int lo, int hi) {
  const double v = Number(n);
  if (v != std::floor(v) || v < lo || v > hi) n.Fail(fmt::format("expected a whole number in [{}, {}] (got '{}')", lo, hi, n.Scalar()));
  return static_cast<int>(v);
}

modal::FrequencyBand Band(const ConfigNode& n) {
  if (!n.IsSequence()) n.Fail("a band is [lo, hi] in Hz");
  std::vector<double> v;
  for (const auto& it : n.Items()) v.push_back(it.AsQuantity(models::Quantity::Frequency));
  if (v.size() != 2) n.Fail("a band is [lo, hi] in Hz");
  if (!(v[0] > 0)) n.Fail(fmt::format("band lower edge must be > 0 Hz (got {} Hz)", v[0]));
  if (!(v[0] < v[1])) n.Fail(fmt::format("empty band: lower edge {} Hz is not below the upper edge {} Hz", v[0], v[1]));
  return {v[0], v[1]};
}

std::string AllPaths(const models::ParameterSet& ps) {
  std::vector<std::string> v;
  for (int i = 0; i < ps.size(); ++i) v.push_back(ps.info(i).path);
  return fmt::format("{}", fmt::join(v, ", "));
}

int ParameterIndex(const ConfigNode& n, const models::ParameterSet& ps) {
  const std::string path = n.Scalar();
  const auto idx = ps.Find(path);
  if (!idx) n.Fail(fmt::format("unknown parameter '{}' (the model has: {})", path, AllPaths(ps)));
  return *idx;
}

DesignParameter ParseParameter(const ConfigNode& n, const models::ParameterSet& ps) {
  n.CheckKeys({"path", "lower", "upper", "initial", "scale", "tolerance"});
  DesignParameter d;
  d.where = n.Where();
  const ConfigNode path = n.Child("path");
  d.path = path.Scalar();
  d.index = ParameterIndex(path, ps);
  const auto& info = ps.info(d.index);
  if (info.location.form == models::ValueLocation::Form::Derived) {
    path.Fail(fmt::format("'{}' is computed by its element from other values; tune those", d.path));
  }
  d.quantity = info.quantity;
  const ConfigNode lower = n.Child("lower"), upper = n.Child("upper");
  d.lower_si = lower.AsQuantity(d.quantity);
  d.upper_si = upper.AsQuantity(d.quantity);
  d.unit = models::UnitOf(lower.Scalar());
  if (d.unit.empty()) d.unit = info.user_unit;
  if (!(d.lower_si < d.upper_si)) {
    lower.Fail(fmt::format("bounds of '{}' are inverted or empty (lower {} >= upper {})", d.path, lower.Scalar(), upper.Scalar()));
  }
  if ((info.positive && d.lower_si <= 0) || (info.non_negative && d.lower_si < 0)) {
    lower.Fail(fmt::format("'{}' must be {} (lower bound {})", d.path, info.positive ? "> 0" : ">= 0", lower.Scalar()));
  }
  d.initial_si = ps[d.index];
  if (const auto init = n.Optional("initial")) d.initial_si = init->AsQuantity(d.quantity);
  if (!(d.initial_si >= d.lower_si && d.initial_si <= d.upper_si)) {
    (n.Optional("initial") ? *n.Optional("initial") : path)
        .Fail(fmt::format("initial value {} {} of '{}' is outside the bounds [{}, {}]",
                          models::FromSi(d.initial_si, d.unit, d.quantity), d.unit, d.path, lower.Scalar(), upper.Scalar()));
  }
  if (const auto s = n.Optional("scale")) {
    const std::string t = s->Scalar();
    if (t == "linear") d.scale = Scale::Linear;
    else if (t == "log") d.scale = Scale::Log;
    else s->Fail(fmt::format("scale must be 'linear' or 'log' (got '{}')", t));
    if (d.scale == Scale::Log && !(d.lower_si > 0)) s->Fail(fmt::format("log scale of '{}' needs lower > 0", d.path));
  }
  if (const auto t = n.Optional("tolerance")) {
    const std::string s = Trim(t->Scalar());
    if (s.size() > 1 && s.back() == '%') {
      const auto pct = estimation::Decimal(s.substr(0, s.size() - 1));
      d.tolerance = pct.value_or(0) / 100;
      d.tolerance_relative = true;
      if (!pct || !(d.tolerance > 0 && d.tolerance < 1)) t->Fail(fmt::format("a relative tolerance lies in (0 %, 100 %) (got '{}')", s));
    } else {
      d.tolerance = t->AsQuantity(d.quantity);
      d.tolerance_relative = false;
      if (!(d.tolerance > 0)) t->Fail(fmt::format("tolerance must be > 0 (got '{}')", s));
      // the robustness table tries the tuned value - tolerance, which must stay a valid value
      const double low = d.lower_si - d.tolerance;
      if ((info.positive && !(low > 0)) || (info.non_negative && low < 0)) {
        t->Fail(fmt::format("tolerance {} exceeds what '{}' can lose at its lower bound {} (it must stay {})", s, d.path,
                            lower.Scalar(), info.positive ? "> 0" : ">= 0"));
      }
    }
  }
  return d;
}

TunePoint ParsePoint(const ConfigNode& n, double speed_rpm) {
  TunePoint p;
  p.where = n.Where();
  p.speed_rpm = speed_rpm;
  if (const auto s = n.Optional("speed")) p.speed_rpm = s->AsQuantity(models::Quantity::AngularSpeed) / models::kRpmToRadPerS;
  if (const auto t = n.Optional("mean_torque")) p.mean_torque_Nm = t->AsQuantity(models::Quantity::Torque);
  if (const auto a = n.Optional("amplitude")) {
    p.amplitude_Nm = a->AsQuantity(models::Quantity::Torque);
    if (!(p.amplitude_Nm > 0)) a->Fail(fmt::format("the dynamic torque amplitude must be > 0 Nm (got '{}')", a->Scalar()));
  }
  if (const auto c = n.Optional("clutch")) {
    const std::string s = c->Scalar();
    if (s != "locked" && s != "open") c->Fail(fmt::format("clutch must be 'locked' or 'open' (got '{}')", s));
    p.clutch_open = s == "open";
  }
  if (p.speed_rpm < 0) n.Fail(fmt::format("speed must be >= 0 rpm (got {} rpm)", p.speed_rpm));
  p.label = fmt::format("{:.10g}rpm", p.speed_rpm);
  if (const auto l = n.Optional("label")) p.label = l->Scalar();
  return p;
}

// points: a list of {speed, mean_torque, amplitude, clutch, label}, or one map whose `speeds`
// list shares the other keys.
std::vector<TunePoint> ParsePoints(const ConfigNode& n) {
  std::vector<TunePoint> pts;
  if (n.IsSequence()) {
    for (const auto& it : n.Items()) {
      if (!it.IsMap()) it.Fail("a point is a map {speed, mean_torque, amplitude, clutch, label}");
      it.CheckKeys({"speed", "mean_torque", "amplitude", "clutch", "label"});
      pts.push_back(ParsePoint(it, 0));
    }
  } else if (n.IsMap()) {
    n.CheckKeys({"speeds", "mean_torque", "amplitude", "clutch"});
    const ConfigNode speeds = n.Child("speeds");
    for (double w : speeds.QuantityList(models::Quantity::AngularSpeed)) pts.push_back(ParsePoint(n, w / models::kRpmToRadPerS));
  } else {
    n.Fail("points is a list of {speed, mean_torque, amplitude} maps or a map {speeds: [...], mean_torque, amplitude}");
  }
  if (pts.empty()) n.Fail("no operating points");
  std::set<std::string> labels;
  for (const auto& p : pts) {
    if (!labels.insert(p.label).second) n.Fail(fmt::format("two points are labelled '{}'", p.label));
  }
  return pts;
}

Constraint ParseConstraint(const ConfigNode& n, const models::ParameterSet& ps, const std::vector<DesignParameter>& design) {
  if (!n.IsMap()) n.Fail("a constraint is {mode_outside: [lo, hi]} or {ratio: [numerator, denominator], min, max}");
  Constraint c;
  c.where = n.Where();
  if (n.Has("mode_outside")) {
    n.CheckKeys({"mode_outside", "max_zeta"});
    c.kind = Constraint::Kind::ModeOutside;
    c.band = Band(n.Child("mode_outside"));
    if (const auto z = n.Optional("max_zeta")) {
      c.max_zeta = Number(*z);
      if (!(c.max_zeta > 0)) z->Fail(fmt::format("max_zeta must be > 0 (got {})", c.max_zeta));
    }
    c.text = fmt::format("every mode with zeta < {} outside [{}, {}] Hz", c.max_zeta, c.band.lo_Hz, c.band.hi_Hz);
  } else if (n.Has("ratio")) {
    n.CheckKeys({"ratio", "min", "max"});
    c.kind = Constraint::Kind::Ratio;
    const ConfigNode r = n.Child("ratio");
    const auto items = r.IsSequence() ? r.Items() : std::vector<ConfigNode>{};
    if (items.size() != 2) r.Fail("ratio is [numerator, denominator], two parameter paths");
    c.numerator = items[0].Scalar();
    c.denominator = items[1].Scalar();
    c.numerator_index = ParameterIndex(items[0], ps);
    c.denominator_index = ParameterIndex(items[1], ps);
    if (c.numerator_index == c.denominator_index) r.Fail(fmt::format("a ratio of '{}' to itself is always 1", c.numerator));
    const auto designed = [&](int index) -> const DesignParameter* {
      for (const auto& d : design) {
        if (d.index == index) return &d;
      }
      return nullptr;
    };
    if (!designed(c.numerator_index) && !designed(c.denominator_index)) {
      r.Fail(fmt::format("neither '{}' nor '{}' is a design parameter: the ratio cannot change", c.numerator, c.denominator));
    }
    if (const DesignParameter* d = designed(c.denominator_index)) {
      if (d->lower_si <= 0 && d->upper_si >= 0) {
        items[1].Fail(fmt::format("the denominator '{}' can be 0 within its bounds", c.denominator));
      }
    } else if (ps[c.denominator_index] == 0) {
      items[1].Fail(fmt::format("the denominator '{}' is 0", c.denominator));
    }
    if (const auto m = n.Optional("min")) c.min = Number(*m);
    if (const auto m = n.Optional("max")) c.max = Number(*m);
    if (!c.min && !c.max) n.Fail("a ratio constraint needs min, max or both");
    if (c.min && c.max && !(*c.min < *c.max)) n.Fail(fmt::format("ratio limits are inverted or empty (min {} >= max {})", *c.min, *c.max));
    c.text = fmt::format("{} / {} in [{}, {}]", c.numerator, c.denominator, c.min ? fmt::format("{}", *c.min) : "-inf",
                         c.max ? fmt::format("{}", *c.max) : "inf");
  } else {
    n.Fail("a constraint is {mode_outside: [lo, hi]} or {ratio: [numerator, denominator], min, max}");
  }
  return c;
}

}  // namespace

const char* ToString(ObjectiveKind k) { return TextOf(kObjectives, k); }
const char* ToString(GlobalAlgorithm g) { return TextOf(kGlobals, g); }
const char* ToString(LocalAlgorithm l) { return TextOf(kLocals, l); }

TuneConfig ParseTuneConfig(const std::string& yaml_text, const std::string& source, const std::string& base_dir,
                           models::Model* model_out) {
  const ConfigNode root = ConfigNode::LoadString(yaml_text, source);
  if (!root.IsMap()) root.Fail("a TUNE file is a map (model, parameters, points, objective, constraints, solver)");
  root.CheckKeys({"model", "description", "parameters", "points", "objective", "constraints", "solver", "confirm"});
  TuneConfig c;
  c.source = source;
  const ConfigNode model_node = root.Child("model");
  c.model_path = estimation::ResolvePath(base_dir, model_node.Scalar());
  if (!std::filesystem::is_regular_file(c.model_path)) model_node.Fail(fmt::format("model file '{}' does not exist", c.model_path));
  models::Model model = models::LoadModel(c.model_path);
  const auto& ps = model.parameters;

  const ConfigNode params = root.Child("parameters");
  if (!params.IsSequence() || params.Items().empty()) params.Fail("parameters is a non-empty list of {path, lower, upper}");
  std::set<int> used;
  for (const auto& it : params.Items()) {
    if (!it.IsMap()) it.Fail("a parameter is a map {path, lower, upper, initial, scale, tolerance}");
    DesignParameter d = ParseParameter(it, ps);
    if (!used.insert(d.index).second) it.Child("path").Fail(fmt::format("parameter '{}' is listed twice", d.path));
    c.parameters.push_back(std::move(d));
  }

  if (const auto p = root.Optional("points")) {
    c.points = ParsePoints(*p);
  } else {
    TunePoint p0;
    p0.label = "0rpm";
    p0.where = root.Where();
    c.points.push_back(p0);
  }

  // every point must be an operating point of the model (a model held to ground cannot spin)
  for (const auto& p : c.points) {
    try {
      const models::Assembly a(*model.network, ps.values(),
                               {p.speed_rpm * models::kRpmToRadPerS, p.mean_torque_Nm, p.amplitude_Nm, p.clutch_open});
    } catch (const std::exception& e) {
      throw std::invalid_argument(fmt::format("{}: the model cannot run at this point ({} rpm, {} Nm): {}", p.where, p.speed_rpm,
                                              p.mean_torque_Nm, e.what()));
    }
  }

  const ConfigNode ob = root.Child("objective");
  if (!ob.IsMap()) ob.Fail("objective is a map {kind, band, orders, resolution}");
  ob.CheckKeys({"kind", "band", "orders", "resolution"});
  c.objective = Choice(ob.Child("kind"), kObjectives);
  if (c.objective == ObjectiveKind::Orders) {
    const ConfigNode orders = ob.Child("orders");
    if (!orders.IsSequence() || orders.Items().empty()) orders.Fail("orders is a non-empty list of orders of the point's speed");
    for (const auto& o : orders.Items()) {
      const double v = Number(o);
      if (!(v > 0)) o.Fail(fmt::format("an order must be > 0 (got {})", v));
      c.orders.push_back(v);
    }
    if (ob.Has("band")) ob.Child("band").Fail("an orders objective takes no band (its frequencies are the orders x the speeds)");
    for (const auto& p : c.points) {
      if (!(p.speed_rpm > 0)) ob.Child("kind").Fail(fmt::format("an orders objective needs a speed > 0 at every point ('{}' is at 0 rpm)", p.label));
    }
  } else {
    c.band = Band(ob.Child("band"));
    if (ob.Has("orders")) ob.Child("orders").Fail(fmt::format("orders belong to kind 'orders', not '{}'", ToString(c.objective)));
  }
  if (const auto r = ob.Optional("resolution")) {
    if (c.objective == ObjectiveKind::Orders) r->Fail("resolution belongs to the band objectives (peak, rms), not 'orders'");
    c.resolution = Integer(*r, 16, 100000);
  }

  if (const auto cs = root.Optional("constraints")) {
    if (!cs->IsSequence()) cs->Fail("constraints is a list");
    for (const auto& it : cs->Items()) c.constraints.push_back(ParseConstraint(it, ps, c.parameters));
  }

  if (const auto s = root.Optional("solver")) {
    if (!s->IsMap()) s->Fail("solver is a map");
    s->CheckKeys({"global", "global_evaluations", "local", "multistart", "seed", "max_evaluations", "xtol", "progress"});
    auto& sv = c.solver;
    if (const auto v = s->Optional("global")) sv.global = Choice(*v, kGlobals);
    if (const auto v = s->Optional("global_evaluations")) {
      if (sv.global == GlobalAlgorithm::None) v->Fail("global_evaluations needs a global search (global is 'none')");
      sv.global_evaluations = Integer(*v, 1, 10000000);
    }
    if (const auto v = s->Optional("local")) sv.local = Choice(*v, kLocals);
    if (const auto v = s->Optional("multistart")) sv.multistart = Integer(*v, 1, 10000);
    if (const auto v = s->Optional("seed")) sv.seed = static_cast<std::uint64_t>(Integer(*v, 0, 2000000000));
    if (const auto v = s->Optional("max_evaluations")) sv.max_evaluations = Integer(*v, 10, 10000000);
    if (const auto v = s->Optional("xtol")) {
      sv.xtol = Number(*v);
      if (!(sv.xtol > 0 && sv.xtol < 0.1)) v->Fail(fmt::format("xtol lies in (0, 0.1) (got {})", sv.xtol));
    }
    if (const auto v = s->Optional("progress")) sv.progress = estimation::ParseBool(*v);
  }
  if (const auto cf = root.Optional("confirm")) {
    if (!cf->IsMap()) cf->Fail("confirm is a map {plan: PLAN.yaml}");
    cf->CheckKeys({"plan"});
    const ConfigNode pn = cf->Child("plan");
    c.confirm_plan = estimation::ResolvePath(base_dir, pn.Scalar());
    if (!std::filesystem::is_regular_file(c.confirm_plan)) pn.Fail(fmt::format("plan file '{}' does not exist", c.confirm_plan));
    const signal::TestPlan plan = signal::LoadTestPlan(c.confirm_plan);
    try {
      estimation::ValidatePlanForModel(*model.network, plan);
      // the objective must be computable from the plan's tones at every point
      for (const auto& pt : plan.points) {
        std::vector<double> mag(plan.frequencies_Hz.size(), 1.0);
        (void)ToneObjectiveDb(c, pt.speed_rpm, plan.frequencies_Hz, mag, fmt::format("plan point '{}'", pt.label));
      }
    } catch (const std::invalid_argument& e) {
      pn.Fail(e.what());
    }
  }
  if (model_out) *model_out = std::move(model);
  return c;
}

TuneConfig LoadTuneConfig(const std::string& path, models::Model* model) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot read the TUNE file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseTuneConfig(ss.str(), path, std::filesystem::path(path).parent_path().string(), model);
}

}  // namespace ttfit::tune
