// ttfit compare: the model against the measurements of a calibration setup (docs/compare.md).
#include "estimation/diagnosis/compare.hpp"

#include "common/atomic_file.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/modal/modal.hpp"
#include "estimation/signal/frf.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <span>
#include <stdexcept>

namespace ttfit::diagnosis {
namespace {

constexpr double kDbPerNeper = 20.0 / 2.302585092994045684;  // 20/ln(10)
constexpr double kRadToDeg = 180.0 / models::kPi;
const double kInf = std::numeric_limits<double>::infinity();

double WrapDeg(double d) {  // as the fit's phase residual (calibration/problem.cpp)
  d = std::fmod(d + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}

double Db(double mag) { return 20 * std::log10(mag); }

std::string FileName(const std::string& path) { return std::filesystem::path(path).filename().string(); }

// Features of one point's magnitude: the Problem's modal metrics (the fit's fn, zeta,
// anti-resonance) plus the peak level of the same half-power estimate, and fn, zeta and peak
// level of each objective.track mode.
struct ScalarFeatures {
  std::optional<double> fn_Hz, zeta, peak_db, ar_order, ar_depth_db, ar_zeta, cutoff_Hz, lf_gain_db;
};
constexpr int kFeatureCount = 8;  // the members of ScalarFeatures
static_assert(sizeof(ScalarFeatures) == kFeatureCount * sizeof(std::optional<double>),
              "kFeatureCount: one per ScalarFeatures member");
constexpr int kTrackedFeatureCount = 3;  // fn, zeta, peak level per tracked mode
struct Features : ScalarFeatures {
  std::vector<std::optional<double>> tracked;  // kTrackedFeatureCount per objective.track mode
  std::string lowpass_why;                     // why cutoff_Hz / lf_gain_db are missing
};

// fn, zeta and peak level (dB) of the half-power estimate in `band`.
void HalfPowerFeatures(const calibration::PointData& pt, const std::optional<modal::FrequencyBand>& band,
                       std::span<const double> mag, std::optional<double>* out) {
  if (!band) return;
  try {
    modal::HalfPowerOptions o;
    o.band = band;
    const auto hp = modal::ComputeHalfPower(modal::FrfView{pt.frequency_Hz, mag}, o);
    out[0] = hp.fn_Hz;
    if (hp.status == modal::ModalStatus::Ok && hp.zeta) out[1] = hp.zeta;
    if (hp.peak_magnitude > 0) out[2] = 20 * std::log10(hp.peak_magnitude);
  } catch (const std::exception&) {
  }
}

Features FeaturesOf(const calibration::Problem& problem, const calibration::PointData& pt, std::span<const double> mag) {
  Features f;
  f.tracked.resize(kTrackedFeatureCount * pt.tracked_bands.size());
  for (size_t k = 0; k < pt.tracked_bands.size(); ++k) HalfPowerFeatures(pt, pt.tracked_bands[k], mag, &f.tracked[kTrackedFeatureCount * k]);
  const calibration::PointModal m = problem.ModalOf(pt, mag);
  f.fn_Hz = m.fn_Hz;
  f.zeta = m.zeta;
  f.ar_order = m.ar_order;
  f.ar_depth_db = m.ar_depth_db;
  f.ar_zeta = m.ar_zeta;
  f.cutoff_Hz = m.cutoff_Hz;
  f.lf_gain_db = m.lf_gain_db;
  f.lowpass_why = m.lowpass_why;
  if (pt.modal_band) {
    try {
      modal::HalfPowerOptions o;
      o.band = pt.modal_band;
      const auto hp = modal::ComputeHalfPower(modal::FrfView{pt.frequency_Hz, mag}, o);
      if (hp.peak_magnitude > 0) f.peak_db = Db(hp.peak_magnitude);
    } catch (const std::exception&) {
    }
  }
  return f;
}

// Standard errors of the test features from the tones' noise, by a parametric bootstrap: kDraws
// copies of the point whose ln|H_i| each get an independent N(0, rel_i^2) error (tones are
// independent: each is its own record or bin), the features of each copy, their standard
// deviation (std::mt19937_64 seeded by the point's index: deterministic). A first-order
// (linearised) propagation overstates the scatter of a spline maximum badly once the noise is
// larger than the curvature of |H| between two tones (the maximum jumps between tones instead of
// moving along a slope); the draws follow that. A feature missing in more than 10 % of the
// draws, or any tone of infinite sigma (coherence 0), leaves the feature without a std error.
constexpr int kDraws = 200;

Features BootstrapSigmas(const calibration::Problem& problem, const calibration::PointData& pt,
                         const std::vector<double>& rel_sigma, std::uint64_t seed) {
  const size_t n = pt.measured_mag.size();
  std::optional<double> ScalarFeatures::* const members[kFeatureCount] = {
      &ScalarFeatures::fn_Hz,    &ScalarFeatures::zeta,      &ScalarFeatures::peak_db,   &ScalarFeatures::ar_order,
      &ScalarFeatures::ar_depth_db, &ScalarFeatures::ar_zeta, &ScalarFeatures::cutoff_Hz, &ScalarFeatures::lf_gain_db};
  Features out;
  const size_t n_tracked = kTrackedFeatureCount * pt.tracked_bands.size();
  out.tracked.resize(n_tracked);
  for (double s : rel_sigma) {
    if (!std::isfinite(s)) return out;
  }
  // every feature as one list: the scalars, then the tracked modes'
  const size_t n_all = kFeatureCount + n_tracked;
  auto at = [&](Features& f, size_t k) -> std::optional<double>& {
    return k < kFeatureCount ? f.*members[k] : f.tracked[k - kFeatureCount];
  };
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> sum(n_all, 0.0), sum2(n_all, 0.0);
  std::vector<int> count(n_all, 0);
  std::vector<double> mag(n);
  for (int d = 0; d < kDraws; ++d) {
    for (size_t i = 0; i < n; ++i) mag[i] = pt.measured_mag[i] * std::exp(rel_sigma[i] * normal(rng));
    Features f = FeaturesOf(problem, pt, mag);
    for (size_t k = 0; k < n_all; ++k) {
      if (const auto& v = at(f, k)) sum[k] += *v, sum2[k] += *v * *v, ++count[k];
    }
  }
  for (size_t k = 0; k < n_all; ++k) {
    if (count[k] < 2 || count[k] < 0.9 * kDraws) continue;
    const double m = sum[k] / count[k];
    at(out, k) = std::sqrt(std::max(0.0, (sum2[k] - count[k] * m * m) / (count[k] - 1)));
  }
  return out;
}

// fn, zeta, tuning order: relative error in %; levels: difference in dB.
Feature MakeFeature(const std::optional<double>& test, const std::optional<double>& model,
                    const std::optional<double>& test_std, bool relative) {
  Feature f;
  f.test = test;
  f.model = model;
  f.test_std_error = test_std;
  if (test && model) {
    if (relative) {
      if (*test != 0) {
        f.error = 100 * (*model / *test - 1);
        if (test_std) f.error_std_error = 100 * std::abs(*model) * *test_std / (*test * *test);
      }
    } else {
      f.error = *model - *test;
      f.error_std_error = test_std;
    }
  }
  return f;
}

std::string Signed(double v, int digits = 2) { return fmt::format("{:+.{}f}", v, digits); }

std::string Ordinal(int k) { return k == 1 ? "1st" : k == 2 ? "2nd" : fmt::format("{}th", k); }

std::string FeatureLabel(const std::string& feature) {
  // a tracked mode's: "output_shaft.fn_error_pct" -> "output_shaft fn error"
  if (const auto dot = feature.find('.'); dot != std::string::npos) {
    return feature.substr(0, dot) + " " + FeatureLabel(feature.substr(dot + 1));
  }
  if (feature == "fn_error_pct") return "fn error";
  if (feature == "zeta_error_pct") return "ζ error";
  if (feature == "peak_error_db") return "peak level error";
  if (feature == "cutoff_error_pct") return "cut-off error";
  if (feature == "lf_gain_error_db") return "low-frequency gain error";
  if (feature == "speed_ratio_error_pct") return "speed ratio error";
  if (feature == "rms_db") return "rms error";
  return feature;
}

}  // namespace

ToneSigma H1Sigma(double gamma2, int averages) {
  ToneSigma s;
  if (!(gamma2 > 0) || averages < 1) {
    s.relative = s.db = s.phase_deg = kInf;
    return s;
  }
  const double g = std::min(gamma2, 1.0);
  s.relative = std::sqrt((1 - g) / (2.0 * averages * g));
  s.db = kDbPerNeper * s.relative;
  s.phase_deg = kRadToDeg * s.relative;
  return s;
}

CompareOptions CompareOptionsFor(const calibration::CalibConfig& config) {
  CompareOptions o;
  if (config.plan_path.empty()) return o;
  const signal::TestPlan plan = signal::LoadTestPlan(config.plan_path);
  signal::Segmentation seg;
  try {
    seg = signal::ComputeSegmentation(plan.RecordSamples(), plan.fs_Hz, plan.spectral);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: plan: {}: {}", config.source, config.plan_path, e.what()));
  }
  o.averages = static_cast<int>(seg.n_blocks);
  o.bin_Hz = seg.bin_Hz;
  o.averages_source = fmt::format("{}: {:g} s records in {} blocks of {:g} s at {:g} % overlap", FileName(config.plan_path),
                                  plan.record_s, seg.n_blocks, static_cast<double>(seg.block_length) / plan.fs_Hz,
                                  100 * plan.spectral.overlap);
  o.bin_source = fmt::format("{}: bin {:g} Hz", FileName(config.plan_path), seg.bin_Hz);
  return o;
}

Trend FitTrend(const std::string& feature, const std::string& unit, const std::vector<double>& x,
               const std::vector<double>& y, const std::vector<std::optional<double>>& y_std, TrendAxis axis) {
  Trend tr;
  tr.feature = feature;
  tr.unit = unit;
  tr.axis = axis == TrendAxis::SpeedRatio ? "speed_ratio" : "speed_rpm";
  tr.points = static_cast<int>(y.size());
  tr.classification = "constant";
  const size_t n = y.size();
  if (n == 0) return tr;
  // the slope per step of the axis: 1000 rpm, or 0.1 of speed ratio
  const double step = axis == TrendAxis::SpeedRatio ? 0.1 : 1000.0;
  auto at = [&](double v) { return axis == TrendAxis::SpeedRatio ? fmt::format("SR {:.2f}", v) : fmt::format("{:g} rpm", v); };
  const std::string per = axis == TrendAxis::SpeedRatio ? "0.1 SR" : "1000 rpm";
  tr.x_lo = *std::min_element(x.begin(), x.end());
  tr.x_hi = *std::max_element(x.begin(), x.end());
  double xm = 0, ym = 0;
  for (size_t i = 0; i < n; ++i) xm += x[i] / step, ym += y[i];
  xm /= static_cast<double>(n), ym /= static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double dx = x[i] / step - xm;
    sxx += dx * dx;
    sxy += dx * (y[i] - ym);
  }
  const double b = sxx > 0 ? sxy / sxx : 0;
  tr.slope = b;
  tr.intercept = ym - b * xm;
  if (n >= 3 && sxx > 0) {
    double rss = 0, ymax = 0;
    for (size_t i = 0; i < n; ++i) {
      const double e = y[i] - (tr.intercept + b * x[i] / step);
      rss += e * e;
      ymax = std::max(ymax, std::abs(y[i]));
    }
    double se = std::sqrt(rss / static_cast<double>(n - 2) / sxx);
    // the values' own standard errors bound the slope's from below
    bool all = y_std.size() == n;
    double vm = 0;
    for (size_t i = 0; all && i < n; ++i) {
      if (!y_std[i] || !std::isfinite(*y_std[i])) {
        all = false;
        break;
      }
      const double w = (x[i] / step - xm) / sxx;
      vm += w * w * *y_std[i] * *y_std[i];
    }
    if (all) se = std::max(se, std::sqrt(vm));
    // numerical resolution of the feature estimates (spline maximum, bisection to 1e-13)
    se = std::max(se, 1e-9 * std::max(1.0, ymax));
    tr.slope_std_error = se;
    tr.t = b / se;
    if (std::abs(*tr.t) > kTrendT && tr.points >= kTrendMinPoints) tr.classification = b > 0 ? "rising" : "falling";
  }
  tr.value_lo = tr.intercept + b * tr.x_lo / step;
  tr.value_hi = tr.intercept + b * tr.x_hi / step;
  const int digits = unit == "%" ? 1 : 2;
  tr.sentence = fmt::format("{} {} {} at {} → {} {} at {}, {}", FeatureLabel(feature), Signed(tr.value_lo, digits), unit,
                            at(tr.x_lo), Signed(tr.value_hi, digits), unit, at(tr.x_hi), tr.classification);
  if (tr.slope_std_error) {
    tr.sentence += fmt::format(" (slope {} ± {:.2g} {}/{}, t = {:.1f})", Signed(b, digits + 1), *tr.slope_std_error, unit, per,
                               *tr.t);
  } else {
    tr.sentence += fmt::format(" ({} point{}: no trend)", n, n == 1 ? "" : "s");
  }
  return tr;
}

Comparison Compare(const calibration::Problem& problem, const std::vector<double>& full, const CompareOptions& options,
                   const calibration::Problem* calib) {
  if (!calib) calib = &problem;
  const auto& cfg = problem.config();
  const bool has_converter = std::any_of(problem.model().network->elements.begin(), problem.model().network->elements.end(),
                                         [](const auto& e) {
                                           const auto names = e->SignalNames();
                                           return std::find(names.begin(), names.end(), "speed_ratio") != names.end();
                                         });
  const auto& ccfg = calib->config();
  Comparison c;
  c.calib = ccfg.source;
  c.model = cfg.model_path;
  c.dataset = cfg.dataset_path;
  c.mode = cfg.mode == calibration::EvalMode::Time ? "time" : "linear";
  c.averages = options.averages;
  c.averages_source = options.averages_source;
  c.bin_source = options.bin_source;
  c.targets = ccfg.targets;
  c.bands = cfg.bands;
  c.mode_band = cfg.objective.mode_band;
  c.track = cfg.objective.track;
  c.antiresonance_band = cfg.objective.antiresonance_band;
  c.antiresonance_in_orders = cfg.objective.antiresonance_in_orders;
  c.lowpass_gain_below_Hz = cfg.objective.lowpass_gain_below_Hz;
  c.has_coherence = !problem.points().empty();
  for (const auto& pt : problem.points()) c.has_coherence = c.has_coherence && pt.has_coherence;

  double sum_db = 0, sum_sig = 0;
  size_t n_db = 0, n_sig = 0;
  for (size_t p = 0; p < problem.points().size(); ++p) {
    const calibration::PointData& pt = problem.points()[p];
    models::Ttfrf t;
    try {
      t = problem.ModelTtfrf(full, static_cast<int>(p));
    } catch (const std::invalid_argument&) {
      throw;
    } catch (const std::exception& e) {
      throw std::runtime_error(
          fmt::format("{}: the model cannot be evaluated: point '{}' ({:g} rpm): {}", cfg.source, pt.id, pt.speed_rpm, e.what()));
    }
    const size_t n = pt.frequency_Hz.size();
    for (size_t i = 0; i < n; ++i) {
      if (!(t.magnitude[i] > 0) || !std::isfinite(t.magnitude[i])) {
        throw std::runtime_error(fmt::format("{}: the model cannot be evaluated: point '{}' ({:g} rpm): TTFRF magnitude {:g} at {:g} Hz",
                                             cfg.source, pt.id, pt.speed_rpm, t.magnitude[i], pt.frequency_Hz[i]));
      }
    }
    PointComparison pc;
    pc.id = pt.id;
    pc.speed_rpm = pt.speed_rpm;
    double bin = kInf;
    if (options.bin_Hz) {
      bin = *options.bin_Hz;
    } else {
      for (size_t i = 1; i < n; ++i) bin = std::min(bin, pt.frequency_Hz[i] - pt.frequency_Hz[i - 1]);
    }
    std::vector<double> rel_sigma(n, 0.0);
    double s_db = 0, s_sig = 0;
    size_t k_sig = 0;
    for (size_t i = 0; i < n; ++i) {
      ToneComparison tc;
      tc.frequency_Hz = pt.frequency_Hz[i];
      tc.measured_db = pt.measured_db[i];
      tc.model_db = Db(t.magnitude[i]);
      tc.residual_db = tc.model_db - tc.measured_db;
      if (pt.has_phase && i < t.phase_deg.size()) {
        tc.measured_phase_deg = pt.phase_deg[i];
        tc.model_phase_deg = t.phase_deg[i];
        tc.residual_phase_deg = WrapDeg(t.phase_deg[i] - pt.phase_deg[i]);
      }
      if (pt.has_coherence) {
        const double g2 = pt.sqrt_coherence[i] * pt.sqrt_coherence[i];
        tc.coherence = g2;
        tc.low_coherence = g2 < kLowCoherence;
        pc.low_coherence_tones += tc.low_coherence ? 1 : 0;
        const ToneSigma s = H1Sigma(g2, options.averages);
        rel_sigma[i] = s.relative;
        if (std::isfinite(s.db)) {
          tc.sigma_db = s.db;
          tc.sigma_phase_deg = s.phase_deg;
          if (s.db > 0) tc.residual_sigmas = tc.residual_db / s.db;
          if (s.phase_deg > 0 && tc.residual_phase_deg) tc.phase_residual_sigmas = *tc.residual_phase_deg / s.phase_deg;
        }
      }
      if (pt.speed_rpm != 0 && std::isfinite(bin)) {
        for (int k = 1; k <= 2 && tc.engine_order == 0; ++k) {
          if (std::abs(tc.frequency_Hz - k * std::abs(pt.speed_rpm) / 60) <= bin * (1 + 1e-9)) tc.engine_order = k;
        }
      }
      s_db += tc.residual_db * tc.residual_db;
      if (tc.residual_sigmas) s_sig += *tc.residual_sigmas * *tc.residual_sigmas, ++k_sig;
      pc.tones.push_back(tc);
    }
    pc.rms_db = n ? std::sqrt(s_db / static_cast<double>(n)) : 0;
    if (k_sig) pc.rms_sigmas = std::sqrt(s_sig / static_cast<double>(k_sig));
    sum_db += s_db, n_db += n, sum_sig += s_sig, n_sig += k_sig;

    // features of test (the Problem's cached ones) and model, std errors from the tones' sigmas
    const Features model_f = FeaturesOf(problem, pt, t.magnitude);
    const Features test_f = FeaturesOf(problem, pt, pt.measured_mag);
    Features test_se;
    if (pt.has_coherence) test_se = BootstrapSigmas(problem, pt, rel_sigma, p + 1);
    pc.fn_Hz = MakeFeature(pt.fn_test_Hz, model_f.fn_Hz, test_se.fn_Hz, true);
    pc.zeta = MakeFeature(pt.zeta_test, model_f.zeta, test_se.zeta, true);
    pc.peak_db = MakeFeature(test_f.peak_db, model_f.peak_db, test_se.peak_db, false);
    for (size_t k = 0; k < cfg.objective.track.size(); ++k) {
      TrackedModeComparison m;
      m.name = cfg.objective.track[k].name;
      m.band = pt.tracked_bands[k];
      const size_t i = kTrackedFeatureCount * k;
      auto se = [&](size_t j) { return j < test_se.tracked.size() ? test_se.tracked[j] : std::nullopt; };
      m.fn_Hz = MakeFeature(test_f.tracked[i], model_f.tracked[i], se(i), true);
      m.zeta = MakeFeature(test_f.tracked[i + 1], model_f.tracked[i + 1], se(i + 1), true);
      m.peak_db = MakeFeature(test_f.tracked[i + 2], model_f.tracked[i + 2], se(i + 2), false);
      pc.modes.push_back(std::move(m));
    }
    if (cfg.objective.antiresonance_band) {
      pc.ar_order = MakeFeature(pt.ar_order_test, model_f.ar_order, test_se.ar_order, true);
      pc.ar_depth_db = MakeFeature(pt.ar_depth_db_test, model_f.ar_depth_db, test_se.ar_depth_db, false);
      pc.ar_zeta = MakeFeature(test_f.ar_zeta, model_f.ar_zeta, test_se.ar_zeta, true);
      // the CPA's damping by eq. 5.7 from the test's notch, beside the model's
      const NotchReading test_notch{test_f.ar_order, test_f.ar_zeta, test_se.ar_order, test_se.ar_zeta};
      const NotchReading model_notch{model_f.ar_order, model_f.ar_zeta, std::nullopt, std::nullopt};
      try {
        pc.cpa_damping = EstimateCpaDamping(*problem.model().network, full, pt.op, pt.speed_rpm, test_notch, model_notch,
                                            pt.frequency_Hz, pt.has_phase ? std::span<const double>(pt.phase_deg)
                                                                          : std::span<const double>());
      } catch (const std::exception& e) {
        c.flags.push_back({"cpa_damping_unavailable", pc.id, std::nullopt, "",
                           fmt::format("{}: eq. 5.7's CPA damping could not be read: {}", pc.id, e.what())});
      }
    }
    if (cfg.objective.lowpass_gain_below_Hz) {
      pc.cutoff_Hz = MakeFeature(pt.cutoff_test_Hz, model_f.cutoff_Hz, test_se.cutoff_Hz, true);
      pc.lf_gain_db = MakeFeature(pt.lf_gain_db_test, model_f.lf_gain_db, test_se.lf_gain_db, false);
      // an open-clutch point whose cut-off one side lacks (a plateau at the level, a cut-off
      // beyond the tones): say why, so an empty column reads as the curve's doing
      if (pt.op.clutch_open && pt.cutoff_test_Hz.has_value() != model_f.cutoff_Hz.has_value()) {
        const bool test_side = !pt.cutoff_test_Hz;
        c.flags.push_back({"cutoff_unavailable", pc.id, std::nullopt, "",
                           fmt::format("{}: no cut-off in the {} ({}), so none is compared: {}", pc.id,
                                       test_side ? "test" : "model",
                                       test_side ? fmt::format("the model's: {:.3g} Hz", *model_f.cutoff_Hz)
                                                 : fmt::format("the test's: {:.3g} Hz", *pt.cutoff_test_Hz),
                                       test_side ? pt.lowpass_why_test : model_f.lowpass_why)});
      }
    }
    // an open converter's speed ratio (the first converter's, in network order): the model's
    // steady state against the dataset's
    if (has_converter || pt.speed_ratio_test) {
      std::optional<double> model_sr;
      try {
        const models::Assembly a(*problem.model().network, full, pt.op);
        const auto sr = a.SteadySignal("speed_ratio");
        if (!sr.empty()) model_sr = sr.front().second;
      } catch (const std::exception&) {
        // the point's TTFRF above was evaluated with the same model: this does not fail alone
      }
      if (model_sr || pt.speed_ratio_test) pc.speed_ratio = MakeFeature(pt.speed_ratio_test, model_sr, std::nullopt, true);
    }
    if (pc.fn_Hz.error) pc.fn_pass = std::abs(*pc.fn_Hz.error) <= c.targets.fn_pct;
    if (pc.zeta.error) pc.zeta_pass = std::abs(*pc.zeta.error) <= c.targets.zeta_pct;

    // ---- flags of what is not the model's fault
    std::vector<double> sig;
    for (const auto& tc : pc.tones) {
      if (tc.sigma_db) sig.push_back(*tc.sigma_db);
    }
    std::optional<double> median_sigma;
    if (!sig.empty()) {
      std::nth_element(sig.begin(), sig.begin() + static_cast<long>(sig.size() / 2), sig.end());
      median_sigma = sig[sig.size() / 2];
    }
    for (const auto& tc : pc.tones) {
      if (tc.engine_order == 0 || !tc.coherence) continue;
      const bool low_here = median_sigma && *median_sigma > 0 &&
                            (!tc.sigma_db || *tc.sigma_db > kImbalanceSigmaRatio * *median_sigma);
      if (!tc.low_coherence && !low_here) continue;
      c.flags.push_back({"imbalance_line", pc.id, tc.frequency_Hz, "",
                         fmt::format("{}: tone {:g} Hz (coherence {:.4g}{}) lies within one bin ({:.3g} Hz) of the {} engine "
                                     "order {:.4g} Hz: an imbalance line, not the model",
                                     pc.id, tc.frequency_Hz, *tc.coherence,
                                     tc.sigma_db && median_sigma
                                         ? fmt::format(", sigma {:.2g} dB = {:.1f} x the point's median", *tc.sigma_db,
                                                       *tc.sigma_db / *median_sigma)
                                         : std::string(),
                                     bin, Ordinal(tc.engine_order), tc.engine_order * std::abs(pc.speed_rpm) / 60)});
    }
    if (pc.low_coherence_tones > 0) {
      const auto lowest = std::min_element(pc.tones.begin(), pc.tones.end(), [](const auto& a, const auto& b) {
        return *a.coherence < *b.coherence;
      });
      c.flags.push_back({"low_coherence", pc.id, lowest->frequency_Hz, "",
                         fmt::format("{}: {} tone{} with coherence below {:g} (lowest {:.2f} at {:g} Hz): their residuals say "
                                     "little about the model",
                                     pc.id, pc.low_coherence_tones, pc.low_coherence_tones == 1 ? "" : "s", kLowCoherence,
                                     *lowest->coherence, lowest->frequency_Hz)});
    }
    struct Edge {
      double f;
      std::string what;
    };
    std::vector<Edge> edges;
    if (cfg.bands.empty()) {
      edges.push_back({pt.frequency_Hz.front(), "the lowest tone"});
      edges.push_back({pt.frequency_Hz.back(), "the highest tone"});
    }
    for (const auto& b : cfg.bands) {
      edges.push_back({b.lo_Hz, "bands"});
      edges.push_back({b.hi_Hz, "bands"});
    }
    if (cfg.objective.mode_band) {
      edges.push_back({cfg.objective.mode_band->lo_Hz, "mode_band"});
      edges.push_back({cfg.objective.mode_band->hi_Hz, "mode_band"});
    }
    for (const auto& [which, fn] : {std::pair<const char*, std::optional<double>>{"test", pc.fn_Hz.test},
                                    std::pair<const char*, std::optional<double>>{"model", pc.fn_Hz.model}}) {
      if (!fn) continue;
      for (const auto& e : edges) {
        if (std::abs(*fn - e.f) <= kBandEdgeFraction * e.f) {
          c.flags.push_back({"mode_at_band_edge", pc.id, *fn, "",
                             fmt::format("{}: the {} mode at {:.4g} Hz lies within {:g} % of the edge {:g} Hz ({}): its "
                                         "half-power points may be cut off",
                                         pc.id, which, *fn, 100 * kBandEdgeFraction, e.f, e.what)});
          break;
        }
      }
    }
    c.points.push_back(std::move(pc));
  }
  c.rms_db = n_db ? std::sqrt(sum_db / static_cast<double>(n_db)) : 0;
  if (n_sig) c.rms_sigmas = std::sqrt(sum_sig / static_cast<double>(n_sig));

  // ---- trends over speed
  {
    struct Series {
      std::string name;
      const char* unit;
      std::function<std::pair<std::optional<double>, std::optional<double>>(const PointComparison&)> get;
    };
    std::vector<Series> series = {
        {"fn_error_pct", "%", [](const PointComparison& p) { return std::pair{p.fn_Hz.error, p.fn_Hz.error_std_error}; }},
        {"zeta_error_pct", "%", [](const PointComparison& p) { return std::pair{p.zeta.error, p.zeta.error_std_error}; }},
        {"peak_error_db", "dB", [](const PointComparison& p) { return std::pair{p.peak_db.error, p.peak_db.error_std_error}; }},
        {"cutoff_error_pct", "%",
         [](const PointComparison& p) { return std::pair{p.cutoff_Hz.error, p.cutoff_Hz.error_std_error}; }},
        {"lf_gain_error_db", "dB",
         [](const PointComparison& p) { return std::pair{p.lf_gain_db.error, p.lf_gain_db.error_std_error}; }},
        {"speed_ratio_error_pct", "%",
         [](const PointComparison& p) { return std::pair{p.speed_ratio.error, p.speed_ratio.error_std_error}; }},
        {"rms_db", "dB",
         [](const PointComparison& p) { return std::pair{std::optional<double>(p.rms_db), std::optional<double>()}; }},
    };
    // objective.track's modes: "<name>.fn_error_pct", ...
    for (size_t k = 0; k < cfg.objective.track.size(); ++k) {
      const std::string& name = cfg.objective.track[k].name;
      series.push_back({name + ".fn_error_pct", "%", [k](const PointComparison& p) {
                          return std::pair{p.modes[k].fn_Hz.error, p.modes[k].fn_Hz.error_std_error};
                        }});
      series.push_back({name + ".zeta_error_pct", "%", [k](const PointComparison& p) {
                          return std::pair{p.modes[k].zeta.error, p.modes[k].zeta.error_std_error};
                        }});
      series.push_back({name + ".peak_error_db", "dB", [k](const PointComparison& p) {
                          return std::pair{p.modes[k].peak_db.error, p.modes[k].peak_db.error_std_error};
                        }});
    }
    // over speed always; over the model's SR too when every point has one (an open converter)
    const bool by_sr = !c.points.empty() && std::all_of(c.points.begin(), c.points.end(),
                                                        [](const PointComparison& p) { return p.speed_ratio.model.has_value(); });
    for (const TrendAxis axis : {TrendAxis::Speed, TrendAxis::SpeedRatio}) {
      if (axis == TrendAxis::SpeedRatio && !by_sr) continue;
      for (const auto& s : series) {
        std::vector<double> x, y;
        std::vector<std::optional<double>> sd;
        for (const auto& p : c.points) {
          const auto [v, e] = s.get(p);
          if (!v) continue;
          x.push_back(axis == TrendAxis::SpeedRatio ? *p.speed_ratio.model : p.speed_rpm);
          y.push_back(*v);
          sd.push_back(e);
        }
        if (y.empty()) continue;
        (axis == TrendAxis::SpeedRatio ? c.sr_trends : c.trends)
            .push_back(FitTrend(s.name, s.unit, x, y, s.name == "rms_db" ? std::vector<std::optional<double>>{} : sd, axis));
      }
    }
  }

  // ---- fitted values far from their prior or initial
  const auto& ps = problem.model().parameters;
  for (const auto& fp : calib->parameters()) {
    std::optional<int> idx = calib == &problem ? std::optional<int>(fp.index) : ps.Find(fp.name);
    if (!idx || static_cast<size_t>(*idx) >= full.size()) continue;
    const double v = full[static_cast<size_t>(*idx)];
    auto user = [&](double si) { return fp.user_unit.empty() ? si : models::FromSi(si, fp.user_unit, fp.quantity); };
    const std::string unit = fp.user_unit.empty() ? "" : " " + fp.user_unit;
    ParameterValue pv;
    pv.name = fp.name;
    pv.unit = fp.user_unit;
    pv.value_si = v;
    pv.value = user(v);
    const calibration::ParameterConfig* pcfg = nullptr;
    for (const auto& q : ccfg.parameters) {
      if (q.path == fp.name) pcfg = &q;
    }
    const bool initial_stated = pcfg && !pcfg->initial.empty();
    if (initial_stated) pv.initial = user(fp.initial_si);
    if (fp.prior_mean_si && fp.prior_sigma_si) {
      pv.prior_mean = user(*fp.prior_mean_si);
      pv.prior_sigma = std::abs(user(*fp.prior_mean_si + *fp.prior_sigma_si) - user(*fp.prior_mean_si));
      const double z = (v - *fp.prior_mean_si) / *fp.prior_sigma_si;
      if (std::abs(z) > kPriorSigmas) {
        c.flags.push_back({"far_from_prior", "", std::nullopt, fp.name,
                           fmt::format("{} = {:.4g}{} is {:.1f} prior sigmas from its prior {:.4g} ± {:.4g}{}: the data pull it "
                                       "away from what the hardware is known to be, or another effect is missing",
                                       fp.name, pv.value, unit, std::abs(z), *pv.prior_mean, *pv.prior_sigma, unit)});
      }
    } else if (initial_stated && fp.initial_si != 0) {
      const double ratio = v / fp.initial_si;
      if (!(ratio <= kInitialFactor && ratio >= 1 / kInitialFactor)) {
        c.flags.push_back({"far_from_initial", "", std::nullopt, fp.name,
                           fmt::format("{} = {:.4g}{} is {:.3g} x its stated initial {:.4g}{} (beyond a factor {:g}): "
                                       "check the value, or another effect is absorbed here",
                                       fp.name, pv.value, unit, ratio, *pv.initial, unit, kInitialFactor)});
      }
    }
    c.parameters.push_back(pv);
  }

  // ---- worst frequency regions: runs of same-sign residuals, by their share of chi^2
  std::vector<Region> regions;
  for (const auto& p : c.points) {
    size_t i = 0;
    while (i < p.tones.size()) {
      size_t j = i;
      const bool pos = p.tones[i].residual_db >= 0;
      Region r;
      r.point = p.id;
      r.speed_rpm = p.speed_rpm;
      r.f_lo_Hz = p.tones[i].frequency_Hz;
      double sum_db_r = 0, sum_sig_r = 0;
      int n_sig_r = 0;
      while (j < p.tones.size() && (p.tones[j].residual_db >= 0) == pos) {
        const auto& tc = p.tones[j];
        sum_db_r += tc.residual_db;
        if (tc.residual_sigmas) {
          sum_sig_r += *tc.residual_sigmas;
          ++n_sig_r;
          r.score += *tc.residual_sigmas * *tc.residual_sigmas;
        } else if (!c.has_coherence) {
          r.score += tc.residual_db * tc.residual_db;
        }
        r.f_hi_Hz = tc.frequency_Hz;
        ++j;
      }
      r.tones = static_cast<int>(j - i);
      r.mean_residual_db = sum_db_r / r.tones;
      if (n_sig_r) r.mean_residual_sigmas = sum_sig_r / n_sig_r;
      regions.push_back(r);
      i = j;
    }
  }
  std::stable_sort(regions.begin(), regions.end(), [](const Region& a, const Region& b) { return a.score > b.score; });
  if (regions.size() > 3) regions.resize(3);
  c.worst_regions = std::move(regions);
  return c;
}

namespace {

using nlohmann::ordered_json;

ordered_json Opt(const std::optional<double>& v) { return v && std::isfinite(*v) ? ordered_json(*v) : ordered_json(); }
ordered_json Num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); }

ordered_json FeatureJson(const Feature& f, const char* unit, const char* error_unit) {
  ordered_json j;
  j["unit"] = unit;
  j["error_unit"] = error_unit;
  j["test"] = Opt(f.test);
  j["model"] = Opt(f.model);
  j["error"] = Opt(f.error);
  j["test_std_error"] = Opt(f.test_std_error);
  j["error_std_error"] = Opt(f.error_std_error);
  return j;
}

ordered_json Band(const std::optional<modal::FrequencyBand>& b) {
  return b ? ordered_json::array({b->lo_Hz, b->hi_Hz}) : ordered_json();
}

ordered_json OptBool(const std::optional<bool>& b) { return b ? ordered_json(*b) : ordered_json(); }

std::string Cell(const std::optional<double>& v) { return v && std::isfinite(*v) ? fmt::format("{:.10g}", *v) : std::string(); }

std::string CsvText(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos && (s.empty() || s[0] != '#')) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string Pct(const std::optional<double>& v, int w) {
  return v ? fmt::format("{:>{}}", fmt::format("{:+.1f}", *v), w) : fmt::format("{:>{}}", "—", w);
}

}  // namespace

std::string CompareJson(const Comparison& c) {
  ordered_json j;
  j["format"] = "ttfit-compare";
  j["version"] = 1;
  j["calib"] = c.calib;
  j["model"] = c.model;
  j["dataset"] = c.dataset;
  j["mode"] = c.mode;
  j["has_coherence"] = c.has_coherence;
  j["sigma"] = {{"formula", "sigma_rel = sqrt((1 - coherence) / (2 n_d coherence)); sigma_db = 20/ln(10) sigma_rel; "
                            "sigma_phase_rad = sigma_rel (H1, Bendat & Piersol)"},
                {"n_d", c.averages},
                {"n_d_source", c.averages_source},
                {"bin_source", c.bin_source},
                {"low_coherence", kLowCoherence}};
  j["targets"] = {{"fn_pct", c.targets.fn_pct}, {"zeta_pct", c.targets.zeta_pct}};
  ordered_json bands = ordered_json::array();
  for (const auto& b : c.bands) bands.push_back({b.lo_Hz, b.hi_Hz});
  j["bands_Hz"] = bands;
  j["mode_band_Hz"] = Band(c.mode_band);
  ordered_json track = ordered_json::object();
  for (const auto& t : c.track) track[t.name] = {t.band.lo_Hz, t.band.hi_Hz};
  j["track_Hz"] = track;
  j["antiresonance_band_Hz"] = c.antiresonance_in_orders ? ordered_json() : Band(c.antiresonance_band);
  j["antiresonance_band_orders"] = c.antiresonance_in_orders ? Band(c.antiresonance_band) : ordered_json();
  j["lowpass_gain_below_Hz"] = Opt(c.lowpass_gain_below_Hz);
  j["rms_db"] = Num(c.rms_db);
  j["rms_sigmas"] = Opt(c.rms_sigmas);
  ordered_json params = ordered_json::array();
  for (const auto& p : c.parameters) {
    params.push_back({{"name", p.name},
                      {"unit", p.unit},
                      {"value", Num(p.value)},
                      {"value_si", Num(p.value_si)},
                      {"prior_mean", Opt(p.prior_mean)},
                      {"prior_sigma", Opt(p.prior_sigma)},
                      {"initial", Opt(p.initial)}});
  }
  j["parameters"] = params;
  ordered_json points = ordered_json::array();
  for (const auto& p : c.points) {
    ordered_json jp;
    jp["point"] = p.id;
    jp["speed_rpm"] = p.speed_rpm;
    jp["speed_rad_s"] = p.speed_rpm * models::kRpmToRadPerS;
    jp["rms_db"] = Num(p.rms_db);
    jp["rms_sigmas"] = Opt(p.rms_sigmas);
    jp["low_coherence_tones"] = p.low_coherence_tones;
    jp["fn"] = FeatureJson(p.fn_Hz, "Hz", "%");
    jp["zeta"] = FeatureJson(p.zeta, "", "%");
    jp["peak"] = FeatureJson(p.peak_db, "dB", "dB");
    if (!c.track.empty()) {
      ordered_json modes = ordered_json::array();
      for (const auto& m : p.modes) {
        modes.push_back({{"name", m.name},
                         {"band_Hz", Band(m.band)},
                         {"fn", FeatureJson(m.fn_Hz, "Hz", "%")},
                         {"zeta", FeatureJson(m.zeta, "", "%")},
                         {"peak", FeatureJson(m.peak_db, "dB", "dB")}});
      }
      jp["tracked_modes"] = modes;
    }
    if (c.antiresonance_band) {
      jp["antiresonance_order"] = FeatureJson(p.ar_order, p.speed_rpm > 0 ? "order" : "Hz", "%");
      jp["antiresonance_depth"] = FeatureJson(p.ar_depth_db, "dB", "dB");
      jp["antiresonance_zeta"] = FeatureJson(p.ar_zeta, "", "%");
      ordered_json cpa = ordered_json::array();
      for (const auto& e : p.cpa_damping) {
        ordered_json near = ordered_json::array();
        for (double f : e.near_modes_Hz) near.push_back(Num(f));
        cpa.push_back({{"element", e.element},
                       {"host_speed_rpm", Num(e.host_speed_rpm)},
                       {"unit", "Nm s/rad"},
                       {"model_damping", Num(e.model_damping)},
                       {"test_order", Opt(e.test.order)},
                       {"test_zeta", Opt(e.test.zeta)},
                       {"test_zeta_std_error", Opt(e.test.zeta_std_error)},
                       {"model_order", Opt(e.model.order)},
                       {"model_zeta", Opt(e.model.zeta)},
                       {"eq57_test", Opt(e.eq57_test)},
                       {"eq57_test_std_error", Opt(e.eq57_test_std_error)},
                       {"eq57_model", Opt(e.eq57_model)},
                       {"bias_pct", Opt(e.bias_pct)},
                       {"eq57_corrected", Opt(e.eq57_corrected)},
                       {"disagreement_pct", Opt(e.disagreement_pct)},
                       {"near_modes_Hz", near},
                       {"single_dof", e.single_dof},
                       {"sentence", e.sentence},
                       {"max_swing_order_model", Opt(e.max_swing_order_model)},
                       {"phase_extremum_order_model", Opt(e.phase_extremum_order_model)},
                       {"phase_extremum_order_test", Opt(e.phase_extremum_order_test)}});
      }
      jp["cpa_damping"] = cpa;
    }
    if (c.lowpass_gain_below_Hz) {
      jp["cutoff"] = FeatureJson(p.cutoff_Hz, "Hz", "%");
      jp["low_frequency_gain"] = FeatureJson(p.lf_gain_db, "dB", "dB");
    }
    if (p.speed_ratio.test || p.speed_ratio.model) jp["speed_ratio"] = FeatureJson(p.speed_ratio, "", "%");
    jp["fn_pass"] = OptBool(p.fn_pass);
    jp["zeta_pass"] = OptBool(p.zeta_pass);
    ordered_json tones = ordered_json::array();
    for (const auto& t : p.tones) {
      tones.push_back({{"frequency_Hz", t.frequency_Hz},
                       {"measured_db", Num(t.measured_db)},
                       {"model_db", Num(t.model_db)},
                       {"residual_db", Num(t.residual_db)},
                       {"sigma_db", Opt(t.sigma_db)},
                       {"residual_sigmas", Opt(t.residual_sigmas)},
                       {"measured_phase_deg", Opt(t.measured_phase_deg)},
                       {"model_phase_deg", Opt(t.model_phase_deg)},
                       {"residual_phase_deg", Opt(t.residual_phase_deg)},
                       {"sigma_phase_deg", Opt(t.sigma_phase_deg)},
                       {"phase_residual_sigmas", Opt(t.phase_residual_sigmas)},
                       {"coherence", Opt(t.coherence)},
                       {"low_coherence", t.low_coherence},
                       {"engine_order", t.engine_order}});
    }
    jp["tones"] = tones;
    points.push_back(jp);
  }
  j["points"] = points;
  auto trend_list = [&](const std::vector<Trend>& list, bool sr) {
    ordered_json out = ordered_json::array();
    for (const auto& t : list) {
      out.push_back({{"feature", t.feature},
                     {"unit", t.unit},
                     {"points", t.points},
                     {"intercept", Num(t.intercept)},
                     {sr ? "slope_per_0.1_sr" : "slope_per_1000rpm", Num(t.slope)},
                     {sr ? "slope_std_error_per_0.1_sr" : "slope_std_error_per_1000rpm", Opt(t.slope_std_error)},
                     {"t", Opt(t.t)},
                     {"classification", t.classification},
                     {sr ? "sr_lo" : "speed_lo_rpm", t.x_lo},
                     {sr ? "sr_hi" : "speed_hi_rpm", t.x_hi},
                     {"value_lo", Num(t.value_lo)},
                     {"value_hi", Num(t.value_hi)},
                     {"sentence", t.sentence}});
    }
    return out;
  };
  j["trends"] = trend_list(c.trends, false);
  j["trends_over_speed_ratio"] = trend_list(c.sr_trends, true);
  ordered_json flags = ordered_json::array();
  for (const auto& f : c.flags) {
    flags.push_back({{"kind", f.kind},
                     {"point", f.point},
                     {"frequency_Hz", Opt(f.frequency_Hz)},
                     {"parameter", f.parameter},
                     {"sentence", f.sentence}});
  }
  j["flags"] = flags;
  ordered_json regions = ordered_json::array();
  for (const auto& r : c.worst_regions) {
    regions.push_back({{"point", r.point},
                       {"speed_rpm", r.speed_rpm},
                       {"f_lo_Hz", r.f_lo_Hz},
                       {"f_hi_Hz", r.f_hi_Hz},
                       {"tones", r.tones},
                       {"mean_residual_db", Num(r.mean_residual_db)},
                       {"mean_residual_sigmas", Opt(r.mean_residual_sigmas)},
                       {"score", Num(r.score)}});
  }
  j["worst_regions"] = regions;
  return j.dump(2) + "\n";
}

std::string ResidualsCsv(const Comparison& c) {
  std::string s =
      "point,speed_rpm,frequency_Hz,measured_db,model_db,residual_db,sigma_db,residual_sigmas,measured_phase_deg,"
      "model_phase_deg,residual_phase_deg,sigma_phase_deg,phase_residual_sigmas,coherence,low_coherence,engine_order\n";
  for (const auto& p : c.points) {
    for (const auto& t : p.tones) {
      s += fmt::format("{},{:.10g},{:.10g},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", CsvText(p.id), p.speed_rpm, t.frequency_Hz,
                       Cell(t.measured_db), Cell(t.model_db), Cell(t.residual_db), Cell(t.sigma_db), Cell(t.residual_sigmas),
                       Cell(t.measured_phase_deg), Cell(t.model_phase_deg), Cell(t.residual_phase_deg), Cell(t.sigma_phase_deg),
                       Cell(t.phase_residual_sigmas), Cell(t.coherence), t.low_coherence ? 1 : 0, t.engine_order);
    }
  }
  return s;
}

std::string FormatCompareSummary(const Comparison& c) {
  std::string bands;
  for (const auto& b : c.bands) bands += fmt::format("{}{:g}-{:g} Hz", bands.empty() ? "" : ", ", b.lo_Hz, b.hi_Hz);
  if (bands.empty()) bands = "all tones";
  std::string s = fmt::format("compare: {} against {} ({}), {} point{}, {}, {} model\n", FileName(c.model), FileName(c.dataset),
                              c.calib.empty() ? std::string("no CALIB") : FileName(c.calib), c.points.size(),
                              c.points.size() == 1 ? "" : "s", bands, c.mode);
  const bool ar = c.antiresonance_band.has_value();
  const bool lp = c.lowpass_gain_below_Hz.has_value();
  const bool sr = std::any_of(c.points.begin(), c.points.end(), [](const auto& p) { return p.speed_ratio.model || p.speed_ratio.test; });
  s += fmt::format("  {:<10} {:>9}{} {:>7} {:>8} {:>9} {:>9} {:>8}{}{}  targets fn {:g} %, ζ {:g} %\n", "point", "speed",
                   sr ? fmt::format(" {:>13}", "SR test/model") : "", "rms dB", c.has_coherence ? "rms σ" : "", "fn err %",
                   "ζ err %", "peak dB", ar ? fmt::format(" {:>11}", "AR order %") : "",
                   lp ? fmt::format(" {:>11} {:>9}", "cut-off %", "gain dB") : "", c.targets.fn_pct, c.targets.zeta_pct);
  for (const auto& p : c.points) {
    const auto pass = [](const std::optional<bool>& b) { return b ? (*b ? "pass" : "FAIL") : "n/a"; };
    const auto opt = [](const std::optional<double>& v, const char* f) { return v ? fmt::format(fmt::runtime(f), *v) : std::string("—"); };
    const std::string sr_cell =
        sr ? fmt::format(" {:>13}", opt(p.speed_ratio.test, "{:.3f}") + "/" + opt(p.speed_ratio.model, "{:.3f}")) : std::string();
    const std::string lp_cell =
        lp ? fmt::format(" {} {:>9}", Pct(p.cutoff_Hz.error, 11), p.lf_gain_db.error ? fmt::format("{:+.2f}", *p.lf_gain_db.error) : "—")
           : std::string();
    s += fmt::format("  {:<10} {:>5g} rpm{} {:>7.2f} {:>8} {} {} {}{}{}  fn {}, ζ {}\n", p.id, p.speed_rpm, sr_cell, p.rms_db,
                     p.rms_sigmas ? fmt::format("{:.1f}", *p.rms_sigmas) : std::string(), Pct(p.fn_Hz.error, 9),
                     Pct(p.zeta.error, 9),
                     p.peak_db.error ? fmt::format("{:>8}", fmt::format("{:+.2f}", *p.peak_db.error)) : fmt::format("{:>8}", "—"),
                     ar ? " " + Pct(p.ar_order.error, 11) : std::string(), lp_cell, pass(p.fn_pass), pass(p.zeta_pass));
  }
  // objective.track's modes: one table, a row per point and mode
  for (size_t k = 0; k < c.track.size(); ++k) {
    const auto& t = c.track[k];
    s += fmt::format("  tracked mode {} ({:g}-{:g} Hz):\n    {:<10} {:>9} {:>10} {:>10} {:>9} {:>9} {:>8}\n", t.name, t.band.lo_Hz,
                     t.band.hi_Hz, "point", "speed", "fn test Hz", "model Hz", "fn err %", "ζ err %", "peak dB");
    for (const auto& p : c.points) {
      const auto& m = p.modes[k];
      const auto opt = [](const std::optional<double>& v) { return v ? fmt::format("{:.4g}", *v) : std::string("—"); };
      s += fmt::format("    {:<10} {:>5g} rpm {:>10} {:>10} {} {} {:>8}\n", p.id, p.speed_rpm, opt(m.fn_Hz.test), opt(m.fn_Hz.model),
                       Pct(m.fn_Hz.error, 9), Pct(m.zeta.error, 9),
                       m.peak_db.error ? fmt::format("{:+.2f}", *m.peak_db.error) : std::string("—"));
    }
  }
  s += fmt::format("  overall rms {:.2f} dB{}\n", c.rms_db,
                   c.rms_sigmas ? fmt::format(" ({:.1f} σ)", *c.rms_sigmas) : std::string(" (no coherence: no sigmas)"));
  int significant = 0;
  for (const auto& t : c.trends) {
    if (t.classification == "constant") continue;
    if (!significant++) s += "trends over speed:\n";
    s += "  " + t.sentence + "\n";
  }
  if (!significant) s += fmt::format("trends over speed: none significant (|t| > {:g} over >= {} points)\n", kTrendT, kTrendMinPoints);
  int sr_significant = 0;
  for (const auto& t : c.sr_trends) {
    if (t.classification == "constant") continue;
    if (!sr_significant++) s += "trends over speed ratio:\n";
    s += "  " + t.sentence + "\n";
  }
  bool cpa_header = false;
  size_t id_width = 10;
  for (const auto& p : c.points) id_width = std::max(id_width, p.id.size());
  for (const auto& p : c.points) {
    for (const auto& e : p.cpa_damping) {
      if (!cpa_header) {
        s += fmt::format("CPA damping by eq. 5.7 (Nm s/rad): {:<{}} {:>9} {:>7} {:>8} {:>10} {:>8} {:>10} {:>9} {:>7} {:>11} {:>11}\n",
                         "point", id_width, "order", "ζ notch", "eq. 5.7", "bias %", "corr.", "model", "diff %", "1-DOF", "phase ext.",
                         "max swing");
        cpa_header = true;
      }
      const auto opt = [](const std::optional<double>& v, const char* f) { return v ? fmt::format(fmt::runtime(f), *v) : std::string("—"); };
      s += fmt::format("  {:<32} {:<{}} {:>9} {:>7} {:>8} {:>10} {:>8} {:>10} {:>9} {:>7} {:>11} {:>11}\n", e.element, p.id, id_width,
                       opt(e.test.order, "{:.4f}"), opt(e.test.zeta, "{:.4f}"), opt(e.eq57_test, "{:.3g}"), opt(e.bias_pct, "{:+.1f}"),
                       opt(e.eq57_corrected, "{:.3g}"), fmt::format("{:.3g}", e.model_damping), opt(e.disagreement_pct, "{:+.1f}"),
                       e.single_dof ? "yes" : "NO", opt(e.phase_extremum_order_test, "{:.4f}"), opt(e.max_swing_order_model, "{:.4f}"));
    }
  }
  for (const auto& p : c.points) {
    for (const auto& e : p.cpa_damping) {
      if (!e.single_dof) s += "  " + p.id + ": " + e.sentence + "\n";
    }
  }
  if (!c.flags.empty()) {
    s += "flags:\n";
    for (const auto& f : c.flags) s += "  " + f.sentence + "\n";
  }
  if (!c.worst_regions.empty()) {
    s += "worst regions:\n";
    for (const auto& r : c.worst_regions) {
      s += fmt::format("  {:<10} {:g}-{:g} Hz: mean residual {:+.2f} dB{} over {} tone{}\n", r.point, r.f_lo_Hz, r.f_hi_Hz,
                       r.mean_residual_db, r.mean_residual_sigmas ? fmt::format(" ({:+.1f} σ)", *r.mean_residual_sigmas) : "",
                       r.tones, r.tones == 1 ? "" : "s");
    }
  }
  s += c.has_coherence ? fmt::format("sigmas: H1 variance from coherence with n_d = {} ({})\n", c.averages, c.averages_source)
                       : std::string("sigmas: none (the dataset has no coherence)\n");
  return s;
}

void WriteCompareOutputs(const std::string& dir, const Comparison& c) {
  std::filesystem::create_directories(dir);
  WriteFileAtomically((std::filesystem::path(dir) / "compare.json").string(), CompareJson(c));
  WriteFileAtomically((std::filesystem::path(dir) / "residuals.csv").string(), ResidualsCsv(c));
}

void CheckCompareArguments(const std::string& first, const std::string& dataset, const std::string& model) {
  if (!dataset.empty() && !model.empty()) {
    throw std::invalid_argument("--model: give either CALIB.yaml --model MODEL.yaml or MODEL.yaml DATA.h5, not both");
  }
  if (!dataset.empty()) {
    try {
      (void)data::FormatFromPath(dataset);
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("{}: not a dataset (.h5, .hdf5, .csv or .mat); the form is ttfit compare MODEL.yaml "
                                              "DATA.h5",
                                              dataset));
    }
  }
  if (!model.empty()) calibration::RejectTruthFile(model, "--model");
  if (!dataset.empty()) calibration::RejectTruthFile(first, "model");
}

Comparison CompareBuild(const calibration::Problem& joint, const std::vector<double>& full_params_si, int b) {
  const calibration::CalibConfig& bc = joint.build_config(b);
  const calibration::Problem one(bc, joint.build_model(b), data::ReadDataset(bc.dataset_path));
  Comparison c = Compare(one, joint.BuildParams(full_params_si, b), CompareOptionsFor(bc));
  c.calib = joint.config().source;
  return c;
}

Comparison CompareFiles(const std::string& first, const std::string& dataset, const std::string& model,
                        calibration::CalibConfig* config) {
  CheckCompareArguments(first, dataset, model);
  calibration::CalibConfig cfg;
  if (dataset.empty()) {
    cfg = calibration::LoadCalibConfig(first);
    calibration::RequireSingleBuild(cfg, "ttfit compare");
  } else {
    // MODEL DATA: every point, every tone, the most prominent peak of the lowest speed tracked
    cfg.source = dataset;
    cfg.model_path = first;
    cfg.dataset_path = dataset;
  }
  models::Model calib_model = models::LoadModel(cfg.model_path);
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  const CompareOptions options = CompareOptionsFor(cfg);
  const calibration::Problem calib(cfg, std::move(calib_model), ds);
  Comparison c;
  if (model.empty()) {
    // the CALIB's model at its file values, free parameters at their initial values (no fit)
    const std::vector<double> u0 = calib.InitialScaled();
    c = Compare(calib, calib.FullParams(u0.data()), options);
  } else {
    models::Model other = models::LoadModel(model);
    const std::vector<double> values = other.parameters.values();
    calibration::CalibConfig ocfg = cfg;  // same data, points, bands, objective; nothing free
    ocfg.model_path = model;
    ocfg.parameters.clear();
    ocfg.tables.clear();
    ocfg.initial_from.clear();
    ocfg.initial_si.clear();
    ocfg.polish = {};
    const calibration::Problem p(ocfg, std::move(other), ds);
    c = Compare(p, values, options, &calib);
    c.calib = cfg.source;
  }
  if (!dataset.empty()) c.calib.clear();  // MODEL DATA: no CALIB
  if (config) *config = std::move(cfg);
  return c;
}

}  // namespace ttfit::diagnosis
