#include "estimation/modal/extremum.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace ttfit::modal::detail {

ExtremumSearch SearchExtremum(std::string_view ctx, const NaturalCubicSpline& s,
                              const Tones& tones, const FrequencyBand& band, bool is_peak,
                              double level_factor) {
  const double lo_eff = std::max(band.lo_Hz, tones.f.front());
  const double hi_eff = std::min(band.hi_Hz, tones.f.back());
  ExtremumSearch r;
  r.x = s.Extremum(lo_eff, hi_eff, is_peak);  // over the whole band: noise can make the
                                              // spline overshoot away from the top tone
  r.value = s(r.x);
  const char* what = is_peak ? "maximum" : "minimum";
  const double eps = 1e-9 * (1 + std::abs(r.x));
  if (r.x <= lo_eff + eps || r.x >= hi_eff - eps) {
    r.status = ModalStatus::ExtremumAtBandEdge;
    r.message = fmt::format("{}: the {} of |H| in [{}, {}] Hz lies on the edge at {} Hz; no {} "
                            "inside the band",
                            ctx, what, lo_eff, hi_eff, r.x, is_peak ? "resonance" : "valley");
    return r;
  }
  const double level = r.value * level_factor;
  r.lower = FindCrossing(s, r.x, -1, level, r.value, is_peak);
  r.upper = FindCrossing(s, r.x, +1, level, r.value, is_peak);
  const bool lo_out = r.lower.kind == CrossingKind::OutsideData;
  const bool hi_out = r.upper.kind == CrossingKind::OutsideData;
  const char* lvl = is_peak ? "half-power level peak/sqrt(2)" : "3 dB-up level valley*sqrt(2)";
  if (r.lower.kind == CrossingKind::NotSeparated || r.upper.kind == CrossingKind::NotSeparated) {
    const bool low = r.lower.kind == CrossingKind::NotSeparated;
    r.status = ModalStatus::NotSeparated;
    r.message = fmt::format(
        "{}: {} at {} Hz is not separated: |H| goes {} the extremum at {} Hz before reaching the "
        "{}",
        ctx, what, r.x, is_peak ? "above" : "below", low ? r.lower.x : r.upper.x, lvl);
  } else if (lo_out && hi_out) {
    r.status = ModalStatus::BothPointsOutsideData;
    r.message = fmt::format("{}: |H| does not reach the {} on either side of {} Hz within the "
                            "data [{}, {}] Hz",
                            ctx, lvl, r.x, tones.f.front(), tones.f.back());
  } else if (lo_out) {
    r.status = ModalStatus::LowerPointOutsideData;
    r.message = fmt::format("{}: |H| does not reach the {} below {} Hz (lowest tone {} Hz)", ctx,
                            lvl, r.x, tones.f.front());
  } else if (hi_out) {
    r.status = ModalStatus::UpperPointOutsideData;
    r.message = fmt::format("{}: |H| does not reach the {} above {} Hz (highest tone {} Hz)", ctx,
                            lvl, r.x, tones.f.back());
  }
  return r;
}

}  // namespace ttfit::modal::detail
