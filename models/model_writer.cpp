#include "models/model_writer.hpp"

#include "models/model_loader.hpp"
#include "models/network.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace ttfit::models {
namespace {

using Form = ValueLocation::Form;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

// A double-quoted YAML scalar of `s` (quotes and backslashes escaped).
std::string Quoted(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') q.push_back('\\');
    q.push_back(c);
  }
  return q + "\"";
}

// A parameter path as a YAML key: plain when it is letters, digits, '_' and '.', else quoted.
std::string PathKey(const std::string& path) {
  const bool plain = !path.empty() && std::all_of(path.begin(), path.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '.';
  });
  return plain ? path : Quoted(path);
}
bool IsBreak(char c) { return c == '\n' || c == '\r'; }
bool IsSpace(char c) { return IsBlank(c) || IsBreak(c); }

// One replacement of text[begin, end) by `text` (begin == end: an insertion).
struct Edit {
  size_t begin = 0, end = 0;
  std::string text;
  int param = -1;
  std::string flow_entry;  // an insertion into a flow map: the bare "key: value"
  bool new_set = false;    // an entry of a `set:` map the variant does not have yet (appended)
};

// A scalar token as it stands in the text: [begin, end) includes quotes; [content_begin,
// content_end) is what lies between them (a block scalar: its first content line).
struct Token {
  size_t begin = 0, end = 0, content_begin = 0, content_end = 0;
  char style = 'p';        // p plain, ' single-quoted, " double-quoted, | block (| or >)
  bool exact = false;      // the raw content equals the decoded scalar (no escapes, folding)
};

class Writer {
 public:
  Writer(const std::string& text, const std::string& source, const Model& model)
      : t_(text), source_(source), model_(model) {
    if (t_.rfind("\xEF\xBB\xBF", 0) == 0) base_ = 3;  // yaml-cpp's marks count after the BOM
    eol_ = t_.find("\r\n") != std::string::npos ? "\r\n" : "\n";
  }

  const std::string& eol() const { return eol_; }
  size_t base() const { return base_; }

  [[noreturn]] void Fail(int i, const std::string& what) const { FailAt(Who(i), what); }
  [[noreturn]] void FailAt(const std::string& who, const std::string& what) const {
    throw std::runtime_error(fmt::format("{}: cannot write the fitted value: {}", who, what));
  }
  std::string Who(int i) const {
    const ParameterInfo& info = model_.parameters.info(i);
    return fmt::format("{}: parameter '{}' ({})", info.source, info.path, FormName(info.location.form));
  }

  // The position of a location's node in t_, checked to lie inside the text.
  size_t At(int i) const { return At(model_.parameters.info(i).location, Who(i)); }
  size_t At(const ValueLocation& loc, const std::string& who) const {
    if (loc.pos < 0) FailAt(who, "its position in the text is unknown");
    const size_t p = base_ + static_cast<size_t>(loc.pos);
    if (p >= t_.size()) FailAt(who, fmt::format("its recorded position {} lies beyond the text ({} bytes)", p, t_.size()));
    return p;
  }

  // The position of a location's node with its properties (&anchor, !tag) skipped.
  size_t Content(int i) const { return Content(model_.parameters.info(i).location, Who(i)); }
  size_t Content(const ValueLocation& loc, const std::string& who) const {
    size_t p = At(loc, who);
    while (p < t_.size() && (t_[p] == '&' || t_[p] == '!')) {
      while (p < t_.size() && !IsSpace(t_[p])) ++p;
      while (p < t_.size() && IsSpace(t_[p])) ++p;
    }
    return p;
  }

  // The scalar token of parameter i, checked against the scalar the loader read there.
  Token ScalarToken(int i) const { return ScalarToken(model_.parameters.info(i).location, Who(i)); }
  Token ScalarToken(const ValueLocation& loc, const std::string& who) const {
    const size_t p = Content(loc, who);
    if (p >= t_.size()) FailAt(who, "no value after the node's anchor or tag");
    Token tok;
    const char c = t_[p];
    std::string decoded;  // what the raw content means, when it can be read without YAML rules
    if (c == '\'') {
      size_t q = p + 1;
      while (q < t_.size()) {
        if (t_[q] == '\'') {
          if (q + 1 < t_.size() && t_[q + 1] == '\'') {
            decoded.push_back('\'');
            q += 2;
            continue;
          }
          break;
        }
        decoded.push_back(t_[q]);
        ++q;
      }
      if (q >= t_.size()) FailAt(who, "unterminated single-quoted scalar");
      tok = Token{p, q + 1, p + 1, q, '\'', decoded.find_first_of("\r\n") == std::string::npos};
    } else if (c == '"') {
      size_t q = p + 1;
      bool escapes = false;
      while (q < t_.size() && t_[q] != '"') {
        if (t_[q] == '\\') {
          escapes = true;
          ++q;
        }
        ++q;
      }
      if (q >= t_.size()) FailAt(who, "unterminated double-quoted scalar");
      decoded = t_.substr(p + 1, q - p - 1);
      tok = Token{p, q + 1, p + 1, q, '"', !escapes && decoded.find_first_of("\r\n") == std::string::npos};
    } else if (c == '|' || c == '>') {
      size_t q = p;
      while (q < t_.size() && !IsBreak(t_[q])) ++q;  // the header (|-, >2, ...)
      while (q < t_.size() && IsSpace(t_[q])) ++q;
      size_t e = q;
      while (e < t_.size() && !IsBreak(t_[e])) ++e;
      while (e > q && IsBlank(t_[e - 1])) --e;
      tok = Token{p, e, q, e, '|', false};
    } else {
      // plain: ends at a line break or " #"; in a flow collection also at , ] }
      size_t q = p;
      while (q < t_.size()) {
        const char d = t_[q];
        if (IsBreak(d)) break;
        if (IsBlank(d) && q + 1 < t_.size() && t_[q + 1] == '#') break;
        if (loc.flow && (d == ',' || d == ']' || d == '}')) break;
        ++q;
      }
      while (q > p && IsBlank(t_[q - 1])) --q;
      decoded = t_.substr(p, q - p);
      tok = Token{p, q, p, q, 'p', true};
      // A plain scalar continued on the next lines reads as its lines joined by spaces.
      if (decoded != loc.scalar && loc.scalar.rfind(decoded + " ", 0) == 0) tok.exact = false;
    }
    if (tok.exact && decoded != loc.scalar) {
      FailAt(who, fmt::format("the text at line {}, column {} reads '{}', the model loaded '{}'", loc.line + 1, loc.column + 1,
                          decoded, loc.scalar));
    }
    return tok;
  }

  // The number at the start of [b, e) (after blanks): its span.
  bool NumberSpan(size_t b, size_t e, size_t& nb, size_t& ne, double& value) const {
    while (b < e && IsSpace(t_[b])) ++b;
    nb = b;
    if (b < e && t_[b] == '+') ++b;
    const auto r = std::from_chars(t_.data() + b, t_.data() + e, value);
    if (r.ec != std::errc()) return false;
    ne = static_cast<size_t>(r.ptr - t_.data());
    return true;
  }

  static bool LeadingNumber(const std::string& s, double& value) {
    size_t b = 0;
    while (b < s.size() && IsSpace(s[b])) ++b;
    if (b < s.size() && s[b] == '+') ++b;
    return std::from_chars(s.data() + b, s.data() + s.size(), value).ec == std::errc();
  }

  // The value of parameter i in the unit of its location, as text.
  std::string UserNumber(int i, double si) const {
    const ParameterInfo& info = model_.parameters.info(i);
    return RoundTripNumber(FromSi(si, info.location.unit, info.quantity));
  }

  // A scalar (with its own unit, or a bare number in the list's unit): replace its number.
  Edit ScalarEdit(int i, double si) const {
    const ValueLocation& loc = model_.parameters.info(i).location;
    const Token tok = ScalarToken(i);
    size_t nb = 0, ne = 0;
    double raw = 0, loaded = 0;
    if (!NumberSpan(tok.content_begin, tok.content_end, nb, ne, raw) || !LeadingNumber(loc.scalar, loaded) || raw != loaded) {
      Fail(i, fmt::format("no number '{}' at line {}, column {}", loc.scalar, loc.line + 1, loc.column + 1));
    }
    if (loc.form == Form::ValuesUnitMap && !UnitOf(loc.scalar).empty()) {
      Fail(i, fmt::format("the item '{}' carries its own unit inside a {{values, unit}} map", loc.scalar));
    }
    return Edit{nb, ne, UserNumber(i, si), i, ""};
  }

  // Item `loc.item` of a list written as one string "[a, b, c] unit": replace its number.
  Edit StringTableEdit(int i, double si) const {
    const ValueLocation& loc = model_.parameters.info(i).location;
    const Token tok = ScalarToken(i);
    if (!tok.exact) Fail(i, "the table string uses escapes or spans lines; write it as \"[...] unit\" on one line");
    size_t open = t_.find('[', tok.content_begin);
    if (open == std::string::npos || open >= tok.content_end) Fail(i, "no '[' in the table string");
    size_t b = open + 1;
    for (int k = 0;; ++k) {
      size_t e = b;
      while (e < tok.content_end && t_[e] != ',' && t_[e] != ']') ++e;
      if (e >= tok.content_end) Fail(i, fmt::format("the table string '{}' has no item {}", loc.scalar, loc.item));
      if (k == loc.item) {
        size_t nb = 0, ne = 0;
        double raw = 0;
        if (!NumberSpan(b, e, nb, ne, raw)) Fail(i, fmt::format("item {} of '{}' is not a number", k, loc.scalar));
        for (size_t r = ne; r < e; ++r) {
          if (!IsSpace(t_[r])) Fail(i, fmt::format("item {} of '{}' carries its own unit", k, loc.scalar));
        }
        return Edit{nb, ne, UserNumber(i, si), i, ""};
      }
      if (t_[e] == ']') Fail(i, fmt::format("the table string '{}' has no item {}", loc.scalar, loc.item));
      b = e + 1;
    }
  }

  // A default not in the file: insert `key: value unit` into the map at the location.
  Edit DefaultEdit(int i, double si) const {
    const ParameterInfo& info = model_.parameters.info(i);
    const std::string unit = SiUnit(info.quantity);
    return MapInsertEdit(i, fmt::format("{}: {}{}{}", info.location.key, RoundTripNumber(si), unit.empty() ? "" : " ", unit));
  }

  // A value of a variant's base: `"path": value unit` (the base's unit) into the variant's
  // `set:` map, or, without one, appended under a new `set:` at the end (Edit::new_set).
  Edit InheritedEdit(int i, double si) const {
    const ParameterInfo& info = model_.parameters.info(i);
    const std::string& unit = info.user_unit;
    const std::string entry = fmt::format("{}: {}{}{}", PathKey(info.path), RoundTripNumber(FromSi(si, unit, info.quantity)),
                                          unit.empty() ? "" : " ", unit);
    if (info.location.pos < 0) {
      Edit e{t_.size(), t_.size(), "  " + entry + eol_, i, ""};
      e.new_set = true;
      return e;
    }
    return MapInsertEdit(i, entry);
  }

  // A variant written elsewhere (`written_to`): its `base:` as a path from there, quoted.
  std::optional<Edit> BaseEdit(const std::string& written_to) const {
    const Network& net = *model_.network;
    if (net.base_written.empty() || written_to.empty()) return std::nullopt;
    namespace fs = std::filesystem;
    const fs::path from = fs::absolute(fs::path(written_to)).lexically_normal().parent_path();
    // an absolute base stays absolute: the file can move and still find it
    if (fs::path(net.base_written).is_absolute()) return std::nullopt;
    const fs::path to = fs::absolute(fs::path(net.base_resolved)).lexically_normal();
    const std::string rel = to.lexically_proximate(from).generic_string();
    if (rel == net.base_written) return std::nullopt;
    const Token tok = ScalarToken(net.base_location, fmt::format("{}: base", source_));
    return Edit{tok.begin, tok.end, Quoted(rel), -1, ""};
  }

  // Inserts `entry` into the map at parameter i's location (a Default's or an Inherited's).
  Edit MapInsertEdit(int i, const std::string& entry) const {
    const ParameterInfo& info = model_.parameters.info(i);
    const ValueLocation& loc = info.location;
    const size_t p = loc.flow ? Content(i) : At(i);
    if (loc.flow) {
      if (p >= t_.size() || t_[p] != '{') Fail(i, fmt::format("expected the flow map holding '{}' at line {}, column {}", loc.key, loc.line + 1, loc.column + 1));
      // Find the closing brace (quotes, comments and nested collections skipped) and the last
      // character of the map's content before it.
      size_t last = p;
      int depth = 0;
      for (size_t q = p; q < t_.size(); ++q) {
        const char c = t_[q];
        // a quote opens a quoted scalar only where a token starts (not the one in "it's")
        const char prev = q > p ? t_[q - 1] : ' ';
        if ((c == '\'' || c == '"') && (IsSpace(prev) || prev == '{' || prev == '[' || prev == ',' || prev == ':')) {
          size_t e = q + 1;
          while (e < t_.size()) {
            if (c == '"' && t_[e] == '\\') {
              e += 2;
              continue;
            }
            if (t_[e] == c) {
              if (c == '\'' && e + 1 < t_.size() && t_[e + 1] == '\'') {
                e += 2;
                continue;
              }
              break;
            }
            ++e;
          }
          if (e >= t_.size()) break;
          q = last = e;
          continue;
        }
        if (c == '#' && q > 0 && IsSpace(t_[q - 1])) {
          while (q < t_.size() && !IsBreak(t_[q])) ++q;
          continue;
        }
        if (c == '{' || c == '[') ++depth;
        if (c == '}' || c == ']') {
          if (--depth == 0) {
            const char l = t_[last];
            const std::string ins = l == '{' ? entry : l == ',' ? " " + entry : ", " + entry;
            return Edit{last + 1, last + 1, ins, i, entry};
          }
        }
        if (!IsSpace(c)) last = q;
      }
      Fail(i, fmt::format("the flow map holding '{}' has no closing brace", loc.key));
    }
    // Block map: a line before its first key, at the same indentation. Only spaces and the
    // indicators '- ' / '? ' may precede that key on its line.
    size_t ls = p;
    while (ls > base_ && !IsBreak(t_[ls - 1])) --ls;
    for (size_t q = ls; q < p; ++q) {
      const char c = t_[q];
      if (!(c == ' ' || ((c == '-' || c == '?') && q + 1 < p && t_[q + 1] == ' '))) {
        Fail(i, fmt::format("'{}' is not in the file and cannot be inserted safely (the map at line {} does not start its "
                            "line); write it into the model file",
                            loc.key, loc.line + 1));
      }
    }
    return Edit{p, p, entry + eol_ + std::string(p - ls, ' '), i, ""};
  }

  Edit EditFor(int i, double si) const {
    const ParameterInfo& info = model_.parameters.info(i);
    switch (info.location.form) {
      case Form::Derived:
        Fail(i, "it is computed by its element from other values and has no place in the model file");
      case Form::Default:
        return DefaultEdit(i, si);
      case Form::Inherited:
        return InheritedEdit(i, si);
      case Form::Scalar:
      case Form::ListItem:
      case Form::ValuesUnitMap:
        return ScalarEdit(i, si);
      case Form::StringTable:
        return StringTableEdit(i, si);
    }
    Fail(i, "unknown location form");
  }

 private:
  const std::string& t_;
  std::string source_;
  const Model& model_;
  size_t base_ = 0;
  std::string eol_;
};

bool Same(double a, double b, double rel) { return a == b || std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

}  // namespace

std::string RoundTripNumber(double v) { return fmt::format("{}", v); }

namespace {

// `text` with its top-level `key:` line (one line) replaced by `line`, or `line` appended.
std::string WithTopLevelLine(const std::string& text, const std::string& key, const std::string& line,
                             const std::string& source_name) {
  const std::string eol = text.find("\r\n") != std::string::npos ? "\r\n" : "\n";
  size_t at = std::string::npos;
  for (size_t b = 0; b < text.size();) {
    if (text.compare(b, key.size() + 1, key + ":") == 0) {
      at = b;
      break;
    }
    const size_t e = text.find('\n', b);
    if (e == std::string::npos) break;
    b = e + 1;
  }
  if (at == std::string::npos) return text + (text.empty() || IsBreak(text.back()) ? "" : eol) + line + eol;
  size_t end = at;
  while (end < text.size() && !IsBreak(text[end])) ++end;
  const std::string rest = text.substr(at + key.size() + 1, end - at - key.size() - 1);
  const auto first = rest.find_first_not_of(" \t");
  // the value goes on: the next non-blank line is indented or an item (a block list, a plain
  // scalar continued), or the value opens a block scalar or a flow list it does not close
  size_t next = end;
  while (next < text.size() && IsBreak(text[next])) ++next;
  const bool continued = next < text.size() && (text[next] == ' ' || text[next] == '\t' || text[next] == '-');
  const bool opens = first != std::string::npos &&
                     (rest[first] == '|' || rest[first] == '>' || (rest[first] == '[' && rest.find(']') == std::string::npos));
  if (continued || opens) {
    throw std::runtime_error(fmt::format("{}: cannot write this variant out in full: the base's `{}:` spans lines (write it "
                                         "on one line)",
                                         source_name, key));
  }
  return text.substr(0, at) + line + text.substr(end);
}

}  // namespace

std::string FlattenModelText(const std::string& text, const std::string& source_name) {
  const Model v = LoadModelFromString(text, source_name);
  const Network& net = *v.network;
  if (net.base_written.empty()) return text;
  std::ifstream in(net.base_resolved, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read the base model {}", source_name, net.base_resolved));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string full = FlattenModelText(ss.str(), net.base_resolved);
  std::vector<std::string> pins;
  for (const auto& p : net.pinned) pins.push_back(Quoted(p));
  if (!pins.empty()) full = WithTopLevelLine(full, "pinned", fmt::format("pinned: [{}]", fmt::join(pins, ", ")), source_name);
  full = WithTopLevelLine(full, "model", "model: " + Quoted(net.name), source_name);
  full = WithTopLevelLine(full, "description", "description: " + Quoted(net.description), source_name);
  return WriteParameterValues(full, source_name, v.parameters.values(),
                              fmt::format("Variant {} written out in full (base {})", source_name, net.base_resolved));
}

std::string WriteParameterValues(const std::string& text, const std::string& source_name,
                                 const std::vector<double>& values_si, const std::string& header,
                                 const std::string& written_to) {
  const Model model = LoadModelFromString(text, source_name);
  const ParameterSet& ps = model.parameters;
  if (values_si.size() != static_cast<size_t>(ps.size())) {
    throw std::runtime_error(fmt::format("{}: {} parameter values given for a model with {} parameters", source_name,
                                         values_si.size(), ps.size()));
  }
  const Writer w(text, source_name, model);
  std::vector<Edit> edits;
  for (int i = 0; i < ps.size(); ++i) {
    const double v = values_si[static_cast<size_t>(i)];
    if (v == ps[i]) continue;  // unchanged: the text keeps its own spelling
    if (!std::isfinite(v)) w.Fail(i, fmt::format("the value {} is not finite", v));
    edits.push_back(w.EditFor(i, v));
  }
  if (auto e = w.BaseEdit(written_to)) edits.push_back(*e);
  // Apply from the end; one scalar written twice (a YAML alias) must receive one value.
  std::stable_sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) { return a.begin < b.begin; });
  std::vector<Edit> merged;
  for (const Edit& e : edits) {
    if (!merged.empty()) {
      Edit& m = merged.back();
      if (e.begin == m.begin && e.end == m.end && e.begin != e.end) {
        if (e.text != m.text) {
          throw std::runtime_error(fmt::format("{}: parameters '{}' and '{}' share one value in the text (an alias) but "
                                               "were fitted to different values ({} and {})",
                                               source_name, ps.info(m.param).path, ps.info(e.param).path, m.text, e.text));
        }
        continue;
      }
      if (e.begin == m.begin && e.end == m.end) {  // two insertions into the same map
        m.text += e.flow_entry.empty() ? e.text : ", " + e.flow_entry;
        continue;
      }
      if (e.begin < m.end) {
        throw std::runtime_error(fmt::format("{}: the values of parameters '{}' and '{}' overlap in the text", source_name,
                                             ps.info(m.param).path, ps.info(e.param).path));
      }
    }
    merged.push_back(e);
  }
  if (!merged.empty() && merged.back().new_set) {
    const bool ends_line = !text.empty() && IsBreak(text.back());
    merged.back().text = (ends_line ? "" : w.eol()) + "set:" + w.eol() + merged.back().text;
  }
  std::string out = text;
  for (auto it = merged.rbegin(); it != merged.rend(); ++it) out.replace(it->begin, it->end - it->begin, it->text);
  if (!header.empty()) {
    std::string head;
    size_t b = 0;
    while (b <= header.size()) {
      size_t e = header.find('\n', b);
      if (e == std::string::npos) e = header.size();
      std::string line = header.substr(b, e - b);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      head += (line.rfind('#', 0) == 0 ? line : "# " + line) + w.eol();
      b = e + 1;
    }
    out.insert(w.base(), head);
  }
  // The written text must load and give back every value.
  Model back;
  try {
    back = LoadModelFromString(out, written_to.empty() ? source_name : written_to);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: the written model does not load: {}", source_name, e.what()));
  }
  if (back.parameters.size() != ps.size()) {
    throw std::runtime_error(fmt::format("{}: the written model has {} parameters instead of {}", source_name,
                                         back.parameters.size(), ps.size()));
  }
  for (int i = 0; i < ps.size(); ++i) {
    const ParameterInfo& info = ps.info(i);
    if (back.parameters.info(i).path != info.path) {
      throw std::runtime_error(fmt::format("{}: the written model's parameter {} is '{}' instead of '{}'", source_name, i,
                                           back.parameters.info(i).path, info.path));
    }
    if (info.location.form == Form::Derived) continue;
    const double want = values_si[static_cast<size_t>(i)], got = back.parameters[i];
    if (!Same(want, got, 1e-12)) {
      throw std::runtime_error(fmt::format("{}:{}: parameter '{}' reads back as {} instead of {} from the written model",
                                           source_name, info.location.line + 1, info.path, got, want));
    }
  }
  return out;
}

}  // namespace ttfit::models
