#include "estimation/diagnosis/cpa_damping.hpp"

#include "estimation/modal/modal.hpp"
#include "models/elements/cpa.hpp"
#include "models/linear.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

namespace ttfit::diagnosis {
namespace {

constexpr int kGridPoints = 600;  // the near-mode search grid: 0.1 % steps of the notch over 1/1.5 .. 1.5

// Resonances (local maxima of |H|) of the model's TTFRF `t` on the grid f0 / 1.5 .. 1.5 f0,
// the one nearest f0 (the notch's own partner) left out, those within kNearModeRatio of f0 kept.
std::vector<double> NearModes(const std::vector<double>& f, const models::Ttfrf& t, double f0) {
  std::vector<double> peaks;
  for (size_t i = 1; i + 1 < f.size(); ++i) {
    if (t.magnitude[i] > t.magnitude[i - 1] && t.magnitude[i] >= t.magnitude[i + 1]) peaks.push_back(f[i]);
  }
  if (peaks.empty()) return {};
  const auto partner = std::min_element(peaks.begin(), peaks.end(),
                                        [f0](double x, double y) { return std::abs(std::log(x / f0)) < std::abs(std::log(y / f0)); });
  std::vector<double> near;
  for (auto it = peaks.begin(); it != peaks.end(); ++it) {
    if (it != partner && *it >= f0 / kNearModeRatio && *it <= f0 * kNearModeRatio) near.push_back(*it);
  }
  return near;
}

}  // namespace

std::vector<double> PendulumSwing(const models::Assembly& a, int cpa_element, std::span<const double> frequency_Hz) {
  const models::Network& net = a.network();
  const int coord = net.LocalCoord(cpa_element, net.elements[static_cast<size_t>(cpa_element)]->num_ports());
  // one output: the pendulum angle, per unit excitation (the state space's input)
  const auto angle = [&](models::StateSpace ss) {
    ss.C = Eigen::MatrixXd::Zero(1, ss.A.rows());
    ss.C.row(0).head(a.nq()) = a.T().row(coord);
    ss.D = Eigen::MatrixXd::Zero(1, 1);
    return ss;
  };
  std::vector<double> out;
  const bool amplitude_dependent = std::any_of(net.elements.begin(), net.elements.end(),
                                               [](const auto& e) { return e->IsAmplitudeDependent(); });
  if (!amplitude_dependent) {
    const Eigen::MatrixXcd H = models::ComputeFrequencyResponse(angle(models::ComputeStateSpace(a)), frequency_Hz);
    for (long i = 0; i < H.rows(); ++i) out.push_back(std::abs(H(i, 0)));
    return out;
  }
  // amplitude-dependent elements: linearised at each tone's describing-function amplitudes
  for (const double f : frequency_Hz) {
    const std::vector<models::LinearizationContext> ctx = models::DescribingContexts(a, f);
    const double one[] = {f};
    out.push_back(std::abs(models::ComputeFrequencyResponse(angle(models::ComputeStateSpace(a, &ctx)), one)(0, 0)));
  }
  return out;
}

std::vector<CpaDampingEstimate> EstimateCpaDamping(const models::Network& net, const std::vector<double>& p,
                                                   const models::OperatingPoint& op, double speed_rpm,
                                                   const NotchReading& test, const NotchReading& model,
                                                   std::span<const double> test_frequency_Hz,
                                                   std::span<const double> test_phase_deg) {
  std::vector<CpaDampingEstimate> out;
  if (!test.order || speed_rpm == 0) return out;
  // one notch, one CPA: the active one whose own tuning order lies nearest the notch's
  const models::Cpa* nearest = nullptr;
  for (const auto& e : net.elements) {
    const auto* cpa = dynamic_cast<const models::Cpa*>(e.get());
    if (!cpa || cpa->pinned()) continue;
    if (!nearest || std::abs(cpa->Order(p.data()) - *test.order) < std::abs(nearest->Order(p.data()) - *test.order)) nearest = cpa;
  }
  if (!nearest) return out;
  const models::Cpa& cpa = *nearest;
  const models::Assembly a(net, p, op);
  CpaDampingEstimate est;
  est.element = cpa.name();
  const double host_speed = a.mean_speed()[cpa.ports()[0]];
  est.host_speed_rpm = host_speed / models::kRpmToRadPerS;
  est.model_damping = cpa.Damping(p.data(), host_speed);
  est.test = test;
  est.model = model;
  if (test.zeta && *test.zeta > 0) est.eq57_test = cpa.DampingFromZeta(p.data(), *test.zeta, host_speed, *test.order);
  if (est.eq57_test && test.zeta_std_error) {
    const double rz = *test.zeta_std_error / *test.zeta, rn = test.order_std_error ? *test.order_std_error / *test.order : 0;
    est.eq57_test_std_error = *est.eq57_test * std::hypot(rz, rn);
  }
  if (est.eq57_test && model.order && model.zeta && *model.zeta > 0) {
    est.eq57_model = cpa.DampingFromZeta(p.data(), *model.zeta, host_speed, *model.order);
    if (est.model_damping > 0) {
      est.bias_pct = 100 * (*est.eq57_model / est.model_damping - 1);
      est.eq57_corrected = *est.eq57_test / (*est.eq57_model / est.model_damping);
      est.disagreement_pct = 100 * (est.model_damping / *est.eq57_corrected - 1);
    }
  }
  const double f0 = *test.order * std::abs(speed_rpm) / 60;
  const std::vector<double> grid = models::LinearFrequencies(f0 / 1.5, 1.5 * f0, kGridPoints);
  const models::Ttfrf t = models::ComputeTtfrf(a, grid);
  est.near_modes_Hz = NearModes(grid, t, f0);
  // the largest swing and its relative-phase predictor, within 10 % of the notch's order
  const modal::FrequencyBand near{0.9 * *test.order, 1.1 * *test.order};
  const double rev = std::abs(speed_rpm) / 60;
  // the local maximum of the swing nearest the notch (the pendulums also swing in the two
  // coupled resonances that flank it, which can be larger), on the grid's points in the window
  std::vector<double> window;
  for (const double f : grid) {
    if (f >= near.lo_Hz * rev && f <= near.hi_Hz * rev) window.push_back(f);
  }
  const std::vector<double> swing = PendulumSwing(a, *net.FindElement(cpa.name()), window);
  std::optional<size_t> top;
  for (size_t i = 1; i + 1 < window.size(); ++i) {
    if (swing[i] > swing[i - 1] && swing[i] >= swing[i + 1] &&
        (!top || std::abs(window[i] - f0) < std::abs(window[*top] - f0))) {
      top = i;
    }
  }
  if (top) est.max_swing_order_model = window[*top] / rev;
  if (const auto pe = modal::ComputePhaseExtremum(modal::FrfView{grid, t.magnitude, t.phase_deg}, std::abs(speed_rpm), near)) {
    est.phase_extremum_order_model = pe->order;
  }
  if (!test_phase_deg.empty()) {
    std::vector<double> mag(test_frequency_Hz.size(), 1.0);
    if (const auto pe = modal::ComputePhaseExtremum(modal::FrfView{test_frequency_Hz, mag, test_phase_deg}, std::abs(speed_rpm), near)) {
      est.phase_extremum_order_test = pe->order;
    }
  }
  est.single_dof = est.near_modes_Hz.empty();
  const std::string fit = fmt::format("the model's {:.3g} Nm s/rad", est.model_damping);
  if (!est.single_dof) {
    std::vector<std::string> at;
    for (double m : est.near_modes_Hz) at.push_back(fmt::format("{:.1f} Hz ({:.2f} x the notch)", m, m / f0));
    est.sentence = fmt::format(
        "{}: a resonance at {} lies near the notch at {:.1f} Hz: eq. 5.7's single-DOF assumption fails here; trust "
        "the fit ({}){}",
        est.element, fmt::join(at, ", "), f0, fit,
        est.eq57_test ? fmt::format(", not eq. 5.7's {:.3g} Nm s/rad", *est.eq57_test) : std::string());
  } else if (!est.eq57_test) {
    est.sentence = fmt::format("{}: the notch at {:.1f} Hz has no 3 dB-up bandwidth in the band: no eq. 5.7 reading; the "
                               "model holds {:.3g} Nm s/rad",
                               est.element, f0, est.model_damping);
  } else if (est.bias_pct) {
    est.sentence = fmt::format(
        "{}: eq. 5.7 reads {:.3g} Nm s/rad; on the model's own notch it reads {:+.1f} % off the damping the model holds "
        "({}), so the data say {:.3g} Nm s/rad against {} ({:+.1f} %){}",
        est.element, *est.eq57_test, *est.bias_pct,
        cpa.IsAmplitudeDependent() ? "the host's coupling and the pendulums' friction" : "the host's coupling",
        *est.eq57_corrected, fit, *est.disagreement_pct,
        std::abs(*est.disagreement_pct) <= 15 ? ": they agree" : ": the model's CPA damping is off at this speed");
  } else {
    est.sentence = fmt::format("{}: eq. 5.7 reads {:.3g} Nm s/rad against {} (the model has no notch reading here, so "
                               "the method's bias in this network is unknown)",
                               est.element, *est.eq57_test, fit);
  }
  out.push_back(std::move(est));
  return out;
}

}  // namespace ttfit::diagnosis
