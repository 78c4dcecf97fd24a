// Layer-neutral checks of YAML text before it reaches yaml-cpp: line ends and nesting depth.
#pragma once

#include <optional>
#include <string>

namespace ttfit {

// Deepest nesting of flow collections ([ and {) and block sequences a YAML file may use.
inline constexpr int kMaxYamlNesting = 200;

struct YamlTextProblem {
  int line;             // 1-based
  std::string message;  // one line, e.g. "nesting deeper than 200 levels"
};

// Normalises line ends in place without changing the text's length (CRLF -> space + LF, a lone
// CR -> LF), so no CR reaches a value or a message and byte offsets stay those of the file,
// and checks the text: no NUL bytes or other control characters (tab excepted), nesting of flow collections and "- - -" sequences at most
// kMaxYamlNesting deep. Returns the first problem, if any. Quoted text and comments are skipped.
std::optional<YamlTextProblem> PrepareYamlText(std::string& text);

// `text` with its control characters written as escapes (\n, \r, \t, \xNN), so a message that
// quotes user input stays one line and a NUL cannot cut it short.
std::string EscapeControl(const std::string& text);

}  // namespace ttfit
