// Shared search: extremum of the spline in a band and the two crossings of a level relative
// to it (half-power below a peak, 3 dB up from a valley). Internal to estimation/modal.
#pragma once

#include <string>
#include <string_view>

#include "estimation/modal/input.hpp"
#include "estimation/modal/spline.hpp"

namespace ttfit::modal::detail {

struct ExtremumSearch {
  ModalStatus status = ModalStatus::Ok;
  std::string message;
  double x = 0, value = 0;
  CrossingSearch lower, upper;
};

// level = value * level_factor (1/sqrt(2) for a peak, sqrt(2) for a valley).
ExtremumSearch SearchExtremum(std::string_view ctx, const NaturalCubicSpline& s,
                              const Tones& tones, const FrequencyBand& band, bool is_peak,
                              double level_factor);

}  // namespace ttfit::modal::detail
