// Values of the estimation layer's setup files (CALIB, TUNE): plain numbers, booleans, paths
// relative to the file, and enum options by their spellings. Each failure is one line through
// ConfigNode::Fail ("file:line: key: ..."). Header-only, shared by the parsers.
#pragma once

#include "models/config_node.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

namespace ttfit::estimation {

// A path written in a setup file, resolved against the file's folder (absolute ones as they are).
inline std::string ResolvePath(const std::string& base_dir, const std::string& p) {
  std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// A plain finite decimal number (no hex, nan, inf or overflow; blanks around it allowed), or nullopt.
inline std::optional<double> Decimal(const std::string& text) {
  const auto b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
  const std::string t = b == std::string::npos ? std::string() : text.substr(b, e - b + 1);
  double v = 0;
  const char* first = t.data() + (!t.empty() && t[0] == '+' ? 1 : 0);
  const auto r = std::from_chars(first, t.data() + t.size(), v, std::chars_format::general);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

inline double ParseNumber(const models::ConfigNode& n) {
  const auto v = Decimal(n.Scalar());
  if (!v) n.Fail(fmt::format("expected a finite decimal number (got '{}')", n.Scalar()));
  return *v;
}

inline bool ParseBool(const models::ConfigNode& n) {
  const std::string s = n.Scalar();
  if (s == "true" || s == "yes") return true;
  if (s == "false" || s == "no") return false;
  n.Fail(fmt::format("expected true or false (got '{}')", s));
}

// An enum option's spellings: parsed once, written back (fit.json, tune.json, progress lines).
template <class E>
struct Spelling {
  const char* text;
  E value;
};

template <class E, size_t N>
std::optional<E> FromText(const Spelling<E> (&table)[N], const std::string& s) {
  for (const auto& e : table) {
    if (s == e.text) return e.value;
  }
  return std::nullopt;
}

template <class E, size_t N>
const char* TextOf(const Spelling<E> (&table)[N], E v) {
  for (const auto& e : table) {
    if (e.value == v) return e.text;
  }
  return "";
}

}  // namespace ttfit::estimation
