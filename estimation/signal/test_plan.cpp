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
#include <map>
#include <numbers>
#include <optional>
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
    case Quantity::Angle: return "an angle (deg or rad)";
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

// ---- explicit records (`records:`) ---------------------------------------------------------

constexpr std::size_t kMaxRecordTones = 1000;          // the ceiling of tones_per_record
constexpr std::size_t kMaxPlanTones = 1000000;         // the ceiling of the frequency list
constexpr std::uintmax_t kMaxMatrixBytes = 100000000;  // a test matrix CSV (1e8 bytes)

// A tone and a record as read, each with where it was written ("p.yaml:12: records[0].tones[1]"
// or "m.csv: line 3, column f1_Hz"), for the messages of CheckRecords.
struct ToneIn {
  double f_Hz = 0, phase_deg = 0;
  std::string where, phase_where;
};
struct RecordIn {
  long long index = 0;
  std::string where;        // the record
  std::string index_where;  // its number
  std::vector<ToneIn> tones;
};

[[noreturn]] void FailAt(const std::string& where, const std::string& msg) {
  throw PlanError(EscapeControl(where + ": " + msg));
}

// User text quoted in a message, at most 40 characters.
std::string Clip(const std::string& s) { return s.size() > 40 ? s.substr(0, 40) + "..." : s; }

// The records of one point: each non-empty, at most kMaxRecordTones tones, its tones sorted
// (with their phases), > 0, below Nyquist, on the df grid (the rule of `frequencies`), phases
// finite; no tone twice in a record nor in two records (the dataset would measure it twice);
// record numbers unique.
std::vector<PlanRecord> CheckRecords(std::vector<RecordIn> in, const TestPlan& p) {
  std::vector<PlanRecord> out;
  std::set<long long> numbers;
  std::map<double, long long> played;  // tone -> record number
  const double df = p.spectral.df_Hz;
  for (RecordIn& r : in) {
    if (r.tones.empty()) FailAt(r.where, "the record has no tones");
    if (r.tones.size() > kMaxRecordTones)
      FailAt(r.where, fmt::format("the record has {} tones; at most {}", r.tones.size(), kMaxRecordTones));
    if (!numbers.insert(r.index).second)
      FailAt(r.index_where, fmt::format("record {} is listed twice (give each record its own number)", r.index));
    for (const ToneIn& t : r.tones) {
      const double f = t.f_Hz;
      if (!(f > 0)) FailAt(t.where, fmt::format("{} Hz must be > 0", f));
      if (f >= p.fs_Hz / 2)
        FailAt(t.where, fmt::format("{} Hz is at or above Nyquist ({} Hz at fs = {} Hz)", f, p.fs_Hz / 2, p.fs_Hz));
      const double k = f / df;
      if (std::abs(k - std::round(k)) > 1e-6)
        FailAt(t.where, fmt::format("{} Hz is not on the df = {} Hz grid (nearest {} Hz)", f, df,
                                    SnapHz(std::round(k) * df)));
      if (!std::isfinite(t.phase_deg)) FailAt(t.phase_where, "the phase is not finite");
    }
    std::stable_sort(r.tones.begin(), r.tones.end(), [](const ToneIn& a, const ToneIn& b) { return a.f_Hz < b.f_Hz; });
    for (std::size_t i = 1; i < r.tones.size(); ++i) {
      if (r.tones[i].f_Hz - r.tones[i - 1].f_Hz < 1e-9)
        FailAt(r.tones[i].where, fmt::format("{} Hz is played twice in this record", r.tones[i].f_Hz));
    }
    for (const ToneIn& t : r.tones) {
      const auto it = played.lower_bound(t.f_Hz - 1e-9);
      if (it != played.end() && it->first <= t.f_Hz + 1e-9)
        FailAt(t.where, fmt::format("{} Hz is also played in record {} (the dataset would measure it twice)", t.f_Hz,
                                    it->second));
    }
    PlanRecord rec;
    rec.index = static_cast<int>(r.index);
    for (const ToneIn& t : r.tones) {
      played.emplace(t.f_Hz, r.index);
      rec.tones_Hz.push_back(t.f_Hz);
      rec.phases_deg.push_back(t.phase_deg);
    }
    out.push_back(std::move(rec));
  }
  return out;
}

bool SameRecords(const std::vector<PlanRecord>& a, const std::vector<PlanRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].index != b[i].index || a[i].tones_Hz != b[i].tones_Hz || a[i].phases_deg != b[i].phases_deg) return false;
  }
  return true;
}

// records: [{record: N, tones: [...], phases: [...]}, ...]
std::vector<RecordIn> ParseInlineRecords(const Ctx& c, const YAML::Node& rn) {
  if (rn.size() == 0) c.Fail(rn, "records", "is empty (give a list of records or a CSV file name)");
  std::vector<RecordIn> out;
  std::size_t total = 0;
  for (std::size_t i = 0; i < rn.size(); ++i) {
    const YAML::Node e = rn[i];
    const std::string key = fmt::format("records[{}]", i);
    c.CheckKeys(e, key, {"record", "tones", "phases"});
    RecordIn r;
    r.where = r.index_where = fmt::format("{}:{}: {}", c.source, c.Line(e), key);
    r.index = static_cast<long long>(i) + 1;
    if (e["record"]) {
      r.index = c.IntegerOf(e["record"], key + ".record");
      if (r.index < 1 || r.index > 1000000000)
        c.Fail(e["record"], key + ".record", fmt::format("must be in 1..1000000000 (got {})", r.index));
      r.index_where = fmt::format("{}:{}: {}.record", c.source, c.Line(e["record"]), key);
    }
    const YAML::Node tn = c.Require(e, key, "tones");
    if (!tn.IsSequence()) c.Fail(tn, key + ".tones", "must be a list of frequencies, e.g. [8.2 Hz, 29 Hz]");
    total += tn.size();
    if (total > kMaxPlanTones) c.Fail(tn, key + ".tones", "the records hold more than a million tones");
    for (std::size_t j = 0; j < tn.size(); ++j) {
      ToneIn t;
      const std::string tk = fmt::format("{}.tones[{}]", key, j);
      t.f_Hz = c.QuantityOf(tn[j], tk, Quantity::Frequency);
      t.where = t.phase_where = fmt::format("{}:{}: {}", c.source, c.Line(tn[j]), tk);
      r.tones.push_back(std::move(t));
    }
    if (e["phases"]) {
      const YAML::Node pn = e["phases"];
      if (!pn.IsSequence()) c.Fail(pn, key + ".phases", "must be a list of angles, e.g. [12 deg, 200 deg]");
      if (pn.size() != tn.size())
        c.Fail(pn, key + ".phases", fmt::format("{} phases for {} tones (give one phase per tone)", pn.size(), tn.size()));
      for (std::size_t j = 0; j < pn.size(); ++j) {
        const std::string pk = fmt::format("{}.phases[{}]", key, j);
        r.tones[j].phase_deg = c.QuantityOf(pn[j], pk, Quantity::Angle);
        r.tones[j].phase_where = fmt::format("{}:{}: {}", c.source, c.Line(pn[j]), pk);
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells(1);
  for (char ch : line) {
    if (ch == ',') cells.emplace_back();
    else cells.back().push_back(ch);
  }
  return cells;
}

std::optional<double> CsvNumber(const std::string& text) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

bool SameValue(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max({1.0, std::abs(a), std::abs(b)}); }

// records: FILE.csv -- the test matrix in the format of FormatPlanCsv, relative to the plan's
// folder. Returns the records of every plan point (in the order of p.points), unchecked.
std::vector<std::vector<RecordIn>> ReadMatrix(const Ctx& c, const YAML::Node& at, const TestPlan& p) {
  namespace fs = std::filesystem;
  const std::string name = c.ScalarOf(at, "records");
  if (Trim(name).empty()) c.Fail(at, "records", "must be a CSV file name or a list of records");
  fs::path path(name);
  if (path.is_relative()) path = fs::path(c.source).parent_path() / path;
  const std::string file = path.string();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) c.Fail(at, "records", fmt::format("cannot open test matrix '{}' (no such file)", file));
  if (!fs::is_regular_file(st)) c.Fail(at, "records", fmt::format("test matrix '{}' is not a file", file));
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) c.Fail(at, "records", fmt::format("cannot open test matrix '{}'", file));
  if (bytes > kMaxMatrixBytes)
    c.Fail(at, "records", fmt::format("test matrix '{}' is {} bytes; at most {:g}", file, bytes, double(kMaxMatrixBytes)));
  std::ifstream in(path, std::ios::binary);
  if (!in) c.Fail(at, "records", fmt::format("cannot open test matrix '{}'", file));
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a byte-order mark

  const auto fail = [&](std::size_t line, const std::string& msg) -> void {
    FailAt(fmt::format("{}: line {}", file, line), msg);
  };
  std::vector<std::string> lines;
  for (std::size_t b = 0; b <= text.size();) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    std::string l = text.substr(b, e - b);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(std::move(l));
    b = e + 1;
  }

  // header: point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,...
  static const char* const kFixed[] = {"point", "record", "speed_rpm", "mean_torque_Nm", "amplitude_Nm"};
  const std::string layout = "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg,...";
  if (Trim(lines[0]).empty()) fail(1, fmt::format("the test matrix has no header (expected {})", layout));
  std::vector<std::string> header = SplitCells(lines[0]);
  for (auto& h : header) h = Trim(h);
  const auto expected = [&](std::size_t k) {
    if (k < 5) return std::string(kFixed[k]);
    const std::size_t j = (k - 5) / 2 + 1;
    return (k - 5) % 2 == 0 ? fmt::format("f{}_Hz", j) : fmt::format("phase{}_deg", j);
  };
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (header[k] != expected(k))
      FailAt(fmt::format("{}: line 1, column {}", file, k + 1),
             fmt::format("'{}' should be '{}' (the header is {})", Clip(header[k]), expected(k), layout));
  }
  if (header.size() < 7 || (header.size() - 5) % 2 != 0)
    fail(1, fmt::format("the header has {} columns: expected {} (a pair f<j>_Hz,phase<j>_deg per tone)",
                        header.size(), layout));
  const std::size_t n_pairs = (header.size() - 5) / 2;
  if (n_pairs > kMaxRecordTones) fail(1, fmt::format("{} tone columns; at most {}", n_pairs, kMaxRecordTones));

  std::map<std::string, std::size_t> label_index;
  std::string labels;
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    label_index.emplace(p.points[i].label, i);
    if (i < 10) labels += (i ? ", " : "") + p.points[i].label;
    else if (i == 10) labels += ", ...";
  }
  std::vector<std::vector<RecordIn>> out(p.points.size());
  std::size_t total = 0;
  for (std::size_t n = 2; n <= lines.size(); ++n) {
    const std::string& l = lines[n - 1];
    if (Trim(l).empty()) continue;
    const std::vector<std::string> cells = SplitCells(l);
    if (cells.size() != header.size())
      fail(n, fmt::format("{} cells; the header has {}", cells.size(), header.size()));
    const auto where = [&](std::size_t k) { return fmt::format("{}: line {}, column {}", file, n, header[k]); };
    const auto it = label_index.find(cells[0]);
    if (it == label_index.end())
      FailAt(where(0), fmt::format("'{}' is not a point of {} (its points: {})", Clip(cells[0]), c.source, labels));
    const OperatingPoint& op = p.points[it->second];
    RecordIn r;
    r.where = fmt::format("{}: line {}", file, n);
    r.index_where = where(1);
    {
      const std::string t = Trim(cells[1]);
      const auto res = std::from_chars(t.data(), t.data() + t.size(), r.index);
      if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size() || r.index < 1 || r.index > 1000000000)
        FailAt(where(1), fmt::format("'{}' is not a record number (an integer in 1..1000000000)", Clip(t)));
    }
    const double plan_values[3] = {op.speed_rpm, op.mean_torque_Nm, op.amplitude_Nm};
    static const char* const kWhat[3] = {"speed", "mean torque", "amplitude"};
    static const char* const kUnit[3] = {"rpm", "Nm", "Nm"};
    for (std::size_t k = 2; k < 5; ++k) {
      const std::string t = Trim(cells[k]);
      const auto v = CsvNumber(t);
      if (!v) FailAt(where(k), fmt::format("'{}' is not a number", Clip(t)));
      if (!SameValue(*v, plan_values[k - 2]))
        FailAt(where(k), fmt::format("{} is not the {} of point '{}' in {} ({} {})", *v, kWhat[k - 2], op.label,
                                     c.source, plan_values[k - 2], kUnit[k - 2]));
    }
    for (std::size_t j = 0; j < n_pairs; ++j) {
      const std::size_t kf = 5 + 2 * j, kp = kf + 1;
      const std::string ft = Trim(cells[kf]), pt = Trim(cells[kp]);
      if (ft.empty() && pt.empty()) continue;
      if (ft.empty()) FailAt(where(kf), fmt::format("empty, but {} holds a phase", header[kp]));
      if (pt.empty()) FailAt(where(kp), fmt::format("empty, but {} holds a tone", header[kf]));
      ToneIn t;
      const auto f = CsvNumber(ft), ph = CsvNumber(pt);
      if (!f) FailAt(where(kf), fmt::format("'{}' is not a number (a frequency in Hz)", Clip(ft)));
      if (!ph) FailAt(where(kp), fmt::format("'{}' is not a number (a phase in degrees)", Clip(pt)));
      t.f_Hz = *f;
      t.phase_deg = *ph;
      t.where = where(kf);
      t.phase_where = where(kp);
      r.tones.push_back(std::move(t));
    }
    total += r.tones.size();
    if (total > kMaxPlanTones) fail(n, "the test matrix holds more than a million tones");
    out[it->second].push_back(std::move(r));
  }
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    if (out[i].empty())
      FailAt(file, fmt::format("no rows for point '{}' of {} (line {}): the test matrix needs the records of every "
                               "plan point",
                               p.points[i].label, c.source, p.points[i].line));
  }
  return out;
}

// The records of `records:` into p: one list for all points, or per point if they differ.
void ParseExplicitRecords(const Ctx& c, const YAML::Node& rn, TestPlan& p) {
  std::vector<std::vector<PlanRecord>> per_point;
  if (rn.IsSequence()) {
    per_point.push_back(CheckRecords(ParseInlineRecords(c, rn), p));
  } else if (rn.IsScalar()) {
    for (auto& recs : ReadMatrix(c, rn, p)) per_point.push_back(CheckRecords(std::move(recs), p));
  } else {
    c.Fail(rn, "records", "must be a CSV file name or a list of records");
  }
  p.explicit_records = true;
  p.records = per_point.front();
  const bool same = std::all_of(per_point.begin(), per_point.end(),
                                [&](const std::vector<PlanRecord>& r) { return SameRecords(r, p.records); });
  if (!same) p.point_records = per_point;
  std::vector<double> all;
  std::size_t most = 0;
  for (const auto& recs : per_point) {
    for (const auto& r : recs) {
      all.insert(all.end(), r.tones_Hz.begin(), r.tones_Hz.end());
      most = std::max(most, r.tones_Hz.size());
    }
  }
  std::sort(all.begin(), all.end());
  for (double f : all) {
    if (p.frequencies_Hz.empty() || f - p.frequencies_Hz.back() >= 1e-9) p.frequencies_Hz.push_back(f);
  }
  p.tones_per_record = static_cast<int>(most);
}

// The key node of `key` in map m (for messages on the key's line), if present.
std::optional<YAML::Node> KeyNode(const YAML::Node& m, const char* key) {
  for (auto it = m.begin(); it != m.end(); ++it) {
    if (it->first.Scalar() == key) return it->first;
  }
  return std::nullopt;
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
                    : kind == Quantity::Time      ? "20 s"
                                                  : "45 deg"));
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
    case Quantity::Angle:
      if (unit == "deg") return v;
      if (unit == "rad") return v * 180.0 / std::numbers::pi;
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
  if (!point_records.empty()) {
    if (point >= point_records.size())
      throw std::out_of_range(fmt::format("point {} of {} per-point record lists", point, point_records.size()));
    return point_records[point];
  }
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
  c.CheckKeys(root, "",
              {"name", "description", "sampling", "spectral", "frequencies", "excitation", "records", "points"});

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

  const YAML::Node rec_node = root["records"];
  if (rec_node.IsDefined()) {
    // explicit records: the tones and phases are given, nothing is generated
    if (rec_node.IsNull()) c.Fail(*KeyNode(root, "records"), "records", "must be a CSV file name or a list of records");
    if (const auto k = KeyNode(root, "frequencies"))
      c.Fail(*k, "frequencies", "not allowed together with records: (the records give the tones)");
    const YAML::Node ex = root["excitation"];
    if (ex.IsDefined() && !ex.IsNull()) {
      c.CheckKeys(ex, "excitation", {"tones_per_record", "grouping", "phases", "seed", "per_point_phases"});
      if (ex.size() > 0)
        c.Fail(ex.begin()->first, "excitation." + ex.begin()->first.Scalar(),
               "not allowed together with records: (the records give the tones and phases)");
    }
  } else {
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
  }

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

  if (rec_node.IsDefined()) {
    ParseExplicitRecords(c, rec_node, p);
  } else {
    p.records = GroupTones(p.frequencies_Hz, PlanPhases(p.frequencies_Hz.size(), p.phase_mode, p.seed),
                           p.tones_per_record, p.grouping);
  }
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
