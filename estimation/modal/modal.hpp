// Modal metrics of measured or simulated TTFRFs (dissertation sections 3.5, 3.7, 4.5, 5.4.3):
//   - resonance fn and zeta by the half-power bandwidth on a spline-interpolated |H|,
//   - a second, local rational 2nd-order fit around the peak with standard errors,
//   - anti-resonance (CPA) metrics: valley, tuning order, 3 dB-up bandwidth, Q, zeta, order BW,
//   - low-pass cut-off and low-frequency gain of open converters,
//   - peak finding and tracking of one mode across operating points.
// Works on plain arrays; knows nothing of models or datasets. See docs/modal.md.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ttfit::modal {

// One FRF: tones sorted by frequency. magnitude is linear (not dB) and > 0. phase_deg and
// coherence are optional (leave empty). Spans must outlive the call only.
struct FrfView {
  std::span<const double> frequency_Hz;
  std::span<const double> magnitude;
  std::span<const double> phase_deg = {};
  std::span<const double> coherence = {};
};

// Closed frequency interval [lo_Hz, hi_Hz]; lo_Hz < hi_Hz is required.
struct FrequencyBand {
  double lo_Hz = 0;
  double hi_Hz = 0;
};

// Whether `band` shares an open stretch with one of `bands`; an empty list is every frequency
// (a CALIB without bands fits all tones).
bool OverlapsAny(const FrequencyBand& band, const std::vector<FrequencyBand>& bands);

// Outcome of a metric. Anything other than Ok means the zeta/bandwidth/cut-off fields are
// empty (never a silently extrapolated number); fn / valley / gain are still reported.
enum class ModalStatus {
  Ok,
  LowerPointOutsideData,   // |H| never crosses the level below the extremum within the data
  UpperPointOutsideData,   // ... above the extremum
  BothPointsOutsideData,
  NotSeparated,            // walking out of the extremum met a higher peak / deeper valley
                           // before the level was crossed (modes too close)
  ExtremumAtBandEdge,      // the max (min) in the band lies on the band or data edge
  CutoffNotReached,        // |H| stays above gain/sqrt(2) up to the last tone
  CutoffFlat,              // |H| crosses gain/sqrt(2) but never falls kCutoffWindow_dB below it
                           // before the last tone, or stays within kCutoffWindow_dB of it over
                           // more than kCutoffMaxWindow_octaves: a plateau, not a cut-off
};
std::string_view ToString(ModalStatus status);

// ---------------------------------------------------------------- half-power bandwidth
struct HalfPowerOptions {
  std::optional<FrequencyBand> band;  // where to look for the peak (default: all tones);
                                      // the half-power points are searched in all the data
  double min_coherence = 0;           // tones with coherence below this are dropped
};

struct HalfPowerResult {
  ModalStatus status = ModalStatus::Ok;
  std::string message;          // empty when Ok, else one line saying what is missing
  double fn_Hz = 0;             // frequency of the spline maximum
  double peak_magnitude = 0;    // spline value there
  std::optional<double> f1_Hz;  // |H| = peak/sqrt(2) below fn
  std::optional<double> f2_Hz;  // ... above fn
  std::optional<double> zeta;   // (f2 - f1) / (2 fn), only when both points were found
  std::size_t tones_in_bandwidth = 0;  // tones with f1 < f < f2: below 3 the spline cannot
                                       // resolve the peak and zeta is biased (docs/modal.md)
};

// Natural cubic spline through the tones; fn from the exact maximum of the spline (roots of
// its derivative), f1/f2 by bracketing and bisection on the spline.
// Throws std::invalid_argument on bad arrays, an empty band or < 3 tones in the band.
HalfPowerResult ComputeHalfPower(const FrfView& frf, const HalfPowerOptions& options = {});

// ---------------------------------------------------------------- local rational fit
// Model around one peak, r = f/fn:
//   H(f) = (c0 + c1 j r) / (1 - r^2 + 2 j zeta r)          (c0, c1 complex)
// which holds H = wn^2/(wn^2 - w^2 + 2j zeta wn w) (c1 = 0) and the base-excitation
// transmissibility (c0 = 1, c1 = 2 zeta) exactly. With phase: Levy linearised least squares
// for the start, then Levenberg-Marquardt on the complex relative residual (H_model-H)/|H|.
// Without phase: |H|^2 = (q0 + q1 r + q2 r^2) / ((1-r^2)^2 + (2 zeta r)^2), LM on
// log|H_model| - log|H|, started from the half-power estimate and a linear solve for q.
// Standard errors: s^2 (J^T J)^-1 at the optimum, s^2 = RSS / (n_residuals - n_params).
struct RationalFitOptions {
  std::optional<FrequencyBand> band;  // fit window; default: fn +- window_zetas * zeta * fn
                                      // around the half-power estimate
  double window_zetas = 3.0;          // default window half-width in units of zeta*fn
  std::size_t min_points = 7;         // the default window grows to hold at least this many
  bool use_phase = true;              // use phase_deg when present
  double min_coherence = 0;           // tones below are dropped; coherence also weights
  int max_iterations = 200;
};

struct RationalFitResult {
  bool converged = false;
  bool used_phase = false;
  bool phase_conjugated = false;  // measured phase rose through the peak: fitted conj(H)
  int iterations = 0;
  double fn_Hz = 0;
  double zeta = 0;
  double fn_std_error_Hz = 0;     // NaN when J^T J is singular
  double zeta_std_error = 0;
  double rms_residual = 0;        // RMS of the (relative) residuals at the optimum
  std::size_t n_points = 0;
  FrequencyBand window;           // tones actually used
  std::string message;            // why not converged, empty otherwise
};

// Throws std::invalid_argument on bad arrays, an empty band, or fewer tones in the window
// than the model has parameters + 1; std::runtime_error when no start can be found.
RationalFitResult ComputeRationalFit(const FrfView& frf, const RationalFitOptions& options = {});

// ---------------------------------------------------------------- anti-resonance (CPA)
struct AntiResonanceOptions {
  std::optional<FrequencyBand> band;        // where to look for the valley, in Hz, or
  std::optional<FrequencyBand> order_band;  // in orders (Hz = order * rpm/60); not both
  double min_coherence = 0;
};

struct AntiResonanceResult {
  ModalStatus status = ModalStatus::Ok;
  std::string message;
  double valley_Hz = 0;            // spline minimum
  double valley_magnitude = 0;
  double tuning_order = 0;         // valley_Hz / (rpm/60)
  std::optional<double> f1_Hz;     // |H| = valley*sqrt(2) below / above the valley
  std::optional<double> f2_Hz;
  std::optional<double> bandwidth_Hz;     // f2 - f1 (3 dB-up bandwidth)
  std::optional<double> q_factor;         // valley_Hz / bandwidth
  std::optional<double> zeta;             // 1 / (2 Q)  (dissertation eq. 5.2)
  std::optional<double> order_bandwidth;  // bandwidth / (rpm/60)
};

AntiResonanceResult ComputeAntiResonance(const FrfView& frf, double speed_rpm,
                                         const AntiResonanceOptions& options = {});

// ---------------------------------------------------------------- relative-phase extremum (CPA)
// The local extreme (a peak or a valley) of the FRF's phase (the output's relative to the
// input's) in an order band, the one farthest from the straight line joining the phase at the
// band's two ends: the dissertation's predictor of the order of a CPA's largest pendulum
// displacement (section 5.6, Figure 5.25: the CPA puts a peak, or a valley, into the relative
// phase near its tuning order). The phase is unwrapped over the band's tones; the extreme tone
// is refined by the parabola through it and its neighbours.
struct PhaseExtremumResult {
  double frequency_Hz = 0;
  double order = 0;               // frequency / (rpm / 60)
  double deviation_deg = 0;       // from the line: > 0 a peak, < 0 a valley
};

// nullopt with fewer than 3 tones in the band or no local extreme inside it. Throws
// std::invalid_argument without phases, for bad arrays or a bad band.
std::optional<PhaseExtremumResult> ComputePhaseExtremum(const FrfView& frf, double speed_rpm, FrequencyBand order_band);

// ---------------------------------------------------------------- low-pass cut-off
enum class LowFrequencyGainMode {
  LowestTone,           // |H| at the lowest tone (a cursor reading)
  BandMean,             // mean |H| of the tones at or below gain_band_max_Hz
  ZeroHzExtrapolation,  // least-squares line of 1/|H|^2 against f^2 over those tones, at
                        // f = 0 (exact for a first-order low-pass)
};

// A crossing of gain/sqrt(2) is a cut-off once |H| falls kCutoffWindow_dB below the level; one
// |H| rises back above first is a touch, stepped over. The window: the span around the crossing
// over which |H| stays within +-kCutoffWindow_dB of the level. A first-order roll-off passes it
// in 0.34 octave; a crossing whose window spans more than kCutoffMaxWindow_octaves (three times
// that) is no cut-off: a tenth of a dB of level moves it by a large part of the window.
inline constexpr double kCutoffWindow_dB = 0.5;
inline constexpr double kCutoffMaxWindow_octaves = 1.0;

struct CutoffOptions {
  LowFrequencyGainMode gain_mode = LowFrequencyGainMode::LowestTone;
  double gain_band_max_Hz = 1.0;  // tones used by BandMean / ZeroHzExtrapolation
  double min_coherence = 0;
};

struct CutoffResult {
  ModalStatus status = ModalStatus::Ok;
  std::string message;
  double low_frequency_gain = 0;
  std::optional<double> cutoff_Hz;  // first frequency where the spline falls to gain/sqrt(2)
                                    // (-3 dB), searched from the end of the gain band (from the
                                    // lowest tone with ZeroHzExtrapolation)
};

CutoffResult ComputeCutoff(const FrfView& frf, const CutoffOptions& options = {});

// ---------------------------------------------------------------- peaks and tracking
struct PeakFindOptions {
  std::optional<FrequencyBand> band;
  double min_prominence_dB = 1.0;  // 20 log10(peak / higher of the two bases)
  double min_coherence = 0;
};

struct Peak {
  double frequency_Hz = 0;        // spline maximum near the tone
  double magnitude = 0;
  double prominence_dB = 0;
  std::size_t tone_index = 0;     // index of the local-maximum tone in the input arrays
  std::optional<double> zeta;     // half-power zeta when both points exist and are separated
};

// Local maxima of the tones (edge tones excluded) with at least the given prominence,
// sorted by frequency.
std::vector<Peak> FindPeaks(const FrfView& frf, const PeakFindOptions& options = {});

struct PointPeaks {
  double speed_rpm = 0;
  std::vector<Peak> peaks;
};

// Which mode to follow: the peak at point_index that is in band (most prominent there; the
// nearest to frequency_Hz if that is also given), or nearest to frequency_Hz within the gate.
struct ModeTarget {
  std::size_t point_index = 0;
  std::optional<double> frequency_Hz;
  std::optional<FrequencyBand> band;
};

struct TrackOptions {
  double max_relative_frequency_change = 0.15;  // gate against the last matched peak
  double zeta_weight = 0.5;                     // weight of |ln(zeta/zeta_ref)| in the cost
};

struct TrackedPeak {
  std::size_t peak_index = 0;  // index into that point's peaks
  Peak peak;
  double cost = 0;             // |ln(f/f_ref)|/ln(1+gate) + zeta_weight |ln(z/z_ref)|
};

// points sorted by speed (non-decreasing). From the seed point, walks up and down in speed;
// at each point picks the gated candidate of least cost against the last matched peak, or
// nothing (std::nullopt) when no candidate is within the gate (the mode disappeared there).
// Throws std::invalid_argument on unsorted points, a bad target, or no seed peak.
std::vector<std::optional<TrackedPeak>> TrackMode(std::span<const PointPeaks> points,
                                                  const ModeTarget& target,
                                                  const TrackOptions& options = {});

}  // namespace ttfit::modal
