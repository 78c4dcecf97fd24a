#include "estimation/diagnosis/cpa_damping.hpp"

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

// Resonances (local maxima of |H|) of the model's TTFRF from f0 / 1.5 to 1.5 f0, the one
// nearest f0 (the notch's own partner) left out, those within kNearModeRatio of f0 kept.
std::vector<double> NearModes(const models::Assembly& a, double f0) {
  const std::vector<double> f = models::LinearFrequencies(f0 / 1.5, 1.5 * f0, kGridPoints);
  const models::Ttfrf t = models::ComputeTtfrf(a, f);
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

std::vector<CpaDampingEstimate> EstimateCpaDamping(const models::Network& net, const std::vector<double>& p,
                                                   const models::OperatingPoint& op, double speed_rpm,
                                                   const NotchReading& test, const NotchReading& model) {
  std::vector<CpaDampingEstimate> out;
  if (!test.order || speed_rpm == 0) return out;
  std::optional<models::Assembly> a;
  for (const auto& e : net.elements) {
    const auto* cpa = dynamic_cast<const models::Cpa*>(e.get());
    if (!cpa || cpa->pinned()) continue;
    if (!a) a.emplace(net, p, op);
    CpaDampingEstimate est;
    est.element = cpa->name();
    const double host_speed = a->mean_speed()[cpa->ports()[0]];
    est.host_speed_rpm = host_speed / models::kRpmToRadPerS;
    est.model_damping = cpa->Damping(p.data(), host_speed);
    est.test = test;
    est.model = model;
    if (test.zeta) est.eq57_test = cpa->DampingFromZeta(p.data(), *test.zeta, host_speed, *test.order);
    if (test.zeta && test.zeta_std_error) {
      const double rz = *test.zeta_std_error / *test.zeta, rn = test.order_std_error ? *test.order_std_error / *test.order : 0;
      est.eq57_test_std_error = *est.eq57_test * std::hypot(rz, rn);
    }
    if (est.eq57_test && model.order && model.zeta) {
      est.eq57_model = cpa->DampingFromZeta(p.data(), *model.zeta, host_speed, *model.order);
      if (est.model_damping > 0) {
        est.bias_pct = 100 * (*est.eq57_model / est.model_damping - 1);
        est.eq57_corrected = *est.eq57_test / (*est.eq57_model / est.model_damping);
        est.disagreement_pct = 100 * (est.model_damping / *est.eq57_corrected - 1);
      }
    }
    const double f0 = *test.order * std::abs(speed_rpm) / 60;
    est.near_modes_Hz = NearModes(*a, f0);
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
          "(the host's coupling), so the data say {:.3g} Nm s/rad against {} ({:+.1f} %){}",
          est.element, *est.eq57_test, *est.bias_pct, *est.eq57_corrected, fit, *est.disagreement_pct,
          std::abs(*est.disagreement_pct) <= 15 ? ": they agree" : ": the model's CPA damping is off at this speed");
    } else {
      est.sentence = fmt::format("{}: eq. 5.7 reads {:.3g} Nm s/rad against {} (the model has no notch reading here, so "
                                 "the method's bias in this network is unknown)",
                                 est.element, *est.eq57_test, fit);
    }
    out.push_back(std::move(est));
  }
  return out;
}

}  // namespace ttfit::diagnosis
