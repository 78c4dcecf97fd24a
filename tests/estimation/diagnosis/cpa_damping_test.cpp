// The CPA's damping by the dissertation's half-power method (eq. 5.2 and 5.7,
// estimation/diagnosis/cpa_damping.hpp):
//   - on a synthetic single-DOF notch, H = 1 - (f/f0)^2 + 2 i zeta f/f0 with zeta what a
//     pendulum of damping c has (zeta = c / (2 m r^2 n Omega)), the reading gives c back: the
//     3 dB-up bandwidth of that notch is 2 zeta f0 to O(zeta^2) (exactly
//     sqrt(1-2z^2+2z sqrt(1-z^2)) - sqrt(1-2z^2-2z sqrt(1-z^2)) over 2 sqrt(1-2z^2)), so the
//     tolerance is zeta^2 plus the spline's reading of the tones (0.2 %);
//   - in the pinned-damper build (configs/models/cpa_study/pinned_damper.yaml) it warns where a
//     resonance of T_out/T_in lies near the notch (600 rpm: the rig torsion mode's peak at
//     27 Hz beside the 20 Hz notch, whose 3 dB-up level is then not even reached below order
//     2.1) and not at 1200 and 1800 rpm (the 74 Hz actuator mode lies upstream of T_in and does
//     not show in the ratio); at 1200 rpm the model's own notch gives eq. 5.7's bias in this
//     network, and a notch of other hardware (damping 0.003 Nm s/rad against the model's 0.002)
//     read through that bias comes out near the other hardware's damping (the bias itself grows
//     with the damping, so the correction is exact only once the model holds the right value).
#include "estimation/diagnosis/cpa_damping.hpp"
#include "estimation/modal/modal.hpp"
#include "models/elements/cpa.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <complex>
#include <string>
#include <vector>

namespace ttfit::diagnosis {
namespace {

const std::string kBuild = std::string(TTFIT_SOURCE_DIR) + "/configs/models/cpa_study/pinned_damper.yaml";

const models::Cpa& CpaOf(const models::Model& m) {
  return dynamic_cast<const models::Cpa&>(*m.network->elements[static_cast<size_t>(*m.network->FindElement("cpa"))]);
}

models::OperatingPoint Point(double rpm) {
  models::OperatingPoint op;
  op.speed_rad_s = rpm * models::kRpmToRadPerS;
  op.mean_torque_Nm = 150;
  op.amplitude_Nm = 3;
  return op;
}

// The notch of |H| at `rpm` read as the modal layer reads a test (orders 1.8-2.1).
NotchReading Read(const std::vector<double>& f, const std::vector<double>& mag, double rpm) {
  modal::AntiResonanceOptions o;
  o.order_band = modal::FrequencyBand{1.8, 2.1};
  const auto ar = modal::ComputeAntiResonance(modal::FrfView{f, mag}, rpm, o);
  NotchReading r;
  r.order = ar.tuning_order;
  if (ar.status == modal::ModalStatus::Ok) r.zeta = ar.zeta;
  return r;
}

// Tones every 0.005 order from 1.8 to 2.1 at `rpm`.
std::vector<double> Tones(double rpm) {
  std::vector<double> f;
  for (int k = 0; k <= 60; ++k) f.push_back((1.8 + 0.005 * k) * rpm / 60);
  return f;
}

std::vector<double> Magnitude(const models::Model& m, const models::OperatingPoint& op, const std::vector<double>& f) {
  return models::ComputeTtfrf(models::Assembly(*m.network, m.parameters.values(), op), f).magnitude;
}

TEST(CpaDampingEq57, SyntheticSingleDofNotchGivesItsDampingBack) {
  const models::Model m = models::LoadModel(kBuild);
  const models::Cpa& cpa = CpaOf(m);
  const double* p = m.parameters.values().data();
  const double mr2 = cpa.TotalMass(p) * cpa.Arm(p) * cpa.Arm(p), n = cpa.Order(p);
  for (const double rpm : {600.0, 1200.0, 2100.0}) {
    for (const double c : {0.001, 0.003}) {
      SCOPED_TRACE(rpm);
      SCOPED_TRACE(c);
      const double omega = rpm * models::kRpmToRadPerS, f0 = n * rpm / 60;
      const double zeta = c / (2 * mr2 * n * omega);
      std::vector<double> f, mag;
      for (int k = -400; k <= 400; ++k) {  // 0.025 % steps: >= 30 tones across the 3 dB-up band
        const double x = 1 + 0.00025 * k;
        f.push_back(x * f0);
        mag.push_back(std::abs(std::complex<double>(1 - x * x, 2 * zeta * x)));
      }
      const NotchReading r = Read(f, mag, rpm);
      ASSERT_TRUE(r.zeta);
      EXPECT_NEAR(*r.order, n * std::sqrt(1 - 2 * zeta * zeta), 1e-4 * n);
      const double back = cpa.DampingFromZeta(p, *r.zeta, omega, *r.order);
      EXPECT_NEAR(back, c, (zeta * zeta + 2e-3) * c) << "zeta " << zeta;
    }
  }
}

TEST(CpaDampingEq57, WarnsNearARigModeAndReadsOtherHardwareThroughItsBias) {
  const models::Model m = models::LoadModel(kBuild);
  {
    const double rpm = 600, notch = 2 * rpm / 60;
    const auto f = Tones(rpm);
    const NotchReading own = Read(f, Magnitude(m, Point(rpm), f), rpm);
    EXPECT_FALSE(own.zeta) << "the 3 dB-up level is not reached inside the band";
    const auto est = EstimateCpaDamping(*m.network, m.parameters.values(), Point(rpm), rpm, own, own);
    ASSERT_EQ(est.size(), 1u);
    EXPECT_FALSE(est[0].single_dof);
    EXPECT_FALSE(est[0].eq57_test);
    ASSERT_EQ(est[0].near_modes_Hz.size(), 1u) << est[0].sentence;
    EXPECT_NEAR(est[0].near_modes_Hz[0], 27.3, 0.5) << est[0].sentence;
    EXPECT_LE(est[0].near_modes_Hz[0] / notch, kNearModeRatio);
    EXPECT_NE(est[0].sentence.find("single-DOF assumption fails"), std::string::npos);
  }
  {
    const double rpm = 1800;
    const auto f = Tones(rpm);
    const NotchReading own = Read(f, Magnitude(m, Point(rpm), f), rpm);
    const auto est = EstimateCpaDamping(*m.network, m.parameters.values(), Point(rpm), rpm, own, own);
    ASSERT_EQ(est.size(), 1u);
    EXPECT_TRUE(est[0].single_dof) << est[0].sentence;
  }
  // 1200 rpm: the notch at 40 Hz lies 1.6 x above the rig mode and 1.85 x below the actuator's
  const double rpm = 1200;
  const auto f = Tones(rpm);
  const NotchReading own = Read(f, Magnitude(m, Point(rpm), f), rpm);
  ASSERT_TRUE(own.zeta);
  const auto self = EstimateCpaDamping(*m.network, m.parameters.values(), Point(rpm), rpm, own, own);
  ASSERT_EQ(self.size(), 1u);
  EXPECT_TRUE(self[0].single_dof) << self[0].sentence;
  EXPECT_NEAR(self[0].model_damping, 0.002, 1e-15);
  ASSERT_TRUE(self[0].bias_pct);
  EXPECT_LT(std::abs(*self[0].bias_pct), 15) << "eq. 5.7's own error in this network";
  EXPECT_NEAR(*self[0].eq57_corrected, 0.002, 1e-12);
  // hardware with 0.003 Nm s/rad read through the model's bias
  models::Model other = models::LoadModel(kBuild);
  other.parameters.Set("cpa.damping", 0.003);
  const NotchReading test = Read(f, Magnitude(other, Point(rpm), f), rpm);
  const auto est = EstimateCpaDamping(*m.network, m.parameters.values(), Point(rpm), rpm, test, own);
  ASSERT_EQ(est.size(), 1u);
  ASSERT_TRUE(est[0].eq57_corrected);
  // eq. 5.7's bias grows with the damping (+9.9 % at 0.002, +18 % at 0.003 Nm s/rad here): read
  // through the model's bias the other hardware comes out within 10 % (+7.5 %), closer than raw
  EXPECT_NEAR(*est[0].eq57_corrected, 0.003, 0.1 * 0.003) << est[0].sentence;
  EXPECT_LT(std::abs(*est[0].eq57_corrected - 0.003), std::abs(*est[0].eq57_test - 0.003)) << est[0].sentence;
  EXPECT_LT(*est[0].disagreement_pct, -25) << est[0].sentence;
  EXPECT_NE(est[0].sentence.find("the model's CPA damping is off at this speed"), std::string::npos) << est[0].sentence;
}

// The relative-phase predictor (section 5.6): the extremum of the phase of T_out/T_in near the
// notch against the order of the model's largest pendulum swing (the local maximum of |psi| per
// unit excitation torque nearest the notch). Where only the CPA acts (the pinned damper) and the
// notch lies clear of the 74 Hz actuator mode (900-1800 rpm), they agree within 0.02 order (the
// issue's figure; measured 0.013 / 0.010 / 0.008 / 0.0003). Printed, not asserted: 2100 rpm
// (0.035: the actuator mode 1.1x above the notch) and the builds whose damper still acts
// (unmodified, pinned straight spring), where |psi| has no maximum near the notch at all (it
// rises towards the coupled resonances that flank it).
TEST(CpaPhasePredictor, RelativePhaseExtremumFindsTheLargestSwingOfThePinnedDamperBuild) {
  for (const char* build : {"unmodified", "pinned_straight_spring", "pinned_damper"}) {
    const models::Model m = models::LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/models/cpa_study/" + build + ".yaml");
    for (const double rpm : {900.0, 1200.0, 1500.0, 1800.0, 2100.0}) {
      SCOPED_TRACE(std::string(build) + " " + std::to_string(rpm));
      const auto f = Tones(rpm);
      const NotchReading own = Read(f, Magnitude(m, Point(rpm), f), rpm);
      const auto est = EstimateCpaDamping(*m.network, m.parameters.values(), Point(rpm), rpm, own, own);
      ASSERT_EQ(est.size(), 1u);
      const auto& e = est[0];
      std::printf("%-24s %5.0f rpm: notch %.4f, largest swing %s, phase extremum %s\n", build, rpm, *own.order,
                  e.max_swing_order_model ? fmt::format("{:.4f}", *e.max_swing_order_model).c_str() : "none near the notch",
                  e.phase_extremum_order_model ? fmt::format("{:.4f}", *e.phase_extremum_order_model).c_str() : "-");
      if (std::string(build) == "pinned_damper" && rpm <= 1800) {
        ASSERT_TRUE(e.max_swing_order_model && e.phase_extremum_order_model);
        EXPECT_NEAR(*e.phase_extremum_order_model, *e.max_swing_order_model, 0.02);
      }
    }
  }
}

TEST(CpaDampingEq57, NothingForAPinnedCpaOrWithoutANotch) {
  const models::Model pinned = models::LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/models/cpa_study/pinned_cpa.yaml");
  NotchReading r;
  r.order = 1.95;
  r.zeta = 0.01;
  EXPECT_TRUE(EstimateCpaDamping(*pinned.network, pinned.parameters.values(), Point(1200), 1200, r, r).empty());
  const models::Model m = models::LoadModel(kBuild);
  EXPECT_TRUE(EstimateCpaDamping(*m.network, m.parameters.values(), Point(1200), 1200, NotchReading{}, r).empty());
}

}  // namespace
}  // namespace ttfit::diagnosis
