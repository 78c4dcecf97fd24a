// CSV back end of the ttfit-dataset (layout in docs/dataset_format.md). Numbers are written in
// shortest round-trip form and parsed with std::from_chars, so HDF5 -> CSV -> HDF5 is exact.
#include "estimation/data/io.hpp"
#include "common/yaml_text.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace ttfit::data::detail {

namespace {

// Column order used when writing; reading accepts any order.
enum Col {
  kPoint, kOutputSpeed, kMeanTorque, kDynTorque, kClutch, kFreq, kTtfrf, kPhase, kCoherence,
  kSpeedFrf, kRecord, kTonePhase, kInputSpeed, kSpeedRatio, kExcitation, kLabel, kProcessing,
  kNumCols
};
const char* const kColNames[kNumCols] = {
    "point",     "output_speed_rpm", "mean_torque_Nm",  "dynamic_torque_Nm", "clutch",
    "frequency_Hz", "ttfrf",         "phase_deg",       "coherence",         "speed_frf",
    "record",    "tone_phase_deg",   "input_speed_rpm", "speed_ratio",       "excitation",
    "label",     "processing"};
// The optional per-tone columns: per point set on all rows or on none.
constexpr int kToneCols[] = {kPhase, kCoherence, kSpeedFrf, kRecord, kTonePhase};
constexpr bool IsRequired(int c) { return c <= kTtfrf; }

struct Cell {
  std::string text;
  bool quoted = false;
  bool Empty() const { return text.empty() && !quoted; }
};

[[noreturn]] void LineFail(const std::string& file, std::size_t line, const std::string& what) {
  throw DataError(EscapeControl(fmt::format("{}: line {}: {}", file, line, what)));
}

std::vector<Cell> SplitCsv(const std::string& file, std::size_t line_no, const std::string& line) {
  std::vector<Cell> cells;
  std::size_t i = 0;
  while (true) {
    Cell cell;
    if (i < line.size() && line[i] == '"') {
      cell.quoted = true;
      ++i;
      while (true) {
        if (i >= line.size()) LineFail(file, line_no, "unterminated quoted field");
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            cell.text += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        cell.text += line[i++];
      }
      if (i < line.size() && line[i] != ',') {
        LineFail(file, line_no, "a closing quote must be followed by ',' or the end of the line");
      }
    } else {
      std::size_t end = line.find(',', i);
      if (end == std::string::npos) end = line.size();
      cell.text = line.substr(i, end - i);
      i = end;
    }
    cells.push_back(std::move(cell));
    if (i >= line.size()) break;
    ++i;  // skip ','
  }
  return cells;
}

std::string Trim(const std::string& s) {
  std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  std::size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::optional<double> ParseDouble(const std::string& text) {
  std::string t = Trim(text);
  const char* b = t.data();
  const char* e = t.data() + t.size();
  if (b != e && *b == '+') ++b;
  if (b == e) return std::nullopt;
  double v = 0;
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e) return std::nullopt;
  return v;
}

std::string Quote(const std::string& s, bool force) {
  const bool need = force || s.empty() || s.find_first_of(",\"") != std::string::npos ||
                    s.front() == '#' || s.front() == ' ' || s.back() == ' ';
  if (!need) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string EscapeText(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    switch (ch) {
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (ch < 0x20 || ch == 0x7f) out += fmt::format("\\x{:02x}", ch);
        else out += static_cast<char>(ch);
    }
  }
  return out;
}

std::string UnescapeText(const std::string& file, std::size_t line, const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\') {
      out += s[i];
      continue;
    }
    if (i + 1 >= s.size()) LineFail(file, line, "description ends in a lone backslash");
    char n = s[++i];
    if (n == '\\') out += '\\';
    else if (n == 'n') out += '\n';
    else if (n == 'r') out += '\r';
    else if (n == 't') out += '\t';
    else if (n == 'x' && i + 2 < s.size()) {
      unsigned v = 0;
      auto [p, ec] = std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16);
      if (ec != std::errc() || p != s.data() + i + 3) {
        LineFail(file, line, "bad \\x escape in description");
      }
      out += static_cast<char>(v);
      i += 2;
    } else {
      LineFail(file, line, fmt::format("unknown escape \\{} in description", n));
    }
  }
  return out;
}

class CsvLocator : public Locator {
 public:
  explicit CsvLocator(const std::vector<std::vector<std::size_t>>& lines) : lines_(lines) {}
  std::string Point(std::size_t p, const MeasuredPoint& pt) const override {
    return fmt::format("line {}, point {}", First(p), pt.id);
  }
  std::string Attr(std::size_t p, const MeasuredPoint& pt, std::string_view name) const override {
    return fmt::format("line {}, point {}, column {}", First(p), pt.id, name);
  }
  std::string Field(std::size_t p, const MeasuredPoint& pt, std::string_view name) const override {
    const auto& l = lines_[p];
    if (l.size() <= 1) return Attr(p, pt, name);
    return fmt::format("lines {}-{}, point {}, column {}", l.front(), l.back(), pt.id, name);
  }
  std::string Element(std::size_t p, const MeasuredPoint& pt, std::string_view name,
                      std::size_t i) const override {
    const auto& l = lines_[p];
    return fmt::format("line {}, point {}, column {}", i < l.size() ? l[i] : First(p), pt.id, name);
  }

 private:
  std::size_t First(std::size_t p) const { return lines_[p].empty() ? 0 : lines_[p].front(); }
  const std::vector<std::vector<std::size_t>>& lines_;
};

}  // namespace

Dataset ReadCsv(const std::string& path) {
  RequireInputFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(fmt::format("{}: cannot open for reading", path));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(fmt::format("{}: read error", path));
  std::string content = ss.str();
  if (content.rfind("\xEF\xBB\xBF", 0) == 0) content.erase(0, 3);  // UTF-8 BOM

  std::vector<std::string> lines;
  {
    std::size_t start = 0;
    while (start <= content.size()) {
      std::size_t end = content.find('\n', start);
      if (end == std::string::npos) end = content.size();
      std::string l = content.substr(start, end - start);
      if (!l.empty() && l.back() == '\r') l.pop_back();
      lines.push_back(std::move(l));
      start = end + 1;
    }
    while (!lines.empty() && lines.back().empty()) lines.pop_back();
  }

  // Line 1: "# ttfit-dataset 1, hardware=<name>"
  Dataset d;
  if (lines.empty()) LineFail(path, 1, "empty file (expected '# ttfit-dataset 1, hardware=<name>')");
  {
    const std::string& l = lines[0];
    std::string rest = l.size() > 0 && l[0] == '#' ? Trim(l.substr(1)) : "";
    const std::string magic = kFormatName;
    if (rest.rfind(magic, 0) != 0) {
      LineFail(path, 1, "wrong format: the first line must be '# ttfit-dataset 1, hardware=<name>'");
    }
    rest = rest.substr(magic.size());
    std::size_t comma = rest.find(',');
    std::string version = Trim(rest.substr(0, comma));
    if (version != std::to_string(kFormatVersion)) {
      LineFail(path, 1, fmt::format("unsupported version \"{}\" (this build reads version {})",
                                    version, kFormatVersion));
    }
    std::string keys = comma == std::string::npos ? "" : Trim(rest.substr(comma + 1));
    const std::string hw = "hardware=";
    if (keys.rfind(hw, 0) != 0) LineFail(path, 1, "missing attribute hardware=<name>");
    d.hardware = keys.substr(hw.size());
  }

  // Comment lines ("# description: ..." is the dataset description), then the header.
  std::size_t k = 1;
  bool have_description = false;
  for (; k < lines.size(); ++k) {
    const std::string& l = lines[k];
    if (l.empty()) continue;
    if (l[0] != '#') break;
    const std::string key = "# description:";
    if (l.rfind(key, 0) == 0) {
      if (have_description) LineFail(path, k + 1, "second description line");
      std::string v = l.substr(key.size());
      if (!v.empty() && v[0] == ' ') v.erase(0, 1);
      d.description = UnescapeText(path, k + 1, v);
      have_description = true;
    }
  }
  if (k >= lines.size()) LineFail(path, k + 1, "missing header line (point,output_speed_rpm,...)");
  const std::size_t header_line = k + 1;
  int col_of[kNumCols];
  std::fill(col_of, col_of + kNumCols, -1);
  const std::vector<Cell> header = SplitCsv(path, header_line, lines[k]);
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string name = Trim(header[c].text);
    auto it = std::find_if(std::begin(kColNames), std::end(kColNames),
                           [&](const char* n) { return name == n; });
    if (it == std::end(kColNames)) {
      std::string allowed;
      for (const char* n : kColNames) {
        if (!allowed.empty()) allowed += ", ";
        allowed += n;
      }
      LineFail(path, header_line,
               fmt::format("unknown column \"{}\" (allowed: {})", name, allowed));
    }
    const int id = static_cast<int>(it - std::begin(kColNames));
    if (col_of[id] >= 0) LineFail(path, header_line, fmt::format("duplicate column {}", name));
    col_of[id] = static_cast<int>(c);
  }
  for (int c = 0; c < kNumCols; ++c) {
    if (IsRequired(c) && col_of[c] < 0) {
      LineFail(path, header_line, fmt::format("missing column {}", kColNames[c]));
    }
  }

  std::vector<std::vector<std::size_t>> point_lines;
  std::map<std::string, std::size_t> first_line_of;  // id -> first line
  std::vector<std::vector<Cell>> first_row;          // per point
  std::vector<std::array<bool, kNumCols>> has;       // per point: optional column set
  for (++k; k < lines.size(); ++k) {
    const std::size_t ln = k + 1;
    const std::string& l = lines[k];
    if (l.empty() || l[0] == '#') continue;
    std::vector<Cell> cells = SplitCsv(path, ln, l);
    if (cells.size() != header.size()) {
      LineFail(path, ln, fmt::format("has {} cells but the header (line {}) has {} columns",
                                     cells.size(), header_line, header.size()));
    }
    auto cell = [&](int c) -> const Cell* { return col_of[c] < 0 ? nullptr : &cells[col_of[c]]; };
    const std::string id = cell(kPoint)->text;
    if (id.empty()) LineFail(path, ln, "column point: missing point id");
    auto where = [&](int c) { return fmt::format("line {}, point {}, column {}", ln, id, kColNames[c]); };
    auto number = [&](int c) -> std::optional<double> {
      const Cell* x = cell(c);
      if (!x || x->Empty()) return std::nullopt;
      auto v = ParseDouble(x->text);
      if (!v) Fail(path, where(c), fmt::format("\"{}\" is not a number", x->text));
      return v;
    };
    auto required = [&](int c) {
      auto v = number(c);
      if (!v) Fail(path, where(c), "missing value");
      return *v;
    };

    const bool new_point = d.points.empty() || d.points.back().id != id;
    if (new_point) {
      if (auto it = first_line_of.find(id); it != first_line_of.end()) {
        Fail(path, fmt::format("line {}, point {}", ln, id),
             fmt::format("duplicate point id \"{}\" (first seen on line {}; the rows of a point "
                         "must be contiguous)",
                         id, it->second));
      }
      first_line_of[id] = ln;
      MeasuredPoint p;
      p.id = id;
      p.output_speed_rpm = required(kOutputSpeed);
      p.mean_torque_Nm = required(kMeanTorque);
      p.dynamic_torque_Nm = required(kDynTorque);
      if (cell(kClutch)->Empty()) Fail(path, where(kClutch), "missing value");
      p.clutch = cell(kClutch)->text;
      p.input_speed_rpm = number(kInputSpeed);
      p.speed_ratio = number(kSpeedRatio);
      if (cell(kExcitation) && !cell(kExcitation)->Empty()) p.excitation = cell(kExcitation)->text;
      if (cell(kLabel) && !cell(kLabel)->Empty()) p.label = cell(kLabel)->text;
      if (cell(kProcessing) && !cell(kProcessing)->Empty()) p.processing = cell(kProcessing)->text;
      d.points.push_back(std::move(p));
      point_lines.emplace_back();
      first_row.push_back(cells);
      std::array<bool, kNumCols> h{};
      for (int c : kToneCols) h[c] = cell(c) && !cell(c)->Empty();
      has.push_back(h);
    } else {
      // operating-point columns must repeat the point's first row
      const std::size_t first = point_lines.back().front();
      for (int c : {kOutputSpeed, kMeanTorque, kDynTorque, kInputSpeed, kSpeedRatio}) {
        if (col_of[c] < 0) continue;
        auto a = number(c);
        const Cell& f = first_row.back()[col_of[c]];
        auto b = f.Empty() ? std::nullopt : ParseDouble(f.text);
        const bool same = a.has_value() == b.has_value() &&
                          (!a || std::memcmp(&*a, &*b, sizeof(double)) == 0);
        if (!same) {
          Fail(path, where(c),
               fmt::format("value \"{}\" differs from \"{}\" on line {} (operating-point columns "
                           "must be equal on all rows of a point)",
                           cell(c)->text, f.text, first));
        }
      }
      for (int c : {kClutch, kExcitation, kLabel}) {
        if (col_of[c] < 0) continue;
        const Cell& f = first_row.back()[col_of[c]];
        if (cell(c)->text != f.text || cell(c)->Empty() != f.Empty()) {
          Fail(path, where(c),
               fmt::format("value \"{}\" differs from \"{}\" on line {} (operating-point columns "
                           "must be equal on all rows of a point)",
                           cell(c)->text, f.text, first));
        }
      }
    }
    MeasuredPoint& p = d.points.back();
    std::vector<std::size_t>& pl = point_lines.back();
    p.frequency_Hz.push_back(required(kFreq));
    p.ttfrf.push_back(required(kTtfrf));
    for (int c : kToneCols) {
      auto v = number(c);
      if (v.has_value() != has.back()[c]) {
        Fail(path, where(c),
             fmt::format("{} here but {} on line {} (an optional column is set on all rows of a "
                         "point or on none: unequal lengths)",
                         v ? "set" : "empty", v ? "empty" : "set", pl.front()));
      }
      if (!v) continue;
      switch (c) {
        case kPhase: p.phase_deg.push_back(*v); break;
        case kCoherence: p.coherence.push_back(*v); break;
        case kSpeedFrf: p.speed_frf.push_back(*v); break;
        case kRecord: p.record.push_back(RecordNumber(path, where(c), *v)); break;
        default: p.tone_phase_deg.push_back(*v); break;
      }
    }
    pl.push_back(ln);
  }

  if (d.points.empty()) {
    LineFail(path, header_line + 1, "no data rows after the header (a dataset needs at least one point)");
  }
  Validate(d, path, CsvLocator(point_lines));
  return d;
}

void WriteCsv(const Dataset& d, const std::string& file, const std::string& name) {
  bool use[kNumCols] = {};
  for (int c = 0; c <= kTtfrf; ++c) use[c] = true;
  for (const MeasuredPoint& p : d.points) {
    if (!p.records.empty()) {
      throw DataError(fmt::format(
          "{}: /points/{}/records: a CSV file cannot hold raw records; write .h5, or drop the "
          "records first (ttfit data convert --drop-records)",
          name, p.id));
    }
    use[kPhase] |= !p.phase_deg.empty();
    use[kCoherence] |= !p.coherence.empty();
    use[kSpeedFrf] |= !p.speed_frf.empty();
    use[kRecord] |= !p.record.empty();
    use[kTonePhase] |= !p.tone_phase_deg.empty();
    use[kInputSpeed] |= p.input_speed_rpm.has_value();
    use[kSpeedRatio] |= p.speed_ratio.has_value();
    use[kExcitation] |= p.excitation.has_value();
    use[kLabel] |= p.label.has_value();
    use[kProcessing] |= p.processing.has_value();
  }
  std::string out = fmt::format("# {} {}, hardware={}\n", kFormatName, kFormatVersion, d.hardware);
  if (!d.description.empty()) out += "# description: " + EscapeText(d.description) + "\n";
  {
    std::string h;
    for (int c = 0; c < kNumCols; ++c) {
      if (!use[c]) continue;
      if (!h.empty()) h += ',';
      h += kColNames[c];
    }
    out += h + "\n";
  }
  auto opt_num = [](const std::optional<double>& v) { return v ? Num(*v) : std::string(); };
  auto opt_str = [](const std::optional<std::string>& v) {
    return v ? Quote(*v, v->empty()) : std::string();
  };
  for (const MeasuredPoint& p : d.points) {
    const std::string id = Quote(p.id, false);
    for (std::size_t i = 0; i < p.frequency_Hz.size(); ++i) {
      std::string row;
      auto add = [&](int c, const std::string& v) {
        if (!use[c]) return;
        if (c != kPoint) row += ',';
        row += v;
      };
      add(kPoint, id);
      add(kOutputSpeed, Num(p.output_speed_rpm));
      add(kMeanTorque, Num(p.mean_torque_Nm));
      add(kDynTorque, Num(p.dynamic_torque_Nm));
      add(kClutch, Quote(p.clutch, false));
      add(kFreq, Num(p.frequency_Hz[i]));
      add(kTtfrf, Num(p.ttfrf[i]));
      add(kPhase, p.phase_deg.empty() ? "" : Num(p.phase_deg[i]));
      add(kCoherence, p.coherence.empty() ? "" : Num(p.coherence[i]));
      add(kSpeedFrf, p.speed_frf.empty() ? "" : Num(p.speed_frf[i]));
      add(kRecord, p.record.empty() ? "" : fmt::format("{}", p.record[i]));
      add(kTonePhase, p.tone_phase_deg.empty() ? "" : Num(p.tone_phase_deg[i]));
      add(kInputSpeed, opt_num(p.input_speed_rpm));
      add(kSpeedRatio, opt_num(p.speed_ratio));
      add(kExcitation, opt_str(p.excitation));
      add(kLabel, opt_str(p.label));
      add(kProcessing, opt_str(p.processing));
      out += row + "\n";
    }
  }
  std::FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) throw std::runtime_error(fmt::format("{}: cannot create file {}", name, file));
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw std::runtime_error(fmt::format("{}: write error", name));
}

}  // namespace ttfit::data::detail
