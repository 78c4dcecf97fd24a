// Half-power bandwidth, anti-resonance metrics and low-pass cut-off.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "estimation/modal/extremum.hpp"
#include "estimation/modal/input.hpp"
#include "estimation/modal/modal.hpp"
#include "estimation/modal/spline.hpp"

namespace ttfit::modal {

std::string_view ToString(ModalStatus status) {
  switch (status) {
    case ModalStatus::Ok: return "ok";
    case ModalStatus::LowerPointOutsideData: return "lower_point_outside_data";
    case ModalStatus::UpperPointOutsideData: return "upper_point_outside_data";
    case ModalStatus::BothPointsOutsideData: return "both_points_outside_data";
    case ModalStatus::NotSeparated: return "not_separated";
    case ModalStatus::ExtremumAtBandEdge: return "extremum_at_band_edge";
    case ModalStatus::CutoffNotReached: return "cutoff_not_reached";
    case ModalStatus::CutoffFlat: return "cutoff_flat";
  }
  return "unknown";
}

bool OverlapsAny(const FrequencyBand& band, const std::vector<FrequencyBand>& bands) {
  return bands.empty() ||
         std::any_of(bands.begin(), bands.end(), [&](const FrequencyBand& b) { return b.lo_Hz < band.hi_Hz && band.lo_Hz < b.hi_Hz; });
}

namespace {

FrequencyBand WholeData(const detail::Tones& t) { return {t.f.front(), t.f.back()}; }

}  // namespace

HalfPowerResult ComputeHalfPower(const FrfView& frf, const HalfPowerOptions& options) {
  constexpr std::string_view ctx = "ComputeHalfPower";
  const auto tones = detail::PrepareTones(ctx, frf, options.min_coherence, 3);
  const FrequencyBand band = options.band.value_or(WholeData(tones));
  detail::CheckBand(ctx, band, tones, 3);
  const NaturalCubicSpline s(tones.f, tones.mag);
  const auto e = detail::SearchExtremum(ctx, s, tones, band, true, 1.0 / std::sqrt(2.0));
  HalfPowerResult r;
  r.status = e.status;
  r.message = e.message;
  r.fn_Hz = e.x;
  r.peak_magnitude = e.value;
  if (e.status == ModalStatus::ExtremumAtBandEdge) return r;
  if (e.lower.kind == CrossingKind::Found) r.f1_Hz = e.lower.x;
  if (e.upper.kind == CrossingKind::Found) r.f2_Hz = e.upper.x;
  if (e.status == ModalStatus::Ok) {
    r.zeta = (*r.f2_Hz - *r.f1_Hz) / (2 * r.fn_Hz);
    for (double f : tones.f) r.tones_in_bandwidth += (f > *r.f1_Hz && f < *r.f2_Hz) ? 1 : 0;
  }
  return r;
}

AntiResonanceResult ComputeAntiResonance(const FrfView& frf, double speed_rpm,
                                         const AntiResonanceOptions& options) {
  constexpr std::string_view ctx = "ComputeAntiResonance";
  if (!std::isfinite(speed_rpm) || speed_rpm <= 0)
    throw std::invalid_argument(
        fmt::format("{}: speed_rpm = {} must be a finite positive number", ctx, speed_rpm));
  if (options.band && options.order_band)
    throw std::invalid_argument(
        fmt::format("{}: give band (Hz) or order_band (orders), not both", ctx));
  const auto tones = detail::PrepareTones(ctx, frf, options.min_coherence, 3);
  const double rev_Hz = speed_rpm / 60.0;
  FrequencyBand band = WholeData(tones);
  if (options.band) band = *options.band;
  if (options.order_band) {
    const auto& ob = *options.order_band;
    if (!std::isfinite(ob.lo_Hz) || !std::isfinite(ob.hi_Hz) || !(ob.lo_Hz < ob.hi_Hz))
      throw std::invalid_argument(fmt::format(
          "{}: empty order_band [{}, {}] (lo must be below hi)", ctx, ob.lo_Hz, ob.hi_Hz));
    band = {ob.lo_Hz * rev_Hz, ob.hi_Hz * rev_Hz};
  }
  detail::CheckBand(ctx, band, tones, 3);
  const NaturalCubicSpline s(tones.f, tones.mag);
  const auto e = detail::SearchExtremum(ctx, s, tones, band, false, std::sqrt(2.0));
  AntiResonanceResult r;
  r.status = e.status;
  r.message = e.message;
  r.valley_Hz = e.x;
  r.valley_magnitude = e.value;
  r.tuning_order = e.x / rev_Hz;
  if (e.status == ModalStatus::ExtremumAtBandEdge) return r;
  if (e.lower.kind == CrossingKind::Found) r.f1_Hz = e.lower.x;
  if (e.upper.kind == CrossingKind::Found) r.f2_Hz = e.upper.x;
  if (e.status == ModalStatus::Ok) {
    r.bandwidth_Hz = *r.f2_Hz - *r.f1_Hz;
    r.q_factor = r.valley_Hz / *r.bandwidth_Hz;
    r.zeta = 1.0 / (2.0 * *r.q_factor);
    r.order_bandwidth = *r.bandwidth_Hz / rev_Hz;
  }
  return r;
}

std::optional<PhaseExtremumResult> ComputePhaseExtremum(const FrfView& frf, double speed_rpm, FrequencyBand order_band) {
  constexpr std::string_view ctx = "ComputePhaseExtremum";
  if (!std::isfinite(speed_rpm) || speed_rpm <= 0)
    throw std::invalid_argument(fmt::format("{}: speed_rpm = {} must be a finite positive number", ctx, speed_rpm));
  if (frf.phase_deg.size() != frf.frequency_Hz.size())
    throw std::invalid_argument(fmt::format("{}: {} phases for {} frequencies (the relative phase is needed)", ctx,
                                            frf.phase_deg.size(), frf.frequency_Hz.size()));
  if (!std::isfinite(order_band.lo_Hz) || !std::isfinite(order_band.hi_Hz) || !(0 < order_band.lo_Hz && order_band.lo_Hz < order_band.hi_Hz))
    throw std::invalid_argument(fmt::format("{}: empty order band [{}, {}]", ctx, order_band.lo_Hz, order_band.hi_Hz));
  (void)detail::PrepareTones(ctx, frf, 0, 1);  // the arrays' rules (finite, ascending, positive)
  const double rev_Hz = speed_rpm / 60.0;
  std::vector<double> f, ph;
  for (std::size_t i = 0; i < frf.frequency_Hz.size(); ++i) {
    const double x = frf.frequency_Hz[i];
    if (x < order_band.lo_Hz * rev_Hz || x > order_band.hi_Hz * rev_Hz) continue;
    if (!std::isfinite(frf.phase_deg[i])) throw std::invalid_argument(fmt::format("{}: phase_deg[{}] is not finite", ctx, i));
    double v = frf.phase_deg[i];
    if (!ph.empty()) v -= 360.0 * std::round((v - ph.back()) / 360.0);  // unwrap
    f.push_back(x);
    ph.push_back(v);
  }
  if (f.size() < 3) return std::nullopt;
  // the local extremes of the phase itself (a peak or a valley, not a bend), the one farthest
  // from the line joining the band's ends
  std::optional<std::size_t> k;
  double best = 0;
  for (std::size_t i = 1; i + 1 < f.size(); ++i) {
    const bool peak = ph[i] > ph[i - 1] && ph[i] >= ph[i + 1], valley = ph[i] < ph[i - 1] && ph[i] <= ph[i + 1];
    if (!peak && !valley) continue;
    const double line = ph.front() + (ph.back() - ph.front()) * (f[i] - f.front()) / (f.back() - f.front());
    if (!k || std::abs(ph[i] - line) > std::abs(best)) best = ph[i] - line, k = i;
  }
  if (!k) return std::nullopt;
  // the vertex of the parabola through the three tones around the extreme
  const std::size_t j = *k;
  const double x0 = f[j - 1], x1 = f[j], x2 = f[j + 1], y0 = ph[j - 1], y1 = ph[j], y2 = ph[j + 1];
  const double d = (x0 - x1) * (x0 - x2) * (x1 - x2);
  const double a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
  const double b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
  double xv = a != 0 ? -b / (2 * a) : x1;
  if (!(xv > x0 && xv < x2)) xv = x1;
  PhaseExtremumResult r;
  r.frequency_Hz = xv;
  r.order = xv / rev_Hz;
  r.deviation_deg = best;
  return r;
}

CutoffResult ComputeCutoff(const FrfView& frf, const CutoffOptions& options) {
  constexpr std::string_view ctx = "ComputeCutoff";
  const auto tones = detail::PrepareTones(ctx, frf, options.min_coherence, 3);
  if (!std::isfinite(options.gain_band_max_Hz) || options.gain_band_max_Hz <= 0)
    throw std::invalid_argument(fmt::format(
        "{}: gain_band_max_Hz = {} must be a finite positive number", ctx, options.gain_band_max_Hz));
  CutoffResult r;
  std::size_t n_gain = 1;  // tones in the gain band
  if (options.gain_mode == LowFrequencyGainMode::LowestTone) {
    r.low_frequency_gain = tones.mag.front();
  } else {
    n_gain = 0;
    while (n_gain < tones.size() && tones.f[n_gain] <= options.gain_band_max_Hz) ++n_gain;
    const std::size_t need = options.gain_mode == LowFrequencyGainMode::BandMean ? 1 : 2;
    if (n_gain < need)
      throw std::invalid_argument(fmt::format(
          "{}: {} tones at or below gain_band_max_Hz = {} Hz, need at least {}", ctx, n_gain,
          options.gain_band_max_Hz, need));
    if (options.gain_mode == LowFrequencyGainMode::BandMean) {
      double sum = 0;
      for (std::size_t i = 0; i < n_gain; ++i) sum += tones.mag[i];
      r.low_frequency_gain = sum / static_cast<double>(n_gain);
    } else {
      // 1/|H|^2 = g0 + g1 f^2 by least squares (exact for a first-order low-pass);
      // gain = 1/sqrt(g0)
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (std::size_t i = 0; i < n_gain; ++i) {
        const double x = tones.f[i] * tones.f[i], y = 1.0 / (tones.mag[i] * tones.mag[i]);
        sx += x; sy += y; sxx += x * x; sxy += x * y;
      }
      const double n = static_cast<double>(n_gain);
      const double den = n * sxx - sx * sx;
      const double g1 = den != 0 ? (n * sxy - sx * sy) / den : 0.0;
      const double g0 = (sy - g1 * sx) / n;
      if (!(g0 > 0))
        throw std::runtime_error(fmt::format(
            "{}: the zero-Hz extrapolation of 1/|H|^2 is {} (not positive)", ctx, g0));
      r.low_frequency_gain = 1.0 / std::sqrt(g0);
    }
  }
  const NaturalCubicSpline s(tones.f, tones.mag);
  const double level = r.low_frequency_gain / std::sqrt(2.0);
  // first downward crossing of the level after the gain band, walking up in frequency; a
  // low-frequency bump above the gain is allowed (hardware B, section 4.5). An extrapolated gain
  // is not read off the tones, so there the cut-off may lie among the gain band's tones (an open
  // converter at low SR: 1.6 Hz with tones from 1 Hz): the walk starts at the lowest tone.
  const double start =
      options.gain_mode == LowFrequencyGainMode::ZeroHzExtrapolation ? tones.f.front() : tones.f[n_gain - 1];
  const double huge = r.low_frequency_gain * 1e300;
  if (s(start) <= level) {
    r.status = ModalStatus::CutoffNotReached;
    r.message = fmt::format("{}: |H| at {} Hz is already below gain/sqrt(2) = {}", ctx, start, level);
    return r;
  }
  // A crossing is a cut-off once |H| goes on to fall kCutoffWindow_dB below the level; one it
  // rises back above first is a touch (a dip of a roll-off propped up by a mode), and the walk
  // goes on to the next crossing. Then the window: back from the crossing to where |H| last
  // stood kCutoffWindow_dB above the level (the walk's start at most), on to that fall.
  const double edge = std::pow(10.0, kCutoffWindow_dB / 20);
  double from = start;
  std::optional<double> touched;  // the last crossing |H| rose back from
  // each touch starts the next walk strictly beyond the last (FindCrossing's sub-samples), and a
  // cubic between two tones crosses a level at most three times: a bound, never reached
  const size_t max_touches = 3 * tones.size() + 3;
  for (size_t n = 0;; ++n) {
    if (n > max_touches) {  // cannot happen for a cubic spline; a guard against looping
      r.status = ModalStatus::CutoffNotReached;
      r.message = fmt::format("{}: |H| touches gain/sqrt(2) = {} more than {} times before the last tone {} Hz: no cut-off read",
                              ctx, level, max_touches, tones.f.back());
      return r;
    }
    const auto c = FindCrossing(s, from, +1, level, huge, true);
    if (c.kind != CrossingKind::Found) {
      r.status = ModalStatus::CutoffNotReached;
      r.message = fmt::format("{}: |H| stays above gain/sqrt(2) = {} up to the last tone {} Hz{}", ctx, level, tones.f.back(),
                              touched ? fmt::format(" (it touched the level at {:.4g} Hz and rose again)", *touched) : "");
      return r;
    }
    const auto down = FindCrossing(s, c.x, +1, level / edge, level, true);  // NotSeparated: back above the level
    if (down.kind == CrossingKind::NotSeparated) {
      touched = c.x;
      from = down.x;
      continue;
    }
    if (down.kind != CrossingKind::Found) {
      r.status = ModalStatus::CutoffFlat;
      r.message = fmt::format("{}: |H| crosses gain/sqrt(2) = {:.4g} at {:.4g} Hz but does not fall {:g} dB below it up to the "
                              "last tone {:.4g} Hz: a plateau at the level, no cut-off",
                              ctx, level, c.x, kCutoffWindow_dB, tones.f.back());
      return r;
    }
    const auto up = FindCrossing(s, c.x, -1, level * edge, -huge, false);
    const double f_up = up.kind == CrossingKind::Found ? std::max(up.x, start) : start;
    const double octaves = std::log2(down.x / f_up);
    if (octaves > kCutoffMaxWindow_octaves) {
      r.status = ModalStatus::CutoffFlat;
      r.message = fmt::format("{}: |H| stays within {:g} dB of gain/sqrt(2) = {:.4g} from {:.4g} to {:.4g} Hz ({:.2g} octaves; a "
                              "first-order roll-off: 0.34, more than {:g} is a plateau): the crossing at {:.4g} Hz is no cut-off",
                              ctx, kCutoffWindow_dB, level, f_up, down.x, octaves, kCutoffMaxWindow_octaves, c.x);
      return r;
    }
    r.cutoff_Hz = c.x;
    return r;
  }
}

}  // namespace ttfit::modal
