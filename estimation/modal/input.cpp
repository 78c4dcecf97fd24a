#include "estimation/modal/input.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace ttfit::modal::detail {

Tones PrepareTones(std::string_view ctx, const FrfView& frf, double min_coherence,
                   std::size_t min_tones) {
  const std::size_t n = frf.frequency_Hz.size();
  if (n == 0) throw std::invalid_argument(fmt::format("{}: frequency_Hz is empty", ctx));
  auto check_size = [&](std::size_t m, std::string_view name, bool optional) {
    if ((optional && m == 0) || m == n) return;
    throw std::invalid_argument(
        fmt::format("{}: {} has {} values but frequency_Hz has {}", ctx, name, m, n));
  };
  check_size(frf.magnitude.size(), "magnitude", false);
  check_size(frf.phase_deg.size(), "phase_deg", true);
  check_size(frf.coherence.size(), "coherence", true);
  if (!std::isfinite(min_coherence) || min_coherence < 0 || min_coherence > 1)
    throw std::invalid_argument(
        fmt::format("{}: min_coherence = {} is outside [0, 1]", ctx, min_coherence));
  for (std::size_t i = 0; i < n; ++i) {
    const double f = frf.frequency_Hz[i], m = frf.magnitude[i];
    if (!std::isfinite(f) || f <= 0)
      throw std::invalid_argument(
          fmt::format("{}: frequency_Hz[{}] = {} is not a finite positive number", ctx, i, f));
    if (i > 0 && !(f > frf.frequency_Hz[i - 1]))
      throw std::invalid_argument(fmt::format(
          "{}: frequency_Hz[{}] = {} is not greater than frequency_Hz[{}] = {} (frequencies "
          "must be strictly increasing)",
          ctx, i, f, i - 1, frf.frequency_Hz[i - 1]));
    if (!std::isfinite(m) || m <= 0)
      throw std::invalid_argument(
          fmt::format("{}: magnitude[{}] = {} is not a finite positive number", ctx, i, m));
    if (!frf.phase_deg.empty() && !std::isfinite(frf.phase_deg[i]))
      throw std::invalid_argument(
          fmt::format("{}: phase_deg[{}] = {} is not finite", ctx, i, frf.phase_deg[i]));
    if (!frf.coherence.empty()) {
      const double c = frf.coherence[i];
      if (!std::isfinite(c) || c < 0 || c > 1)
        throw std::invalid_argument(
            fmt::format("{}: coherence[{}] = {} is outside [0, 1]", ctx, i, c));
    }
  }
  Tones t;
  for (std::size_t i = 0; i < n; ++i) {
    if (!frf.coherence.empty() && frf.coherence[i] < min_coherence) continue;
    t.f.push_back(frf.frequency_Hz[i]);
    t.mag.push_back(frf.magnitude[i]);
    if (!frf.phase_deg.empty()) t.phase_deg.push_back(frf.phase_deg[i]);
    if (!frf.coherence.empty()) t.coherence.push_back(frf.coherence[i]);
    t.index.push_back(i);
  }
  if (t.size() < min_tones) {
    if (t.size() < n)
      throw std::invalid_argument(fmt::format(
          "{}: {} of {} tones have coherence >= {}, need at least {}", ctx, t.size(), n,
          min_coherence, min_tones));
    throw std::invalid_argument(
        fmt::format("{}: {} tones, need at least {}", ctx, n, min_tones));
  }
  return t;
}

void CheckBand(std::string_view ctx, const FrequencyBand& band, const Tones& tones,
               std::size_t min_tones) {
  if (!std::isfinite(band.lo_Hz) || !std::isfinite(band.hi_Hz) || !(band.lo_Hz < band.hi_Hz))
    throw std::invalid_argument(fmt::format(
        "{}: empty band [{}, {}] Hz (lo must be below hi)", ctx, band.lo_Hz, band.hi_Hz));
  std::size_t count = 0;
  for (double f : tones.f) count += (f >= band.lo_Hz && f <= band.hi_Hz) ? 1 : 0;
  if (count < min_tones)
    throw std::invalid_argument(fmt::format("{}: band [{}, {}] Hz holds {} tones, need at least {}",
                                            ctx, band.lo_Hz, band.hi_Hz, count, min_tones));
}

std::pair<std::size_t, std::size_t> TonesInBand(const FrequencyBand& band, const Tones& tones) {
  std::size_t first = tones.size(), last = 0;
  for (std::size_t i = 0; i < tones.size(); ++i) {
    if (tones.f[i] >= band.lo_Hz && tones.f[i] <= band.hi_Hz) {
      first = std::min(first, i);
      last = i;
    }
  }
  return {first, last};
}

}  // namespace ttfit::modal::detail
