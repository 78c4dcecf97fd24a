// CALIB.yaml parsing (docs/calibration_format.md).
#include "estimation/calibration/calibration.hpp"
#include "common/yaml_text.hpp"
#include "estimation/config_values.hpp"
#include "models/config_node.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>
#include <fstream>
#include <sstream>

namespace ttfit::calibration {
namespace {

using models::ConfigNode;
using estimation::FromText;
using estimation::ParseBool;
using estimation::ParseNumber;
using estimation::Spelling;
using estimation::TextOf;
const auto& Resolve = estimation::ResolvePath;

Scale ParseScale(const ConfigNode& n) {
  const std::string s = n.Scalar();
  if (s == "linear") return Scale::Linear;
  if (s == "log") return Scale::Log;
  n.Fail(fmt::format("scale must be 'linear' or 'log' (got '{}')", s));
}

modal::FrequencyBand ParseBand(const ConfigNode& n) {
  std::vector<double> v;
  for (const auto& it : n.Items()) v.push_back(it.AsQuantity(models::Quantity::Frequency));
  if (v.size() != 2) n.Fail("a band is [lo, hi] in Hz");
  if (!(v[0] < v[1])) n.Fail(fmt::format("band lower edge {} Hz must be below the upper edge {} Hz", v[0], v[1]));
  return {v[0], v[1]};
}

// "17 ± 2 Nm/deg" or "17 +- 2 Nm/deg" -> ("17 Nm/deg", "2 Nm/deg")
std::pair<std::string, std::string> SplitPlusMinus(const ConfigNode& n) {
  const std::string s = n.Scalar();
  size_t pos = s.find("±");
  size_t len = 2;
  if (pos == std::string::npos) {
    pos = s.find("+-");
    len = 2;
  }
  if (pos == std::string::npos) n.Fail(fmt::format("prior must be 'MEAN ± SIGMA UNIT' or {{mean, sigma}} (got '{}')", s));
  const std::string mean = s.substr(0, pos);
  std::string rest = s.substr(pos + len);
  std::istringstream is(rest);
  std::string sigma_num;
  is >> sigma_num;
  std::string unit;
  std::getline(is, unit);
  auto trim = [](std::string t) {
    const auto a = t.find_first_not_of(" \t"), b = t.find_last_not_of(" \t");
    return a == std::string::npos ? std::string() : t.substr(a, b - a + 1);
  };
  unit = trim(unit);
  return {trim(mean) + (unit.empty() ? "" : " " + unit), sigma_num + (unit.empty() ? "" : " " + unit)};
}

// The spellings of the solver's enum options: parsed here once, written back by ToString.
constexpr Spelling<SolverMethod> kMethods[] = {{"lm", SolverMethod::Lm}, {"surrogate", SolverMethod::Surrogate}};
constexpr Spelling<GlobalAlgorithm> kGlobals[] = {{"none", GlobalAlgorithm::None},
                                                  {"crs2", GlobalAlgorithm::Crs2},
                                                  {"isres", GlobalAlgorithm::Isres},
                                                  {"mlsl", GlobalAlgorithm::Mlsl},
                                                  {"direct", GlobalAlgorithm::Direct}};
constexpr Spelling<JacobianKind> kJacobians[] = {
    {"parallel", JacobianKind::Parallel}, {"plain", JacobianKind::Plain}, {"linear", JacobianKind::Linear}};
constexpr Spelling<Differences> kDifferences[] = {
    {"", Differences::Default}, {"forward", Differences::Forward}, {"central", Differences::Central}};

}  // namespace

const char* ToString(SolverMethod m) { return TextOf(kMethods, m); }
const char* ToString(GlobalAlgorithm g) { return TextOf(kGlobals, g); }
const char* ToString(JacobianKind j) { return TextOf(kJacobians, j); }
const char* ToString(Differences d) { return TextOf(kDifferences, d); }

void RejectTruthFile(const std::string& path, const std::string& where) {
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string suffix = ".truth.yaml";
  if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    throw std::invalid_argument(fmt::format("{}: '{}' is a truth sidecar; fitting never reads truth files", where, path));
  }
}

namespace {

// objective: weights (only the terms written count), bands and the mode-tracking gate.
ObjectiveConfig ParseObjective(const ConfigNode& node) {
  ObjectiveConfig ob;
  node.CheckKeys({"magnitude_db", "phase_deg", "fn", "zeta", "antiresonance_order", "antiresonance_depth", "mode_band",
                "mode_gate", "antiresonance_band", "antiresonance_orders", "cutoff", "low_frequency_gain", "lowpass_gain_below",
                "track"});
  auto w = [&](const char* key, double& dst) {
    if (auto n = node.Optional(key)) {
      dst = ParseNumber(*n);
      if (dst < 0) n->Fail(fmt::format("weight must be >= 0 (got {})", dst));
    }
  };
  ob.magnitude_db = 0;  // only the terms written count
  w("magnitude_db", ob.magnitude_db);
  w("phase_deg", ob.phase_deg);
  w("fn", ob.fn);
  w("zeta", ob.zeta);
  w("antiresonance_order", ob.antiresonance_order);
  w("antiresonance_depth", ob.antiresonance_depth);
  w("cutoff", ob.cutoff);
  w("low_frequency_gain", ob.low_frequency_gain);
  if (auto n = node.Optional("lowpass_gain_below")) {
    const double f = n->AsQuantity(models::Quantity::Frequency);
    if (!(f > 0) || !std::isfinite(f)) n->Fail(fmt::format("lowpass_gain_below must be a positive frequency (got {} Hz)", f));
    ob.lowpass_gain_below_Hz = f;
  }
  if (auto n = node.Optional("mode_band")) ob.mode_band = ParseBand(*n);
  if (auto n = node.Optional("antiresonance_band")) ob.antiresonance_band = ParseBand(*n);
  if (auto n = node.Optional("antiresonance_orders")) {
    if (ob.antiresonance_band) n->Fail("give antiresonance_band (Hz) or antiresonance_orders, not both");
    std::vector<double> v;
    for (const auto& it : n->Items()) v.push_back(ParseNumber(it));
    if (v.size() != 2 || !(v[0] > 0) || !(v[0] < v[1])) {
      n->Fail("antiresonance_orders is [lo, hi] in orders of the point's speed, 0 < lo < hi (e.g. [1.8, 2.1])");
    }
    ob.antiresonance_band = modal::FrequencyBand{v[0], v[1]};
    ob.antiresonance_in_orders = true;
  }
  if (auto n = node.Optional("track")) {
    if (!n->IsMap()) n->Fail("track is a map of named bands, e.g. {output_shaft: [80, 100]} (Hz)");
    for (const auto& [name, entry] : n->Entries()) {
      if (name.empty() || !std::all_of(name.begin(), name.end(), [](unsigned char ch) {
            return std::isalnum(ch) || ch == '_' || ch == '-';
          })) {
        entry.Fail(fmt::format("track: '{}' is no mode name (letters, digits, '_' and '-' only)", EscapeControl(name)));
      }
      ObjectiveConfig::TrackedBand tb{name, {}, std::nullopt};
      if (entry.IsMap()) {
        entry.CheckKeys({"band", "gate"});
        tb.band = ParseBand(entry.Child("band"));
        if (auto g = entry.Optional("gate")) {
          tb.gate = ParseNumber(*g);
          if (!(*tb.gate > 0) || !std::isfinite(*tb.gate)) {
            g->Fail(fmt::format("gate must be a positive relative frequency change (got {})", *tb.gate));
          }
        }
      } else {
        tb.band = ParseBand(entry);
      }
      ob.track.push_back(tb);
    }
  }
  if (auto n = node.Optional("mode_gate")) {
    ob.mode_gate = ParseNumber(*n);
    if (!(ob.mode_gate > 0) || !std::isfinite(ob.mode_gate)) {
      n->Fail(fmt::format("mode_gate must be a positive relative frequency change (got {})", ob.mode_gate));
    }
  }
  if (ob.magnitude_db + ob.phase_deg + ob.fn + ob.zeta + ob.antiresonance_order + ob.antiresonance_depth + ob.cutoff +
          ob.low_frequency_gain <=
      0) {
    node.Fail("all objective weights are zero");
  }
  if ((ob.antiresonance_order > 0 || ob.antiresonance_depth > 0) && !ob.antiresonance_band) {
    node.Fail("antiresonance terms need 'antiresonance_band: [lo, hi]' (Hz) or 'antiresonance_orders: [lo, hi]'");
  }
  if ((ob.cutoff > 0 || ob.low_frequency_gain > 0) && !ob.lowpass_gain_below_Hz) {
    node.Fail("cutoff and low_frequency_gain terms need 'lowpass_gain_below: F Hz' (the tones the 0 Hz gain is extrapolated from)");
  }
  return ob;
}

}  // namespace

CalibConfig ParseCalibConfig(const std::string& yaml_text, const std::string& source, const std::string& base_dir) {
  const ConfigNode root = ConfigNode::LoadString(yaml_text, source);
  if (!root.IsMap()) root.Fail("a CALIB file is a mapping (model:, dataset:, parameters:, ...)");
  root.CheckKeys({"model", "dataset", "plan", "initial_from", "points", "bands", "parameters", "tables", "objective",
                  "mode", "solver", "targets", "polish", "description", "builds"});
  CalibConfig c;
  c.source = source;
  auto path_of = [&](const ConfigNode& n) {
    std::string p = Resolve(base_dir, n.Scalar());
    RejectTruthFile(p, n.Where());
    return p;
  };
  auto points_of = [](const ConfigNode& p) {
    std::vector<std::string> ids;
    if (p.IsScalar()) {
      if (p.Scalar() != "all") p.Fail(fmt::format("points must be 'all' or a list of point ids (got '{}')", p.Scalar()));
    } else {
      for (const auto& it : p.Items()) ids.push_back(it.Scalar());
    }
    return ids;
  };
  auto bands_of = [](const ConfigNode& b) {
    std::vector<modal::FrequencyBand> bands;
    const auto items = b.Items();
    if (!items.empty() && items[0].IsScalar()) {
      bands.push_back(ParseBand(b));
    } else {
      for (const auto& it : items) bands.push_back(ParseBand(it));
    }
    return bands;
  };
  const auto builds = root.Optional("builds");
  if (builds) {
    // a joint calibration: each build has its own model, dataset, plan and points
    for (const char* key : {"model", "dataset", "plan", "points"}) {
      if (auto n = root.Optional(key)) {
        n->Fail(fmt::format("a CALIB with 'builds:' gives '{}' per build, not at the top", key));
      }
    }
    if (builds->IsScalar() || builds->Items().empty()) builds->Fail("builds is a list of {name, model, dataset, ...}");
    for (const auto& it : builds->Items()) {
      it.CheckKeys({"name", "model", "dataset", "plan", "points", "bands", "objective"});
      BuildConfig bc;
      bc.where = it.Where();
      bc.name = it.String("name");
      if (bc.name.empty() || !std::all_of(bc.name.begin(), bc.name.end(), [](unsigned char ch) {
            return std::isalnum(ch) || ch == '_' || ch == '-';
          })) {
        it.Child("name").Fail(fmt::format("'{}' is no build name (letters, digits, '_' and '-' only)", EscapeControl(bc.name)));
      }
      for (const auto& other : c.builds) {
        if (other.name == bc.name) it.Child("name").Fail(fmt::format("build '{}' is listed twice", bc.name));
      }
      bc.model_path = path_of(it.Child("model"));
      bc.dataset_path = path_of(it.Child("dataset"));
      if (auto pl = it.Optional("plan")) bc.plan_path = path_of(*pl);
      if (auto p = it.Optional("points")) bc.points = points_of(*p);
      if (auto b = it.Optional("bands")) bc.bands = bands_of(*b);
      if (auto o = it.Optional("objective")) bc.objective = ParseObjective(*o);
      c.builds.push_back(std::move(bc));
    }
  } else {
    c.model_path = path_of(root.Child("model"));
    c.dataset_path = path_of(root.Child("dataset"));
    if (auto pl = root.Optional("plan")) c.plan_path = path_of(*pl);
    if (auto p = root.Optional("points")) c.points = points_of(*p);
  }
  // which builds hold a free parameter or table, and whether each has its own value
  auto build_keys = [&](const ConfigNode& it, std::vector<std::string>& names, bool& per_build) {
    if (auto n = it.Optional("builds")) {
      if (!builds) n->Fail("'builds' names builds of a joint calibration (a CALIB with 'builds:')");
      for (const auto& b : n->Items()) {
        const std::string name = b.Scalar();
        if (std::none_of(c.builds.begin(), c.builds.end(), [&](const BuildConfig& bc) { return bc.name == name; })) {
          b.Fail(fmt::format("'{}' is not a build of this CALIB", EscapeControl(name)));
        }
        names.push_back(name);
      }
      if (names.empty()) n->Fail("builds is a non-empty list of build names");
    }
    if (auto n = it.Optional("per_build")) {
      if (!builds) n->Fail("'per_build' is for a joint calibration (a CALIB with 'builds:')");
      per_build = ParseBool(*n);
    }
  };
  if (auto init = root.Optional("initial_from")) c.initial_from = path_of(*init);
  if (auto b = root.Optional("bands")) c.bands = bands_of(*b);
  if (auto ps = root.Optional("parameters")) {
    for (const auto& it : ps->Items()) {
      it.CheckKeys({"path", "initial", "lower", "upper", "scale", "prior", "builds", "per_build"});
      ParameterConfig pc;
      pc.where = it.Where();
      pc.path = it.String("path");
      pc.initial = it.String("initial", "");
      pc.lower = it.Child("lower").Scalar();
      pc.upper = it.Child("upper").Scalar();
      if (auto s = it.Optional("scale")) pc.scale = ParseScale(*s);
      if (auto pr = it.Optional("prior")) {
        if (pr->IsScalar()) {
          auto [m, s] = SplitPlusMinus(*pr);
          pc.prior_mean = m;
          pc.prior_sigma = s;
        } else {
          pr->CheckKeys({"mean", "sigma"});
          pc.prior_mean = pr->String("mean");
          pc.prior_sigma = pr->String("sigma");
        }
      }
      build_keys(it, pc.builds, pc.per_build);
      c.parameters.push_back(std::move(pc));
    }
  }
  if (auto ts = root.Optional("tables")) {
    for (const auto& it : ts->Items()) {
      it.CheckKeys({"path", "lower", "upper", "scale", "smoothness", "monotone", "at_most", "fixed_knots", "builds",
                    "per_build"});
      TableConfig tc;
      tc.where = it.Where();
      tc.prefix = it.String("path");
      if (it.Has("lower")) tc.lower = it.String("lower");
      if (it.Has("upper")) tc.upper = it.String("upper");
      if (auto s = it.Optional("scale")) tc.scale = ParseScale(*s);
      if (auto s = it.Optional("smoothness")) tc.smoothness = ParseNumber(*s);
      if (auto s = it.Optional("monotone")) tc.monotone = ParseBool(*s);
      if (auto s = it.Optional("at_most")) tc.at_most = s->Scalar();
      if (auto s = it.Optional("fixed_knots")) {
        for (const auto& k : s->Items()) tc.fixed_knots.push_back(k.Scalar());
      }
      build_keys(it, tc.builds, tc.per_build);
      c.tables.push_back(std::move(tc));
    }
  }
  if (c.parameters.empty() && c.tables.empty()) root.Fail("nothing to fit: give 'parameters:' and/or 'tables:'");
  if (builds) {
    // A path is one entry, shared by its builds; several entries for one path only as one value
    // per build each (per_build) for builds no other entry names: else bounds, scale or prior
    // would silently merge.
    auto check_unique = [&](const std::string& path, const std::string& where, const std::vector<std::string>& names, bool per_build,
                            const std::string& other_where, const std::vector<std::string>& other_names, bool other_per_build) {
      const auto all = [&](const std::vector<std::string>& v) {
        std::vector<std::string> out;
        if (v.empty()) {
          for (const auto& bc : c.builds) out.push_back(bc.name);
        } else {
          out = v;
        }
        return out;
      };
      const auto a = all(names), b = all(other_names);
      const bool overlap = std::any_of(a.begin(), a.end(), [&](const std::string& n) { return std::find(b.begin(), b.end(), n) != b.end(); });
      if (overlap || !per_build || !other_per_build) {
        throw std::invalid_argument(fmt::format("{}: path: '{}' is also listed at {}; a shared parameter is one entry (several "
                                                "entries for one path only with per_build: true and builds: naming different "
                                                "builds)",
                                                where, path, other_where));
      }
    };
    for (size_t i = 0; i < c.parameters.size(); ++i) {
      for (size_t k = 0; k < i; ++k) {
        const auto& p = c.parameters[i];
        const auto& q = c.parameters[k];
        if (p.path == q.path) check_unique(p.path, p.where, p.builds, p.per_build, q.where, q.builds, q.per_build);
      }
    }
    for (size_t i = 0; i < c.tables.size(); ++i) {
      for (size_t k = 0; k < i; ++k) {
        const auto& p = c.tables[i];
        const auto& q = c.tables[k];
        if (p.prefix == q.prefix) check_unique(p.prefix, p.where, p.builds, p.per_build, q.where, q.builds, q.per_build);
      }
    }
  }
  if (auto o = root.Optional("objective")) c.objective = ParseObjective(*o);
  if (auto m = root.Optional("mode")) {
    const std::string s = m->Scalar();
    if (s == "linear") {
      c.mode = EvalMode::Linear;
    } else if (s == "time") {
      c.mode = EvalMode::Time;
    } else {
      m->Fail(fmt::format("mode must be 'linear' or 'time' (got '{}')", s));
    }
    if (c.mode == EvalMode::Time && c.plan_path.empty() && !builds) {
      m->Fail("mode 'time' needs 'plan:' (the dataset's own test plan, relative to this file)");
    }
    for (const auto& bc : c.builds) {
      if (c.mode == EvalMode::Time && bc.plan_path.empty()) {
        m->Fail(fmt::format("mode 'time' needs 'plan:' in every build ({} has none)", bc.where));
      }
    }
  }
  if (auto s = root.Optional("solver")) {
    s->CheckKeys({"method", "global", "multistart", "seed", "include_initial", "max_iterations",
                  "global_max_evaluations", "threads", "jacobian", "differences", "progress", "fd_step"});
    auto& sc = c.solver;
    if (auto n = s->Optional("method")) {
      const auto m = FromText(kMethods, n->Scalar());
      if (!m) n->Fail(fmt::format("method must be 'lm' or 'surrogate' (got '{}')", n->Scalar()));
      sc.method = *m;
      if (sc.method == SolverMethod::Surrogate && c.mode != EvalMode::Time) {
        n->Fail("method 'surrogate' corrects the linear model by the virtual test: it needs mode: time");
      }
    }
    if (auto n = s->Optional("global")) {
      const auto g = FromText(kGlobals, n->Scalar());
      if (!g) n->Fail(fmt::format("global must be none, crs2, isres, mlsl or direct (got '{}')", n->Scalar()));
      sc.global = *g;
    }
    auto integer = [&](const char* key, int& dst, int min) {
      if (auto n = s->Optional(key)) {
        const double v = ParseNumber(*n);
        if (v != static_cast<int>(v) || v < min) n->Fail(fmt::format("must be an integer >= {} (got {})", min, n->Scalar()));
        dst = static_cast<int>(v);
      }
    };
    integer("multistart", sc.multistart, 1);
    integer("max_iterations", sc.max_iterations, 1);
    integer("global_max_evaluations", sc.global_max_evaluations, 1);
    integer("threads", sc.threads, 1);
    if (auto n = s->Optional("seed")) sc.seed = static_cast<std::uint64_t>(ParseNumber(*n));
    if (auto n = s->Optional("include_initial")) sc.include_initial = ParseBool(*n);
    if (auto n = s->Optional("progress")) sc.progress = ParseBool(*n);
    if (auto n = s->Optional("fd_step")) {
      sc.fd_step = ParseNumber(*n);
      if (!(sc.fd_step > 0 && sc.fd_step < 0.1)) n->Fail(fmt::format("fd_step must be in (0, 0.1) (got {})", n->Scalar()));
    }
    if (auto n = s->Optional("differences")) {
      const auto d = n->Scalar().empty() ? std::nullopt : FromText(kDifferences, n->Scalar());
      if (!d) n->Fail(fmt::format("differences must be 'forward' or 'central' (got '{}')", n->Scalar()));
      sc.differences = *d;
    }
    if (auto n = s->Optional("jacobian")) {
      const auto j = FromText(kJacobians, n->Scalar());
      if (!j) n->Fail(fmt::format("jacobian must be 'parallel', 'plain' or 'linear' (got '{}')", n->Scalar()));
      sc.jacobian = *j;
    }
  }
  if (auto pn = root.Optional("polish")) {
    pn->CheckKeys({"mode", "bands", "jacobian", "method", "max_iterations", "hold", "objective", "steady_state"});
    auto& po = c.polish;
    po.enabled = true;
    if (c.mode != EvalMode::Linear) pn->Fail("a polish follows a linear fit (mode: linear)");
    if (c.plan_path.empty() && !builds) pn->Fail("a time-domain polish needs 'plan:' (the dataset's own test plan)");
    for (const auto& bc : c.builds) {
      if (bc.plan_path.empty()) pn->Fail(fmt::format("a time-domain polish needs 'plan:' in every build ({} has none)", bc.where));
    }
    if (auto m = pn->Optional("mode")) {
      if (m->Scalar() != "time") m->Fail(fmt::format("polish mode must be 'time' (got '{}')", m->Scalar()));
    }
    if (auto b = pn->Optional("bands")) {
      const auto items = b->Items();
      if (!items.empty() && items[0].IsScalar()) {
        po.bands.push_back(ParseBand(*b));
      } else {
        for (const auto& it : items) po.bands.push_back(ParseBand(it));
      }
    }
    if (auto n = pn->Optional("jacobian")) {
      const auto j = FromText(kJacobians, n->Scalar());
      if (!j || *j == JacobianKind::Plain) {
        n->Fail(fmt::format("polish jacobian must be 'linear' or 'parallel' (got '{}')", n->Scalar()));
      }
      po.jacobian = *j;
    }
    if (auto n = pn->Optional("method")) {
      const auto m = FromText(kMethods, n->Scalar());
      if (!m) n->Fail(fmt::format("polish method must be 'lm' or 'surrogate' (got '{}')", n->Scalar()));
      po.method = *m;
    }
    if (auto n = pn->Optional("max_iterations")) {
      const double v = ParseNumber(*n);
      if (v != static_cast<int>(v) || v < 1) n->Fail(fmt::format("must be an integer >= 1 (got {})", n->Scalar()));
      po.max_iterations = static_cast<int>(v);
    }
    if (auto h = pn->Optional("hold")) {
      for (const auto& it : h->Items()) {
        const std::string path = it.Scalar();
        const bool known = std::any_of(c.parameters.begin(), c.parameters.end(), [&](const auto& p) { return p.path == path; }) ||
                           std::any_of(c.tables.begin(), c.tables.end(), [&](const auto& t) { return t.prefix == path; });
        if (!known) it.Fail(fmt::format("'{}' is not a free parameter or table of this CALIB", path));
        po.hold.push_back(path);
      }
    }
    if (auto o = pn->Optional("objective")) po.objective = ParseObjective(*o);
    if (auto n = pn->Optional("steady_state")) {
      const std::string v = n->Scalar();
      if (v != "periodic" && v != "settle") n->Fail(fmt::format("must be 'periodic' or 'settle' (got '{}')", v));
      po.periodic = v == "periodic";
    }
  }
  if (auto t = root.Optional("targets")) {
    t->CheckKeys({"fn_pct", "zeta_pct"});
    if (auto n = t->Optional("fn_pct")) c.targets.fn_pct = ParseNumber(*n);
    if (auto n = t->Optional("zeta_pct")) c.targets.zeta_pct = ParseNumber(*n);
  }
  return c;
}

void RequireSingleBuild(const CalibConfig& config, const std::string& what) {
  if (config.builds.empty()) return;
  throw std::invalid_argument(fmt::format("{}: builds: {} takes a CALIB of one model and one dataset; a joint calibration "
                                          "is fitted by ttfit fit and compared by ttfit compare (builds/NAME/ hold each build's results)",
                                          config.source, what));
}

std::vector<std::string> CalibInputFiles(const CalibConfig& config) {
  std::vector<std::string> v = {config.model_path, config.dataset_path, config.plan_path, config.initial_from};
  for (const auto& b : config.builds) v.insert(v.end(), {b.model_path, b.dataset_path, b.plan_path});
  return v;
}

bool InBuild(const std::vector<std::string>& builds, const std::string& build) {
  return builds.empty() || std::find(builds.begin(), builds.end(), build) != builds.end();
}

CalibConfig BuildCalibConfig(const CalibConfig& joint, size_t b) {
  const BuildConfig& bc = joint.builds.at(b);
  CalibConfig c = joint;
  c.builds.clear();
  c.part_of_joint = true;
  c.source = fmt::format("{} (build '{}')", joint.source, bc.name);
  c.model_path = bc.model_path;
  c.dataset_path = bc.dataset_path;
  c.plan_path = bc.plan_path;
  c.points = bc.points;
  if (!bc.bands.empty()) c.bands = bc.bands;
  if (bc.objective) c.objective = *bc.objective;
  c.model_text.reset();
  c.initial_from.clear();  // the joint problem's names ("path@build"): applied there
  c.initial_si.clear();
  std::erase_if(c.parameters, [&](const ParameterConfig& pc) { return !InBuild(pc.builds, bc.name); });
  std::erase_if(c.tables, [&](const TableConfig& tc) { return !InBuild(tc.builds, bc.name); });
  const std::string in_build = fmt::format(" (build '{}')", bc.name);  // messages of the build's own checks name it
  for (auto& pc : c.parameters) pc.where += in_build;
  for (auto& tc : c.tables) tc.where += in_build;
  if (c.parameters.empty() && c.tables.empty()) {
    throw std::invalid_argument(fmt::format("{}: build '{}' holds no free parameter or table", bc.where, bc.name));
  }
  return c;
}

CalibConfig LoadCalibConfig(const std::string& path) {
  RejectTruthFile(path, path);
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot open the CALIB file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseCalibConfig(ss.str(), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace ttfit::calibration
