// Validation and preparation of the arrays handed to the modal functions (internal).
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "estimation/modal/modal.hpp"

namespace ttfit::modal::detail {

// Validated copy of an FrfView with low-coherence tones removed. index[k] is the position of
// tone k in the caller's arrays.
struct Tones {
  std::vector<double> f, mag, phase_deg, coherence;
  std::vector<std::size_t> index;
  bool has_phase() const { return !phase_deg.empty(); }
  bool has_coherence() const { return !coherence.empty(); }
  std::size_t size() const { return f.size(); }
};

// Throws std::invalid_argument "<ctx>: ..." for empty or unequal arrays, non-finite or
// non-positive frequency/magnitude, non-increasing frequency, coherence outside [0, 1], or
// fewer than min_tones tones left after the coherence filter.
Tones PrepareTones(std::string_view ctx, const FrfView& frf, double min_coherence,
                   std::size_t min_tones);

// Throws for lo >= hi or non-finite bounds, and when fewer than min_tones tones lie in it.
void CheckBand(std::string_view ctx, const FrequencyBand& band, const Tones& tones,
               std::size_t min_tones);

// Indices [first, last] of the tones inside band (CheckBand first).
std::pair<std::size_t, std::size_t> TonesInBand(const FrequencyBand& band, const Tones& tones);

}  // namespace ttfit::modal::detail
