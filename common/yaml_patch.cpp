#include "common/yaml_patch.hpp"

#include "common/yaml_text.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <stdexcept>

namespace ttfit::yaml_patch {
namespace {

std::string PathText(const KeyPath& path) {
  std::string s;
  for (const auto& p : path) s += (s.empty() ? "" : ".") + p;
  return s.empty() ? "(root)" : s;
}

// The parsed text: yaml-cpp's positions are counted after a byte-order mark, which it skips.
struct Parsed {
  std::string text;  // CRLF normalised without changing the length (PrepareYamlText)
  long base = 0;     // bytes of the byte-order mark
  YAML::Node root;
};

Parsed Parse(const std::string& text, const std::string& source) {
  Parsed p;
  p.text = text;
  if (auto problem = PrepareYamlText(p.text)) {
    throw std::invalid_argument(fmt::format("{}:{}: {}", source, problem->line, problem->message));
  }
  if (p.text.rfind("\xEF\xBB\xBF", 0) == 0) p.base = 3;
  try {
    p.root = YAML::Load(p.text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(fmt::format("{}: not YAML: {}", source, e.what()));
  }
  return p;
}

// One step of a walk down a key path: the node, where it starts, whether it sits in (or is) a
// flow collection, and where the next key or item after it starts (-1: none at its level).
struct Step {
  YAML::Node node;
  long pos = 0;
  bool in_flow = false;
  long next = -1;
};

long MarkPos(const Parsed& p, const YAML::Node& n) { return p.base + static_cast<long>(n.Mark().pos); }

bool IsFlowCollection(const Parsed& p, long pos) {
  return pos >= 0 && pos < static_cast<long>(p.text.size()) && (p.text[pos] == '{' || p.text[pos] == '[');
}

// Walks `path`; the result's first entry is the root. Empty when a key is missing.
std::vector<Step> Walk(const Parsed& p, const KeyPath& path) {
  std::vector<Step> steps;
  steps.push_back({p.root, MarkPos(p, p.root), IsFlowCollection(p, MarkPos(p, p.root)), -1});
  for (const auto& key : path) {
    const Step& parent = steps.back();
    Step s;
    bool found = false;
    if (parent.node.IsMap()) {
      for (auto it = parent.node.begin(); it != parent.node.end(); ++it) {
        if (found) {
          s.next = MarkPos(p, it->first);
          break;
        }
        if (it->first.IsScalar() && it->first.Scalar() == key) {
          s.node = it->second;
          found = true;
        }
      }
    } else if (parent.node.IsSequence()) {
      std::size_t idx = 0;
      try {
        idx = std::stoul(key);
      } catch (const std::exception&) {
        return {};
      }
      if (idx < parent.node.size()) {
        s.node = parent.node[idx];
        found = true;
        if (idx + 1 < parent.node.size()) s.next = MarkPos(p, parent.node[idx + 1]);
      }
    }
    if (!found) return {};
    s.pos = MarkPos(p, s.node);
    s.in_flow = parent.in_flow || IsFlowCollection(p, s.pos);
    steps.push_back(s);
  }
  return steps;
}

long LineStart(const std::string& t, long pos) {
  while (pos > 0 && t[pos - 1] != '\n') --pos;
  return pos;
}

// The end of a flow collection starting at `pos` (one past its closing bracket).
long FlowEnd(const std::string& t, long pos, const std::string& where) {
  int depth = 0;
  for (long i = pos; i < static_cast<long>(t.size()); ++i) {
    const char c = t[i];
    if (c == '"') {
      for (++i; i < static_cast<long>(t.size()) && t[i] != '"'; ++i) {
        if (t[i] == '\\') ++i;
      }
    } else if (c == '\'') {
      for (++i; i < static_cast<long>(t.size()); ++i) {
        if (t[i] == '\'') {
          if (i + 1 < static_cast<long>(t.size()) && t[i + 1] == '\'') {
            ++i;
          } else {
            break;
          }
        }
      }
    } else if (c == '#' && i > 0 && (t[i - 1] == ' ' || t[i - 1] == '\n')) {
      while (i < static_cast<long>(t.size()) && t[i] != '\n') ++i;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth == 0) return i + 1;
    }
  }
  throw std::runtime_error(where + ": unterminated flow collection");
}

// Where a block value that ends before the next key or item of some ancestor ends: that line's
// start, less the blank and comment-only lines just above it (they belong to what follows).
long BlockEnd(const Parsed& p, const std::vector<Step>& steps) {
  long next = -1;
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
    if (it->next >= 0) {
      next = it->next;
      break;
    }
  }
  const std::string& t = p.text;
  long end = next < 0 ? static_cast<long>(t.size()) : LineStart(t, next);
  while (end > 0) {
    const long ls = LineStart(t, end - 1);
    const std::string line = t.substr(ls, end - ls);
    const auto first = line.find_first_not_of(" \t\n");
    if (first == std::string::npos || line[first] == '#') {
      end = ls;
    } else {
      break;
    }
  }
  return end;
}

// [begin, end) of the value of the last step.
std::pair<long, long> ValueSpan(const Parsed& p, const std::vector<Step>& steps, const std::string& where) {
  const Step& s = steps.back();
  const std::string& t = p.text;
  const long pos = s.pos;
  if (pos < 0 || pos > static_cast<long>(t.size())) throw std::runtime_error(where + ": cannot locate the value");
  const char c = pos < static_cast<long>(t.size()) ? t[pos] : '\n';
  if (c == '&' || c == '*' || c == '!') throw std::runtime_error(where + ": an anchor, alias or tag cannot be edited");
  if (s.node.IsNull()) throw std::runtime_error(where + ": the value is empty");
  if (c == '{' || c == '[') return {pos, FlowEnd(t, pos, where)};
  if (s.node.IsMap() || s.node.IsSequence() || c == '|' || c == '>') return {pos, BlockEnd(p, steps)};
  long end = pos;
  if (c == '"') {
    for (end = pos + 1; end < static_cast<long>(t.size()) && t[end] != '"'; ++end) {
      if (t[end] == '\\') ++end;
    }
    return {pos, std::min<long>(end + 1, static_cast<long>(t.size()))};
  }
  if (c == '\'') {
    for (end = pos + 1; end < static_cast<long>(t.size()); ++end) {
      if (t[end] == '\'') {
        if (end + 1 < static_cast<long>(t.size()) && t[end + 1] == '\'') {
          ++end;
        } else {
          break;
        }
      }
    }
    return {pos, std::min<long>(end + 1, static_cast<long>(t.size()))};
  }
  // plain scalar: to the end of its line or a comment; in a flow collection also to , ] }
  const bool in_flow = steps.size() >= 2 && steps[steps.size() - 2].in_flow;
  while (end < static_cast<long>(t.size())) {
    const char d = t[end];
    if (d == '\n' || (d == '#' && end > pos && t[end - 1] == ' ')) break;
    if (in_flow && (d == ',' || d == ']' || d == '}')) break;
    ++end;
  }
  while (end > pos && (t[end - 1] == ' ' || t[end - 1] == '\t')) --end;
  return {pos, end};
}

std::vector<Step> WalkOrThrow(const Parsed& p, const KeyPath& path, const std::string& source) {
  auto steps = Walk(p, path);
  if (steps.empty()) throw std::runtime_error(fmt::format("{}: {}: no such key", source, PathText(path)));
  return steps;
}

// The file's own line end for new lines.
std::string Eol(const std::string& text) { return text.find("\r\n") != std::string::npos ? "\r\n" : "\n"; }

std::string Splice(const std::string& text, long begin, long end, const std::string& with) {
  std::string out = text;
  out.replace(static_cast<size_t>(begin), static_cast<size_t>(end - begin), with);
  return out;
}

}  // namespace

bool Has(const std::string& text, const KeyPath& path) {
  try {
    const Parsed p = Parse(text, "");
    return !Walk(p, path).empty();
  } catch (const std::exception&) {
    return false;
  }
}

std::string ReplaceValue(const std::string& text, const std::string& source, const KeyPath& path,
                         const std::string& value) {
  const Parsed p = Parse(text, source);
  const auto steps = WalkOrThrow(p, path, source);
  const auto [begin, end] = ValueSpan(p, steps, fmt::format("{}: {}", source, PathText(path)));
  std::string with = value;
  // a block value ended at a line start: keep the line break
  if (end > 0 && end <= static_cast<long>(p.text.size()) && p.text[end - 1] == '\n') with += Eol(text);
  return Splice(text, begin, end, with);
}

std::string InsertMapEntry(const std::string& text, const std::string& source, const KeyPath& map_path,
                           const std::string& key, const std::string& value, const std::string& comment) {
  const Parsed p = Parse(text, source);
  const auto steps = WalkOrThrow(p, map_path, source);
  const Step& m = steps.back();
  const std::string where = fmt::format("{}: {}", source, PathText(map_path));
  if (!m.node.IsMap()) throw std::runtime_error(where + ": not a map");
  if (m.node[key]) throw std::runtime_error(fmt::format("{}: already has the key '{}'", where, key));
  if (IsFlowCollection(p, m.pos)) {
    const std::string entry = key + ": " + value + (m.node.size() > 0 ? ", " : "");
    return Splice(text, m.pos + 1, m.pos + 1, entry);
  }
  if (m.node.size() == 0) throw std::runtime_error(where + ": an empty block map cannot be edited");
  const YAML::Node first_key = m.node.begin()->first;
  const long pos = MarkPos(p, first_key);
  const int column = static_cast<int>(first_key.Mark().column);
  std::string entry = key + ": " + value;
  if (!comment.empty()) entry += "  # " + comment;
  entry += Eol(text);
  entry.append(static_cast<size_t>(std::max(column, 0)), ' ');
  return Splice(text, pos, pos, entry);
}

std::string AppendSequenceItem(const std::string& text, const std::string& source, const KeyPath& seq_path,
                               const std::string& item, const std::string& comment) {
  const Parsed p = Parse(text, source);
  auto steps = Walk(p, seq_path);
  const std::string where = fmt::format("{}: {}", source, PathText(seq_path));
  const std::string note = comment.empty() ? "" : "  # " + comment;
  if (steps.empty() || steps.back().node.IsNull()) {
    if (seq_path.size() != 1) throw std::runtime_error(where + ": no such key");
    std::string out = text;
    if (!steps.empty()) out = RemoveMapEntry(out, source, {}, seq_path[0]);
    const std::string eol = Eol(text);
    if (!out.empty() && out.back() != '\n') out += eol;
    return out + seq_path[0] + ":" + eol + "  - " + item + note + eol;
  }
  const Step& s = steps.back();
  if (!s.node.IsSequence()) throw std::runtime_error(where + ": not a list");
  if (IsFlowCollection(p, s.pos)) {
    const long close = FlowEnd(p.text, s.pos, where) - 1;
    return Splice(text, close, close, (s.node.size() > 0 ? ", " : "") + item);
  }
  // block: a new "- item" line after the last item, at the dash's column
  const std::size_t n = s.node.size();
  const long last_pos = MarkPos(p, s.node[n - 1]);
  const long ls = LineStart(p.text, last_pos);
  const auto dash = p.text.find('-', static_cast<size_t>(ls));
  if (dash == std::string::npos || static_cast<long>(dash) >= last_pos) {
    throw std::runtime_error(where + ": cannot find the list's '-'");
  }
  steps.push_back({s.node[n - 1], last_pos, false, -1});
  long end = last_pos;
  {
    const auto span = ValueSpan(p, steps, where);
    end = span.second;
    // a flow or scalar item ends inside its line: the new item goes after that line
    while (end < static_cast<long>(p.text.size()) && p.text[end - 1] != '\n') ++end;
  }
  std::string line = std::string(dash - static_cast<size_t>(ls), ' ') + "- " + item + note + Eol(text);
  if (end > 0 && text[static_cast<size_t>(end - 1)] != '\n') line = Eol(text) + line;
  return Splice(text, end, end, line);
}

std::string RemoveSequenceItem(const std::string& text, const std::string& source, const KeyPath& seq_path,
                               std::size_t index) {
  const Parsed p = Parse(text, source);
  const auto steps = WalkOrThrow(p, seq_path, source);
  const Step& s = steps.back();
  const std::string where = fmt::format("{}: {}", source, PathText(seq_path));
  if (!s.node.IsSequence() || index >= s.node.size()) {
    throw std::runtime_error(fmt::format("{}: has no item {}", where, index));
  }
  KeyPath item_path = seq_path;
  item_path.push_back(std::to_string(index));
  const auto item_steps = WalkOrThrow(p, item_path, source);
  const auto [begin, end] = ValueSpan(p, item_steps, where);
  const std::string& t = p.text;
  if (IsFlowCollection(p, s.pos)) {
    long b = begin, e = end;
    long k = e;
    while (k < static_cast<long>(t.size()) && (t[k] == ' ' || t[k] == '\n')) ++k;
    if (k < static_cast<long>(t.size()) && t[k] == ',') {
      e = k + 1;
      while (e < static_cast<long>(t.size()) && t[e] == ' ') ++e;
    } else {
      long j = b;
      while (j > 0 && (t[j - 1] == ' ' || t[j - 1] == '\n')) --j;
      if (j > 0 && t[j - 1] == ',') b = j - 1;
    }
    return Splice(text, b, e, "");
  }
  // block: from the line of its dash to the end of its last line
  const long ls = LineStart(t, begin);
  const auto dash = t.find('-', static_cast<size_t>(ls));
  if (dash == std::string::npos || static_cast<long>(dash) >= begin ||
      t.find_first_not_of(' ', static_cast<size_t>(ls)) != dash) {
    throw std::runtime_error(fmt::format("{}: item {} shares its line with another node", where, index));
  }
  long e = end;
  while (e < static_cast<long>(t.size()) && (e == 0 || t[e - 1] != '\n')) ++e;
  return Splice(text, ls, e, "");
}

std::string RemoveMapEntry(const std::string& text, const std::string& source, const KeyPath& map_path,
                           const std::string& key) {
  const Parsed p = Parse(text, source);
  const auto steps = WalkOrThrow(p, map_path, source);
  const Step& m = steps.back();
  const std::string where = fmt::format("{}: {}", source, PathText(map_path));
  if (!m.node.IsMap() || !m.node[key]) throw std::runtime_error(fmt::format("{}: has no key '{}'", where, key));
  KeyPath full = map_path;
  full.push_back(key);
  auto value_steps = WalkOrThrow(p, full, source);
  long key_pos = -1;
  for (auto it = m.node.begin(); it != m.node.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) key_pos = MarkPos(p, it->first);
  }
  const std::string& t = p.text;
  if (IsFlowCollection(p, m.pos)) {
    long end = value_steps.back().node.IsNull() ? key_pos + static_cast<long>(key.size()) + 1
                                                : ValueSpan(p, value_steps, where).second;
    long begin = key_pos;
    // take the comma after the entry, else the one before it
    long k = end;
    while (k < static_cast<long>(t.size()) && (t[k] == ' ' || t[k] == '\n')) ++k;
    if (k < static_cast<long>(t.size()) && t[k] == ',') {
      end = k + 1;
      while (end < static_cast<long>(t.size()) && t[end] == ' ') ++end;
    } else {
      long b = begin;
      while (b > 0 && (t[b - 1] == ' ' || t[b - 1] == '\n')) --b;
      if (b > 0 && t[b - 1] == ',') begin = b - 1;
    }
    return Splice(text, begin, end, "");
  }
  // block: the key's whole lines up to the next key of this map or an ancestor's
  const long begin = LineStart(t, key_pos);
  if (t.find_first_not_of(' ', static_cast<size_t>(begin)) != static_cast<size_t>(key_pos)) {
    throw std::runtime_error(fmt::format("{}: the key '{}' shares its line with another node", where, key));
  }
  long end = BlockEnd(p, value_steps);
  if (end < key_pos) end = key_pos;
  while (end < static_cast<long>(t.size()) && t[end - 1] != '\n') ++end;
  return Splice(text, begin, end, "");
}

}  // namespace ttfit::yaml_patch
