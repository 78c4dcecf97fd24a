#include "estimation/data/validate.hpp"

#include "common/yaml_text.hpp"
#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

namespace ttfit::data::detail {

std::string Locator::Point(std::size_t, const MeasuredPoint& point) const {
  return "/points/" + point.id;
}
std::string Locator::Attr(std::size_t p, const MeasuredPoint& point, std::string_view name) const {
  return fmt::format("{} attribute {}", Point(p, point), name);
}
std::string Locator::Field(std::size_t p, const MeasuredPoint& point, std::string_view name) const {
  return fmt::format("{}/{}", Point(p, point), name);
}
std::string Locator::Element(std::size_t p, const MeasuredPoint& point, std::string_view name,
                             std::size_t i) const {
  return fmt::format("{}/{}[{}]", Point(p, point), name, i);
}

void Fail(const std::string& source, const std::string& where, const std::string& what) {
  throw DataError(EscapeControl(fmt::format("{}: {}: {}", source, where, what)));
}

std::string Num(double v) { return fmt::format("{}", v); }

namespace {
constexpr const char* kRecordRule = "must be a whole number >= 1 (a 1-based record number)";
}

int RecordNumber(const std::string& source, const std::string& where, double v) {
  if (!(v >= 1) || !std::isfinite(v) || std::floor(v) != v) {
    Fail(source, where, fmt::format("value {} {}", Num(v), kRecordRule));
  }
  if (v > static_cast<double>(std::numeric_limits<int>::max())) {
    Fail(source, where, fmt::format("value {} is too large for a record number (at most {})", Num(v),
                                    std::numeric_limits<int>::max()));
  }
  return static_cast<int>(v);
}

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return ext;
}

namespace {

bool HasControlChar(const std::string& s) {
  return std::any_of(s.begin(), s.end(), [](unsigned char ch) { return ch < 0x20 || ch == 0x7f; });
}

void CheckName(const std::string& source, const std::string& where, const std::string& what,
               const std::string& name) {
  if (name.empty()) Fail(source, where, what + " must not be empty");
  if (name.find('/') != std::string::npos) {
    Fail(source, where, fmt::format("{} \"{}\" must not contain '/'", what, name));
  }
  if (name == "." || name == "..") Fail(source, where, fmt::format("{} must not be \"{}\"", what, name));
  if (HasControlChar(name)) Fail(source, where, what + " must not contain control characters");
}

void CheckText(const std::string& source, const std::string& where, const std::string& value) {
  if (HasControlChar(value)) {
    Fail(source, where, "text must not contain control characters (newline, tab, ...)");
  }
}

void CheckFiniteAttr(const std::string& source, const std::string& where, double v) {
  if (!std::isfinite(v)) Fail(source, where, fmt::format("value {} must be finite", Num(v)));
}

enum class Rule { Any, Positive, NonNegative, Unit };

void CheckArray(const std::string& source, const Locator& loc, std::size_t p,
                const MeasuredPoint& point, std::string_view name, const std::vector<double>& v,
                std::size_t n, bool optional, Rule rule) {
  if (optional && v.empty()) return;
  if (v.size() != n) {
    Fail(source, loc.Field(p, point, name),
         fmt::format("has {} values but frequency_Hz has {} (unequal lengths)", v.size(), n));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x = v[i];
    if (!std::isfinite(x)) {
      Fail(source, loc.Element(p, point, name, i), fmt::format("value {} must be finite", Num(x)));
    }
    switch (rule) {
      case Rule::Positive:
        if (!(x > 0)) {
          Fail(source, loc.Element(p, point, name, i), fmt::format("value {} must be > 0", Num(x)));
        }
        break;
      case Rule::NonNegative:
        if (!(x >= 0)) {
          Fail(source, loc.Element(p, point, name, i), fmt::format("value {} must be >= 0", Num(x)));
        }
        break;
      case Rule::Unit:
        if (!(x >= 0 && x <= 1)) {
          Fail(source, loc.Element(p, point, name, i),
               fmt::format("value {} must be in [0, 1]", Num(x)));
        }
        break;
      case Rule::Any: break;
    }
  }
}

void CheckRecord(const std::string& source, const std::string& point_path, const RawRecord& r) {
  const std::string rp = point_path + "/records/" + r.name;
  CheckName(source, point_path + "/records", "record name", r.name);
  if (!std::isfinite(r.fs_Hz) || !(r.fs_Hz > 0)) {
    Fail(source, rp + " attribute fs_Hz", fmt::format("value {} must be > 0", Num(r.fs_Hz)));
  }
  if (r.tones_Hz.empty()) Fail(source, rp + " attribute tones_Hz", "must hold at least one tone");
  for (std::size_t i = 0; i < r.tones_Hz.size(); ++i) {
    const double f = r.tones_Hz[i];
    const std::string w = fmt::format("{} attribute tones_Hz[{}]", rp, i);
    if (!std::isfinite(f)) Fail(source, w, fmt::format("value {} must be finite", Num(f)));
    if (!(f > 0)) Fail(source, w, fmt::format("value {} must be > 0", Num(f)));
    if (!(f < r.fs_Hz / 2)) {
      Fail(source, w, fmt::format("value {} must be below Nyquist fs_Hz/2 = {}", Num(f),
                                  Num(r.fs_Hz / 2)));
    }
  }
  if (!r.phases_deg.empty() && r.phases_deg.size() != r.tones_Hz.size()) {
    Fail(source, rp + " attribute phases_deg",
         fmt::format("has {} values but tones_Hz has {} (unequal lengths)", r.phases_deg.size(),
                     r.tones_Hz.size()));
  }
  for (std::size_t i = 0; i < r.phases_deg.size(); ++i) {
    if (!std::isfinite(r.phases_deg[i])) {
      Fail(source, fmt::format("{} attribute phases_deg[{}]", rp, i),
           fmt::format("value {} must be finite", Num(r.phases_deg[i])));
    }
  }
  const std::size_t m = r.t_in_Nm.size();
  if (m == 0) Fail(source, rp + "/t_in_Nm", "must not be empty");
  auto check_channel = [&](const char* name, const std::vector<double>& v, bool optional) {
    if (optional && v.empty()) return;
    if (v.size() != m) {
      Fail(source, rp + "/" + name,
           fmt::format("has {} samples but t_in_Nm has {} (mismatched channel lengths)", v.size(),
                       m));
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        Fail(source, fmt::format("{}/{}[{}]", rp, name, i),
             fmt::format("value {} must be finite", Num(v[i])));
      }
    }
  };
  check_channel("t_in_Nm", r.t_in_Nm, false);
  check_channel("t_out_Nm", r.t_out_Nm, false);
  if (r.s_in_rpm.empty() != r.s_out_rpm.empty()) {
    Fail(source, rp + (r.s_in_rpm.empty() ? "/s_in_rpm" : "/s_out_rpm"),
         "missing, but the other speed channel is present (give both or neither)");
  }
  check_channel("s_in_rpm", r.s_in_rpm, true);
  check_channel("s_out_rpm", r.s_out_rpm, true);
}

}  // namespace

void Validate(const Dataset& dataset, const std::string& source, const Locator& loc) {
  CheckText(source, "/ attribute hardware", dataset.hardware);
  // the description may hold newlines (HDF5); the CSV writer escapes them
  std::set<std::string> ids;
  for (std::size_t p = 0; p < dataset.points.size(); ++p) {
    const MeasuredPoint& pt = dataset.points[p];
    CheckName(source, fmt::format("/points (point #{})", p + 1), "point id", pt.id);
    if (!ids.insert(pt.id).second) {
      Fail(source, loc.Point(p, pt), fmt::format("duplicate point id \"{}\"", pt.id));
    }
    CheckFiniteAttr(source, loc.Attr(p, pt, "output_speed_rpm"), pt.output_speed_rpm);
    CheckFiniteAttr(source, loc.Attr(p, pt, "mean_torque_Nm"), pt.mean_torque_Nm);
    CheckFiniteAttr(source, loc.Attr(p, pt, "dynamic_torque_Nm"), pt.dynamic_torque_Nm);
    if (pt.clutch != "locked" && pt.clutch != "open") {
      Fail(source, loc.Attr(p, pt, "clutch"),
           fmt::format("unknown value \"{}\" (must be \"locked\" or \"open\")", pt.clutch));
    }
    if (pt.input_speed_rpm) {
      CheckFiniteAttr(source, loc.Attr(p, pt, "input_speed_rpm"), *pt.input_speed_rpm);
    }
    if (pt.speed_ratio) CheckFiniteAttr(source, loc.Attr(p, pt, "speed_ratio"), *pt.speed_ratio);
    if (pt.excitation) CheckText(source, loc.Attr(p, pt, "excitation"), *pt.excitation);
    if (pt.label) CheckText(source, loc.Attr(p, pt, "label"), *pt.label);
    if (pt.processing) CheckText(source, loc.Attr(p, pt, "processing"), *pt.processing);

    const std::size_t n = pt.frequency_Hz.size();
    if (n == 0 && pt.records.empty()) {
      Fail(source, loc.Field(p, pt, "frequency_Hz"),
           "is empty and the point has no raw records (nothing measured)");
    }
    CheckArray(source, loc, p, pt, "frequency_Hz", pt.frequency_Hz, n, false, Rule::Positive);
    for (std::size_t i = 1; i < n; ++i) {
      if (!(pt.frequency_Hz[i] > pt.frequency_Hz[i - 1])) {
        Fail(source, loc.Element(p, pt, "frequency_Hz", i),
             fmt::format("value {} must be greater than the previous value {} (strictly "
                         "increasing)",
                         Num(pt.frequency_Hz[i]), Num(pt.frequency_Hz[i - 1])));
      }
    }
    CheckArray(source, loc, p, pt, "ttfrf", pt.ttfrf, n, false, Rule::Positive);
    CheckArray(source, loc, p, pt, "phase_deg", pt.phase_deg, n, true, Rule::Any);
    CheckArray(source, loc, p, pt, "coherence", pt.coherence, n, true, Rule::Unit);
    CheckArray(source, loc, p, pt, "speed_frf", pt.speed_frf, n, true, Rule::NonNegative);
    if (!pt.record.empty()) {
      if (pt.record.size() != n) {
        Fail(source, loc.Field(p, pt, "record"),
             fmt::format("has {} values but frequency_Hz has {} (unequal lengths)",
                         pt.record.size(), n));
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (pt.record[i] < 1) {
          Fail(source, loc.Element(p, pt, "record", i),
               fmt::format("value {} {}", pt.record[i], kRecordRule));
        }
      }
    }
    if (!pt.tone_phase_deg.empty() && pt.record.empty()) {
      Fail(source, loc.Field(p, pt, "tone_phase_deg"),
           "is given without record (a tone's excitation phase belongs to the record it was "
           "played in)");
    }
    CheckArray(source, loc, p, pt, "tone_phase_deg", pt.tone_phase_deg, n, true, Rule::Any);

    std::set<std::string> names;
    for (const RawRecord& r : pt.records) {
      CheckRecord(source, "/points/" + pt.id, r);
      if (!names.insert(r.name).second) {
        Fail(source, "/points/" + pt.id + "/records/" + r.name,
             fmt::format("duplicate record name \"{}\"", r.name));
      }
    }
  }
}

}  // namespace ttfit::data::detail
