#include "common/yaml_text.hpp"

#include <string>

namespace ttfit {

std::optional<YamlTextProblem> PrepareYamlText(std::string& text) {
  // Line ends: CRLF -> " \n", a lone CR -> LF. The length stays, so every byte offset that
  // yaml-cpp reports (the fitted-model writer splices values at them) is one of the original
  // file; the space before the line end is white space YAML ignores.
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r') {
      const bool crlf = i + 1 < text.size() && text[i + 1] == '\n';
      text[i] = crlf ? ' ' : '\n';
    }
  }
  int line = 1, depth = 0;
  char quote = 0;
  bool comment = false, line_start = true;
  int dashes = 0;  // "- - - x" nests one block sequence per dash at the start of a line
  const auto too_deep = [&line] {
    return YamlTextProblem{line, "nesting deeper than " + std::to_string(kMaxYamlNesting) + " levels"};
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\0') return YamlTextProblem{line, "NUL byte in the file (a YAML file is text)"};
    if ((static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t') || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      const auto u = static_cast<unsigned char>(c);
      return YamlTextProblem{line, std::string("control character \\x") + hex[u >> 4] + hex[u & 15] +
                                       " in the file (write it as an escape in a double-quoted string)"};
    }
    if (c == '\n') {
      ++line;
      comment = false;
      line_start = true;
      dashes = 0;
      continue;
    }
    if (comment) continue;
    if (quote) {
      // an escaped character is skipped unless it is a line end (still counted) or a control
      // character (still refused by the check above on the next pass)
      const bool escapes_next = quote == '"' && c == '\\' && i + 1 < text.size() && text[i + 1] != '\n' &&
                                !(static_cast<unsigned char>(text[i + 1]) < 0x20 && text[i + 1] != '\t');
      if (escapes_next) {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
      continue;
    }
    if (line_start) {
      if (c == ' ' || c == '\t') continue;
      if (c == '-' && (i + 1 == text.size() || text[i + 1] == ' ' || text[i + 1] == '\n')) {
        if (++dashes > kMaxYamlNesting) return too_deep();
        continue;
      }
      line_start = false;
    }
    switch (c) {
      case '#':
        if (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t') comment = true;
        break;
      case '"':
      case '\'':
        if (i == 0 || text[i - 1] == ' ' || text[i - 1] == '[' || text[i - 1] == '{' || text[i - 1] == ',' ||
            text[i - 1] == ':' || text[i - 1] == '\t')
          quote = c;
        break;
      case '[':
      case '{':
        if (++depth > kMaxYamlNesting) return too_deep();
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      default: break;
    }
  }
  return std::nullopt;
}

std::string EscapeControl(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const unsigned char c : text) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  return out;
}

}  // namespace ttfit
