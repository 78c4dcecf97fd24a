// The CPA's viscous damping read from a measured anti-resonance by the dissertation's half-power
// method (section 5.4.3, eq. 5.7), beside the model's value at the same speed, with what makes
// the two differ (docs/compare.md "CPA damping by eq. 5.7"):
//   - the reading: the notch's 3 dB-up bandwidth gives zeta = (f2 - f1) / (2 f0) (eq. 5.2), the
//     notch's order n_exp, and c = 2 zeta Omega m r^2 n_exp (models::Cpa::DampingFromZeta);
//   - its bias in this network: the same reading of the model's own TTFRF at the same tones,
//     against the damping the model holds (a notch of T_out/T_in is not a lone pendulum's
//     resonance: the host's coupling widens it); the test's reading corrected by that bias is
//     what the model's value should equal if the model is right;
//   - the single-DOF check: another resonance of the model within kNearModeRatio of the notch
//     (the pendulum's own partner resonance, the one nearest the notch, excepted) breaks the
//     method's assumption (the dissertation's 30 Hz rig mode with the damper pinned spoiled the
//     notches at 900 and 1200 rpm: ratios 1.03 and 1.3; at 1800 rpm, 1.95, it did not).
// Needs the model (the CPA's mass, arm and damping, the near-mode search): diagnosis layer.
#pragma once

#include "models/assembly.hpp"
#include "models/network.hpp"

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ttfit::diagnosis {

inline constexpr double kNearModeRatio = 1.4;

// A notch as estimation/modal reads it (ComputeAntiResonance): its order (valley / rev/s) and
// its 3 dB-up damping ratio, each with a standard error when known.
struct NotchReading {
  std::optional<double> order, zeta;
  std::optional<double> order_std_error, zeta_std_error;
};

struct CpaDampingEstimate {
  std::string element;
  double host_speed_rpm = 0;
  double model_damping = 0;                         // Nm s/rad: the model's at the host's mean speed
  NotchReading test, model;                         // the notch of the data and of the model
  std::optional<double> eq57_test, eq57_test_std_error;  // Nm s/rad
  std::optional<double> eq57_model;                 // the same reading of the model's TTFRF
  std::optional<double> bias_pct;                   // 100 (eq57_model / model_damping - 1)
  std::optional<double> eq57_corrected;             // eq57_test / (1 + bias)
  std::optional<double> disagreement_pct;           // 100 (model_damping / eq57_corrected - 1)
  std::vector<double> near_modes_Hz;                // resonances within kNearModeRatio of the notch
  bool single_dof = true;                           // no such resonance
  std::string sentence;                             // which estimate to trust, and why
  // The order of the largest pendulum swing and its predictor (dissertation section 5.6): the
  // local maximum of |psi| per unit excitation torque nearest the notch (PendulumSwing), and the
  // relative-phase extremum (modal::ComputePhaseExtremum) of the model's TTFRF and of the
  // data, each within 10 % of the notch's order.
  std::optional<double> max_swing_order_model, phase_extremum_order_model, phase_extremum_order_test;
};

// One estimate, for the active (not pinned) CPA whose tuning order lies nearest the notch's
// (a network with several CPAs: the notch is that one's), at `op` with the parameters `p`
// (SI, the model's whole vector); `speed_rpm` is the point's speed the orders refer to. The
// near-mode search evaluates the model's TTFRF (describing function at op's amplitude) on a
// fine grid from the notch / 1.5 to 1.5 x the notch. Nothing when the network has no active
// CPA or the test has no notch; no eq. 5.7 values (but the near-mode check) when the notch has
// no 3 dB-up bandwidth. Throws what the model's evaluation throws.
// `test_frequency_Hz` / `test_phase_deg` (optional): the data's tones and relative phase.
std::vector<CpaDampingEstimate> EstimateCpaDamping(const models::Network& net, const std::vector<double>& p,
                                                   const models::OperatingPoint& op, double speed_rpm,
                                                   const NotchReading& test, const NotchReading& model,
                                                   std::span<const double> test_frequency_Hz = {},
                                                   std::span<const double> test_phase_deg = {});

// |psi| of an active CPA's pendulum angle per unit excitation (the test plan's dynamic torque;
// rad/s for a speed-excited network) at `frequency_Hz`, from the linearisation of `a`:
// amplitude-dependent elements at each tone's single-tone describing-function amplitudes
// (models::DescribingContexts), as the TTFRF sees them.
std::vector<double> PendulumSwing(const models::Assembly& a, int cpa_element, std::span<const double> frequency_Hz);

}  // namespace ttfit::diagnosis
