// PLAN.yaml parsing and validation, tone grouping, phases, excitation and CSV output.
#include "estimation/signal/test_plan.hpp"

#include "common/atomic_file.hpp"
#include "common/yaml_text.hpp"

#include <yaml-cpp/depthguard.h>

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>

namespace ttfit::signal {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

const char* KindName(Quantity q) {
  switch (q) {
    case Quantity::Speed: return "a speed (rpm or rad/s)";
    case Quantity::Torque: return "a torque (Nm)";
    case Quantity::Frequency: return "a frequency (Hz)";
    case Quantity::Time: return "a time (s)";
  }
  return "?";
}

// Parsing context: source name and error formatting.
struct Ctx {
  std::string source;

  int Line(const YAML::Node& n) const { return n.Mark().line >= 0 ? n.Mark().line + 1 : 1; }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key, const std::string& msg) const {
    throw PlanError(EscapeControl(fmt::format("{}:{}: {}: {}", source, Line(at), key, msg)));
  }
  [[noreturn]] void FailLine(int line, const std::string& key, const std::string& msg) const {
    throw PlanError(EscapeControl(fmt::format("{}:{}: {}: {}", source, line, key, msg)));
  }

  // Rejects keys of map `m` (named `path`) that are not in `allowed`.
  void CheckKeys(const YAML::Node& m, const std::string& path,
                 std::initializer_list<const char*> allowed) const {
    if (!m.IsMap()) Fail(m, path, "must be a map");
    for (auto it = m.begin(); it != m.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        Fail(it->first, Join(path, k), fmt::format("unknown key (allowed: {})", list));
      }
    }
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  YAML::Node Require(const YAML::Node& m, const std::string& path, const char* key) const {
    YAML::Node n = m[key];
    if (!n.IsDefined() || n.IsNull()) Fail(m, Join(path, key), "missing required key");
    return n;
  }

  std::string ScalarOf(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "must be a single value");
    return n.Scalar();
  }

  double QuantityOf(const YAML::Node& n, const std::string& key, Quantity q) const {
    const std::string text = ScalarOf(n, key);
    try {
      return ParseQuantity(text, q);
    } catch (const std::invalid_argument& e) {
      Fail(n, key, e.what());
    }
  }

  double NumberOf(const YAML::Node& n, const std::string& key) const {
    const std::string text = Trim(ScalarOf(n, key));
    double v = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
      Fail(n, key, fmt::format("'{}' is not a number", text));
    return v;
  }

  long long IntegerOf(const YAML::Node& n, const std::string& key) const {
    const std::string text = Trim(ScalarOf(n, key));
    long long v = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size())
      Fail(n, key, fmt::format("'{}' is not an integer", text));
    return v;
  }

  std::uint64_t UnsignedOf(const YAML::Node& n, const std::string& key) const {
    const std::string text = Trim(ScalarOf(n, key));
    std::uint64_t v = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size())
      Fail(n, key, fmt::format("'{}' is not a non-negative integer", text));
    return v;
  }

  bool BoolOf(const YAML::Node& n, const std::string& key) const {
    const std::string t = ScalarOf(n, key);
    if (t == "true" || t == "yes" || t == "on") return true;
    if (t == "false" || t == "no" || t == "off") return false;
    Fail(n, key, fmt::format("'{}' is not true or false", t));
  }
};

double SnapHz(double f) { return std::round(f * 1e9) / 1e9; }

// A frequency entry: "12 Hz" or {start, stop, step}.
void ParseFrequencyEntry(const Ctx& c, const YAML::Node& e, const std::string& key,
                         std::vector<std::pair<double, int>>& out) {
  if (e.IsScalar()) {
    out.emplace_back(c.QuantityOf(e, key, Quantity::Frequency), c.Line(e));
    return;
  }
  c.CheckKeys(e, key, {"start", "stop", "step"});
  const YAML::Node ns = c.Require(e, key, "start"), ne = c.Require(e, key, "stop"),
                   nd = c.Require(e, key, "step");
  const double start = c.QuantityOf(ns, key + ".start", Quantity::Frequency);
  const double stop = c.QuantityOf(ne, key + ".stop", Quantity::Frequency);
  const double step = c.QuantityOf(nd, key + ".step", Quantity::Frequency);
  if (!(step > 0)) c.Fail(nd, key + ".step", fmt::format("must be > 0 (got {} Hz)", step));
  if (!(stop >= start))
    c.Fail(ne, key + ".stop", fmt::format("{} Hz is below start {} Hz", stop, start));
  const double n_steps = std::round((stop - start) / step);
  if (std::abs(start + n_steps * step - stop) > 1e-9 * std::max(1.0, std::abs(stop)))
    c.Fail(ne, key + ".stop",
           fmt::format("{} Hz is not start + k*step ({} Hz + k*{} Hz)", stop, start, step));
  if (n_steps > 1e6) c.Fail(nd, key + ".step", "gives more than a million frequencies");
  for (long long i = 0; i <= static_cast<long long>(n_steps); ++i)
    out.emplace_back(SnapHz(start + static_cast<double>(i) * step), c.Line(e));
}

}  // namespace

double ParseQuantity(const std::string& text_in, Quantity kind) {
  const std::string text = Trim(text_in);
  double v = 0;
  const char* b = text.data();
  const char* e = text.data() + text.size();
  {
    const std::size_t s = (!text.empty() && (text[0] == '-' || text[0] == '+')) ? 1 : 0;
    if (text.size() > s + 1 && text[s] == '0' && (text[s + 1] == 'x' || text[s + 1] == 'X'))
      throw std::invalid_argument(fmt::format("'{}' is a hexadecimal number (write it in decimal)", text));
  }
  const auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc::result_out_of_range)
    throw std::invalid_argument(fmt::format("'{}' is out of the range of a number", text));
  if (r.ec != std::errc() || !std::isfinite(v))
    throw std::invalid_argument(
        fmt::format("'{}' is not a number with a unit (expected {})", text, KindName(kind)));
  const std::string unit = Trim(std::string(r.ptr, e));
  if (unit.empty())
    throw std::invalid_argument(
        fmt::format("'{}' needs a unit (expected {}, e.g. '{}')", text, KindName(kind),
                    kind == Quantity::Speed      ? "750 rpm"
                    : kind == Quantity::Torque   ? "150 Nm"
                    : kind == Quantity::Frequency ? "0.5 Hz"
                                                  : "20 s"));
  switch (kind) {
    case Quantity::Speed:
      if (unit == "rpm") return v;
      if (unit == "rad/s") return v * 60.0 / (2.0 * std::numbers::pi);
      break;
    case Quantity::Torque:
      if (unit == "Nm") return v;
      break;
    case Quantity::Frequency:
      if (unit == "Hz") return v;
      break;
    case Quantity::Time:
      if (unit == "s") return v;
      break;
  }
  throw std::invalid_argument(
      fmt::format("unit '{}' in '{}' is not {}", unit, text, KindName(kind)));
}

std::size_t TestPlan::RecordSamples() const {
  return static_cast<std::size_t>(std::llround(record_s * fs_Hz));
}
std::size_t TestPlan::SettleSamples() const {
  return static_cast<std::size_t>(std::llround(settle_s * fs_Hz));
}

std::vector<double> PlanPhases(std::size_t n, PhaseMode mode, std::uint64_t seed) {
  std::vector<double> p(n, 0.0);
  if (mode == PhaseMode::Zero) return p;
  std::mt19937_64 rng(seed);
  for (auto& v : p) v = std::floor(Uniform01(rng) * 360.0);  // integer degrees 0..359
  return p;
}

std::vector<PlanRecord> GroupTones(const std::vector<double>& f, const std::vector<double>& ph,
                                   int tones, ToneGrouping grouping) {
  if (tones < 1) throw std::invalid_argument("tones per record must be >= 1");
  if (ph.size() != f.size())
    throw std::invalid_argument(
        fmt::format("{} phases for {} frequencies", ph.size(), f.size()));
  const std::size_t L = f.size(), T = static_cast<std::size_t>(tones);
  const std::size_t R = (L + T - 1) / T;  // number of records
  std::vector<PlanRecord> recs(R);
  for (std::size_t r = 0; r < R; ++r) {
    recs[r].index = static_cast<int>(r + 1);
    for (std::size_t j = 0; j < T; ++j) {
      const std::size_t i = grouping == ToneGrouping::Spaced ? j * R + r : r * T + j;
      if (i >= L) continue;
      recs[r].tones_Hz.push_back(f[i]);
      recs[r].phases_deg.push_back(ph[i]);
    }
  }
  return recs;
}

std::vector<PlanRecord> TestPlan::RecordsAt(std::size_t point) const {
  if (point >= points.size())
    throw std::out_of_range(fmt::format("point {} of a plan with {} points", point, points.size()));
  if (!per_point_phases) return records;
  return GroupTones(frequencies_Hz, PlanPhases(frequencies_Hz.size(), phase_mode, MixSeed(seed, point)),
                    tones_per_record, grouping);
}

TestPlan ParseTestPlan(const std::string& yaml_text, const std::string& source_name) {
  Ctx c{source_name};
  YAML::Node root;
  std::string text = yaml_text;
  if (auto problem = PrepareYamlText(text)) {
    throw PlanError(fmt::format("{}:{}: {}", source_name, problem->line, problem->message));
  }
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw PlanError(fmt::format("{}:{}: YAML nesting too deep", source_name, e.mark.line + 1));
  } catch (const YAML::Exception& e) {
    throw PlanError(fmt::format("{}:{}: YAML syntax error: {}", source_name, std::max(e.mark.line + 1, 1), e.msg));
  }
  if (!root.IsMap()) {
    c.FailLine(std::max(c.Line(root), 1), "(top level)",
               root.IsNull() ? "the plan is empty (expected a YAML map with sampling, spectral, ...)"
                             : "a plan must be a YAML map");
  }
  c.CheckKeys(root, "", {"name", "description", "sampling", "spectral", "frequencies", "excitation", "points"});

  TestPlan p;
  p.source = source_name;
  if (root["name"]) p.name = c.ScalarOf(root["name"], "name");
  if (root["description"]) p.description = c.ScalarOf(root["description"], "description");

  // sampling
  const YAML::Node sm = c.Require(root, "", "sampling");
  c.CheckKeys(sm, "sampling", {"fs", "settle", "record"});
  const YAML::Node n_fs = c.Require(sm, "sampling", "fs");
  p.fs_Hz = c.QuantityOf(n_fs, "sampling.fs", Quantity::Frequency);
  if (!(p.fs_Hz > 0)) c.Fail(n_fs, "sampling.fs", fmt::format("must be > 0 (got {} Hz)", p.fs_Hz));
  const YAML::Node n_rec = c.Require(sm, "sampling", "record");
  p.record_s = c.QuantityOf(n_rec, "sampling.record", Quantity::Time);
  if (!(p.record_s > 0))
    c.Fail(n_rec, "sampling.record", fmt::format("must be > 0 (got {} s)", p.record_s));
  if (sm["settle"]) {
    p.settle_s = c.QuantityOf(sm["settle"], "sampling.settle", Quantity::Time);
    if (!(p.settle_s >= 0))
      c.Fail(sm["settle"], "sampling.settle", fmt::format("must be >= 0 (got {} s)", p.settle_s));
  }
  const double rec_samples = p.record_s * p.fs_Hz;
  if (!(rec_samples <= kMaxRecordSamples))
    c.Fail(n_rec, "sampling.record",
           fmt::format("{:g} s at {:g} Hz is {:.3g} samples per record; at most {:g}", p.record_s, p.fs_Hz, rec_samples,
                       kMaxRecordSamples));
  if (!(p.settle_s * p.fs_Hz <= kMaxRecordSamples))
    c.Fail(sm["settle"], "sampling.settle",
           fmt::format("{:g} s at {:g} Hz is {:.3g} samples; at most {:g}", p.settle_s, p.fs_Hz, p.settle_s * p.fs_Hz,
                       kMaxRecordSamples));
  if (std::abs(rec_samples - std::round(rec_samples)) > 1e-6)
    c.Fail(n_rec, "sampling.record",
           fmt::format("{} s is not a whole number of samples at {} Hz", p.record_s, p.fs_Hz));

  // spectral
  const YAML::Node sp = c.Require(root, "", "spectral");
  c.CheckKeys(sp, "spectral", {"df", "overlap", "window", "symmetry", "tone_tolerance"});
  const YAML::Node n_df = c.Require(sp, "spectral", "df");
  p.spectral.df_Hz = c.QuantityOf(n_df, "spectral.df", Quantity::Frequency);
  if (!(p.spectral.df_Hz > 0))
    c.Fail(n_df, "spectral.df", fmt::format("must be > 0 (got {} Hz)", p.spectral.df_Hz));
  if (sp["overlap"]) {
    p.spectral.overlap = c.NumberOf(sp["overlap"], "spectral.overlap");
    if (!(p.spectral.overlap >= 0 && p.spectral.overlap < 1))
      c.Fail(sp["overlap"], "spectral.overlap",
             fmt::format("must be in [0, 1) (got {})", p.spectral.overlap));
  }
  if (sp["window"]) {
    try {
      p.spectral.window = ParseWindow(c.ScalarOf(sp["window"], "spectral.window"));
    } catch (const std::invalid_argument& e) {
      c.Fail(sp["window"], "spectral.window", e.what());
    }
  }
  if (sp["symmetry"]) {
    const std::string s = c.ScalarOf(sp["symmetry"], "spectral.symmetry");
    if (s == "symmetric") p.spectral.symmetry = WindowSymmetry::Symmetric;
    else if (s == "periodic") p.spectral.symmetry = WindowSymmetry::Periodic;
    else c.Fail(sp["symmetry"], "spectral.symmetry", fmt::format("'{}' is not symmetric or periodic", s));
  }
  if (sp["tone_tolerance"]) {
    p.spectral.tone_tolerance_Hz = c.QuantityOf(sp["tone_tolerance"], "spectral.tone_tolerance", Quantity::Frequency);
    if (!(p.spectral.tone_tolerance_Hz >= 0))
      c.Fail(sp["tone_tolerance"], "spectral.tone_tolerance", "must be >= 0 Hz");
  }
  // block length and record length
  const double df = p.spectral.df_Hz;
  const double n_block_real = p.fs_Hz / df;
  if (std::abs(n_block_real - std::round(n_block_real)) > 1e-6 * std::max(1.0, n_block_real))
    c.Fail(n_df, "spectral.df",
           fmt::format("fs/df = {}/{} is not a whole number of samples", p.fs_Hz, df));
  if (std::round(n_block_real) < 2) c.Fail(n_df, "spectral.df", "fs/df is below 2 samples");
  if (p.record_s < 1.0 / df * (1 - 1e-12))
    c.Fail(n_rec, "sampling.record",
           fmt::format("{} s is shorter than one block 1/df = {} s", p.record_s, 1.0 / df));
  {
    const Segmentation seg = ComputeSegmentation(p.RecordSamples(), p.fs_Hz, p.spectral);
    if (seg.used_samples != p.RecordSamples())
      c.Fail(n_rec, "sampling.record",
             fmt::format("{} s does not hold a whole number of blocks ({} blocks of {} s with "
                         "overlap {} use {} s)",
                         p.record_s, seg.n_blocks, 1.0 / df, p.spectral.overlap,
                         static_cast<double>(seg.used_samples) / p.fs_Hz));
  }

  // frequencies
  const YAML::Node fr = c.Require(root, "", "frequencies");
  std::vector<std::pair<double, int>> freqs;
  if (fr.IsSequence()) {
    if (fr.size() == 0) c.Fail(fr, "frequencies", "is empty");
    for (std::size_t i = 0; i < fr.size(); ++i)
      ParseFrequencyEntry(c, fr[i], fmt::format("frequencies[{}]", i), freqs);
  } else {
    ParseFrequencyEntry(c, fr, "frequencies", freqs);
  }
  std::sort(freqs.begin(), freqs.end());
  for (std::size_t i = 0; i < freqs.size(); ++i) {
    const auto [f, line] = freqs[i];
    if (!(f > 0)) c.FailLine(line, "frequencies", fmt::format("{} Hz must be > 0", f));
    if (f >= p.fs_Hz / 2)
      c.FailLine(line, "frequencies",
                 fmt::format("{} Hz is at or above Nyquist ({} Hz at fs = {} Hz)", f, p.fs_Hz / 2, p.fs_Hz));
    const double k = f / df;
    if (std::abs(k - std::round(k)) > 1e-6)
      c.FailLine(line, "frequencies",
                 fmt::format("{} Hz is not on the df = {} Hz grid (nearest {} Hz)", f, df,
                             SnapHz(std::round(k) * df)));
    if (i > 0 && std::abs(f - freqs[i - 1].first) < 1e-9)
      c.FailLine(line, "frequencies", fmt::format("{} Hz is listed twice", f));
    p.frequencies_Hz.push_back(f);
  }

  // excitation
  const YAML::Node ex = c.Require(root, "", "excitation");
  c.CheckKeys(ex, "excitation", {"tones_per_record", "grouping", "phases", "seed", "per_point_phases"});
  const YAML::Node n_t = c.Require(ex, "excitation", "tones_per_record");
  const long long tones = c.IntegerOf(n_t, "excitation.tones_per_record");
  if (tones < 1 || tones > 1000)
    c.Fail(n_t, "excitation.tones_per_record", fmt::format("must be in 1..1000 (got {})", tones));
  p.tones_per_record = static_cast<int>(tones);
  if (ex["grouping"]) {
    const std::string g = c.ScalarOf(ex["grouping"], "excitation.grouping");
    if (g == "spaced") p.grouping = ToneGrouping::Spaced;
    else if (g == "sequential") p.grouping = ToneGrouping::Sequential;
    else c.Fail(ex["grouping"], "excitation.grouping", fmt::format("'{}' is not spaced or sequential", g));
  }
  if (ex["phases"]) {
    const std::string m = c.ScalarOf(ex["phases"], "excitation.phases");
    if (m == "random") p.phase_mode = PhaseMode::Random;
    else if (m == "zero") p.phase_mode = PhaseMode::Zero;
    else c.Fail(ex["phases"], "excitation.phases", fmt::format("'{}' is not random or zero", m));
  }
  if (p.phase_mode == PhaseMode::Random) {
    p.seed = c.UnsignedOf(c.Require(ex, "excitation", "seed"), "excitation.seed");
  } else if (ex["seed"]) {
    p.seed = c.UnsignedOf(ex["seed"], "excitation.seed");
  }
  if (ex["per_point_phases"]) p.per_point_phases = c.BoolOf(ex["per_point_phases"], "excitation.per_point_phases");

  // points
  const YAML::Node pts = c.Require(root, "", "points");
  if (!pts.IsSequence() || pts.size() == 0) c.Fail(pts, "points", "must be a non-empty list");
  std::set<std::string> labels;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const YAML::Node pn = pts[i];
    const std::string key = fmt::format("points[{}]", i);
    c.CheckKeys(pn, key, {"speed", "mean_torque", "amplitude", "clutch", "label", "speed_ratio"});
    OperatingPoint op;
    op.line = c.Line(pn);
    const YAML::Node ns = c.Require(pn, key, "speed");
    op.speed_rpm = c.QuantityOf(ns, key + ".speed", Quantity::Speed);
    if (!(op.speed_rpm >= 0)) c.Fail(ns, key + ".speed", fmt::format("must be >= 0 (got {} rpm)", op.speed_rpm));
    op.mean_torque_Nm = c.QuantityOf(c.Require(pn, key, "mean_torque"), key + ".mean_torque", Quantity::Torque);
    const YAML::Node na = c.Require(pn, key, "amplitude");
    op.amplitude_Nm = c.QuantityOf(na, key + ".amplitude", Quantity::Torque);
    if (!(op.amplitude_Nm > 0))
      c.Fail(na, key + ".amplitude", fmt::format("must be > 0 (got '{}')", na.Scalar()));
    if (pn["clutch"]) {
      op.clutch = c.ScalarOf(pn["clutch"], key + ".clutch");
      if (op.clutch != "locked" && op.clutch != "open")
        c.Fail(pn["clutch"], key + ".clutch", fmt::format("'{}' is not locked or open", op.clutch));
    }
    if (pn["speed_ratio"]) {
      const double sr = c.NumberOf(pn["speed_ratio"], key + ".speed_ratio");
      if (!(sr > 0 && sr <= 1))
        c.Fail(pn["speed_ratio"], key + ".speed_ratio", fmt::format("must be in (0, 1] (got {})", sr));
      op.speed_ratio = sr;
    }
    op.label = pn["label"] ? c.ScalarOf(pn["label"], key + ".label")
                           : fmt::format("{}rpm_{}Nm_{}Nm", op.speed_rpm, op.mean_torque_Nm, op.amplitude_Nm);
    if (op.label.empty() || op.label.find_first_of(",\"\n\r") != std::string::npos)
      c.Fail(pn, key + ".label", fmt::format("'{}' must be non-empty without commas, quotes or newlines", op.label));
    if (!labels.insert(op.label).second)
      c.Fail(pn, key + ".label", fmt::format("duplicate point '{}' (give each point a unique label)", op.label));
    p.points.push_back(std::move(op));
  }

  p.records = GroupTones(p.frequencies_Hz, PlanPhases(p.frequencies_Hz.size(), p.phase_mode, p.seed),
                         p.tones_per_record, p.grouping);
  return p;
}

TestPlan LoadTestPlan(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PlanError(fmt::format("{}:0: cannot open plan file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseTestPlan(ss.str(), path);
}

MultiSine RecordExcitation(const TestPlan& plan, std::size_t point, std::size_t record) {
  const auto recs = plan.RecordsAt(point);
  if (record >= recs.size())
    throw std::out_of_range(fmt::format("record {} of a plan with {} records", record, recs.size()));
  const OperatingPoint& op = plan.points[point];
  MultiSine m;
  m.mean = op.mean_torque_Nm;
  for (std::size_t i = 0; i < recs[record].tones_Hz.size(); ++i)
    m.tones.push_back({recs[record].tones_Hz[i], op.amplitude_Nm, recs[record].phases_deg[i]});
  return m;
}

std::vector<double> RecordTorque_Nm(const TestPlan& plan, std::size_t point, std::size_t record,
                                    bool include_settle) {
  const MultiSine m = RecordExcitation(plan, point, record);
  if (!include_settle) return m.Sample(plan.fs_Hz, plan.RecordSamples(), 0.0);
  const std::size_t ns = plan.SettleSamples();
  return m.Sample(plan.fs_Hz, ns + plan.RecordSamples(), -static_cast<double>(ns) / plan.fs_Hz);
}

std::string FormatPlanCsv(const TestPlan& plan) {
  std::string out = "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm";
  for (int j = 1; j <= plan.tones_per_record; ++j) out += fmt::format(",f{}_Hz,phase{}_deg", j, j);
  out += '\n';
  for (std::size_t p = 0; p < plan.points.size(); ++p) {
    const auto& op = plan.points[p];
    for (const auto& r : plan.RecordsAt(p)) {
      out += fmt::format("{},{},{},{},{}", op.label, r.index, op.speed_rpm, op.mean_torque_Nm, op.amplitude_Nm);
      for (int j = 0; j < plan.tones_per_record; ++j) {
        if (static_cast<std::size_t>(j) < r.tones_Hz.size())
          out += fmt::format(",{},{}", r.tones_Hz[j], r.phases_deg[j]);
        else
          out += ",,";
      }
      out += '\n';
    }
  }
  return out;
}

void WritePlanCsv(const TestPlan& plan, const std::string& path) { WriteFileAtomically(path, FormatPlanCsv(plan)); }

}  // namespace ttfit::signal
