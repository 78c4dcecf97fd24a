// Percent-encoding (RFC 3986 style "%41") of text that must sit in a field which cannot hold some
// characters as they are (a UFF58 ID line's key=value pairs, an SVG data URL). Layer-neutral.
#pragma once

#include <cctype>
#include <string>

namespace ttfit {

// `text` with each "%XY" (two hex digits) replaced by its byte; any other '%' stays.
inline std::string PercentDecode(const std::string& text) {
  std::string o;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size() && std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      o += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      o += text[i];
    }
  }
  return o;
}

}  // namespace ttfit
