// Candidate resonance peaks of one FRF and tracking of one mode across operating points.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "estimation/modal/extremum.hpp"
#include "estimation/modal/input.hpp"
#include "estimation/modal/modal.hpp"
#include "estimation/modal/spline.hpp"

namespace ttfit::modal {

std::vector<Peak> FindPeaks(const FrfView& frf, const PeakFindOptions& options) {
  constexpr std::string_view ctx = "FindPeaks";
  const auto t = detail::PrepareTones(ctx, frf, options.min_coherence, 3);
  if (!std::isfinite(options.min_prominence_dB) || options.min_prominence_dB < 0)
    throw std::invalid_argument(fmt::format("{}: min_prominence_dB = {} must be >= 0", ctx,
                                            options.min_prominence_dB));
  FrequencyBand band{t.f.front(), t.f.back()};
  if (options.band) {
    detail::CheckBand(ctx, *options.band, t, 1);
    band = *options.band;
  }
  const NaturalCubicSpline s(t.f, t.mag);
  const std::size_t n = t.size();
  std::vector<Peak> out;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (t.f[i] < band.lo_Hz || t.f[i] > band.hi_Hz) continue;
    // local maximum; a plateau counts once, at its first tone
    if (!(t.mag[i] > t.mag[i - 1])) continue;
    std::size_t j = i + 1;
    while (j < n && t.mag[j] == t.mag[i]) ++j;
    if (j == n || !(t.mag[j] < t.mag[i])) continue;
    // prominence: lowest tone between the peak and the nearest higher tone on each side
    double left_min = t.mag[i], right_min = t.mag[i];
    for (std::size_t k = i; k-- > 0;) {
      if (t.mag[k] > t.mag[i]) break;
      left_min = std::min(left_min, t.mag[k]);
    }
    for (std::size_t k = i + 1; k < n; ++k) {
      if (t.mag[k] > t.mag[i]) break;
      right_min = std::min(right_min, t.mag[k]);
    }
    const double base = std::max(left_min, right_min);
    const double prominence_dB = 20 * std::log10(t.mag[i] / base);
    if (prominence_dB < options.min_prominence_dB) continue;
    Peak p;
    p.tone_index = t.index[i];
    p.prominence_dB = prominence_dB;
    p.frequency_Hz = s.Extremum(t.f[i - 1], t.f[i + 1], true);
    p.magnitude = s(p.frequency_Hz);
    const auto lo = FindCrossing(s, p.frequency_Hz, -1, p.magnitude / std::sqrt(2.0), p.magnitude, true);
    const auto hi = FindCrossing(s, p.frequency_Hz, +1, p.magnitude / std::sqrt(2.0), p.magnitude, true);
    if (lo.kind == CrossingKind::Found && hi.kind == CrossingKind::Found)
      p.zeta = (hi.x - lo.x) / (2 * p.frequency_Hz);
    out.push_back(p);
  }
  return out;
}

std::vector<std::optional<TrackedPeak>> TrackMode(std::span<const PointPeaks> points,
                                                  const ModeTarget& target,
                                                  const TrackOptions& options) {
  constexpr std::string_view ctx = "TrackMode";
  if (points.empty()) throw std::invalid_argument(fmt::format("{}: no operating points", ctx));
  for (std::size_t i = 1; i < points.size(); ++i)
    if (!(points[i].speed_rpm >= points[i - 1].speed_rpm))
      throw std::invalid_argument(fmt::format(
          "{}: point {} speed_rpm = {} is below point {} speed_rpm = {} (sort points by speed)",
          ctx, i, points[i].speed_rpm, i - 1, points[i - 1].speed_rpm));
  if (target.point_index >= points.size())
    throw std::invalid_argument(fmt::format("{}: target point_index {} is beyond the {} points",
                                            ctx, target.point_index, points.size()));
  if (!target.frequency_Hz && !target.band)
    throw std::invalid_argument(
        fmt::format("{}: the target needs a frequency_Hz or a band", ctx));
  if (target.frequency_Hz && !(std::isfinite(*target.frequency_Hz) && *target.frequency_Hz > 0))
    throw std::invalid_argument(fmt::format("{}: target frequency_Hz = {} must be positive", ctx,
                                            *target.frequency_Hz));
  if (target.band && !(target.band->lo_Hz < target.band->hi_Hz))
    throw std::invalid_argument(fmt::format("{}: empty band [{}, {}] Hz (lo must be below hi)",
                                            ctx, target.band->lo_Hz, target.band->hi_Hz));
  const double gate = options.max_relative_frequency_change;
  if (!(gate > 0) || !std::isfinite(gate))
    throw std::invalid_argument(
        fmt::format("{}: max_relative_frequency_change = {} must be positive", ctx, gate));
  const double log_gate = std::log1p(gate);

  auto freq_term = [&](double f, double f_ref) { return std::abs(std::log(f / f_ref)) / log_gate; };
  auto cost = [&](const Peak& c, const Peak& ref) {
    double k = freq_term(c.frequency_Hz, ref.frequency_Hz);
    if (c.zeta && ref.zeta && *c.zeta > 0 && *ref.zeta > 0)
      k += options.zeta_weight * std::abs(std::log(*c.zeta / *ref.zeta));
    return k;
  };

  // seed
  const auto& seed_pt = points[target.point_index];
  std::optional<std::size_t> seed;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < seed_pt.peaks.size(); ++j) {
    const Peak& p = seed_pt.peaks[j];
    double score;
    if (target.band) {
      if (p.frequency_Hz < target.band->lo_Hz || p.frequency_Hz > target.band->hi_Hz) continue;
      score = target.frequency_Hz ? std::abs(std::log(p.frequency_Hz / *target.frequency_Hz))
                                  : -p.prominence_dB;
    } else {
      const double ft = freq_term(p.frequency_Hz, *target.frequency_Hz);
      if (ft > 1) continue;
      score = ft;
    }
    if (score < best) {
      best = score;
      seed = j;
    }
  }
  if (!seed) {
    const std::string where =
        target.band ? fmt::format("in band [{}, {}] Hz", target.band->lo_Hz, target.band->hi_Hz)
                    : fmt::format("within {:.0f} % of {} Hz", 100 * gate, *target.frequency_Hz);
    throw std::invalid_argument(fmt::format("{}: no peak {} at point {} (speed {} rpm)", ctx,
                                            where, target.point_index, seed_pt.speed_rpm));
  }
  std::vector<std::optional<TrackedPeak>> out(points.size());
  out[target.point_index] = TrackedPeak{*seed, seed_pt.peaks[*seed], 0.0};

  auto walk = [&](int dir) {
    Peak ref = seed_pt.peaks[*seed];
    for (std::ptrdiff_t i = static_cast<std::ptrdiff_t>(target.point_index) + dir;
         i >= 0 && i < static_cast<std::ptrdiff_t>(points.size()); i += dir) {
      const auto& pk = points[static_cast<std::size_t>(i)].peaks;
      std::optional<std::size_t> pick;
      double best_cost = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < pk.size(); ++j) {
        if (freq_term(pk[j].frequency_Hz, ref.frequency_Hz) > 1) continue;
        const double c = cost(pk[j], ref);
        if (c < best_cost) {
          best_cost = c;
          pick = j;
        }
      }
      if (pick) {
        out[static_cast<std::size_t>(i)] = TrackedPeak{*pick, pk[*pick], best_cost};
        ref = pk[*pick];
      }
    }
  };
  walk(+1);
  walk(-1);
  return out;
}

}  // namespace ttfit::modal
