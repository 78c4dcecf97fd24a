// Periodic steady state of a record (estimation/virtual_test/periodic.*): the common period of
// a record's tones, the orbit's resampling at the record's sample times, the shooting against a
// long settle on a rig with friction, warm starts, the settle fallback and its reason.
#include "estimation/virtual_test/periodic.hpp"
#include "estimation/virtual_test/virtual_test.hpp"

#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace ttfit::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string CampaignTruth(const char* campaign) {
  return std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/" + campaign + "/truth.yaml";
}

TEST(CommonPeriod, IsOneOverTheGcdOfTheToneNumbersTimesDf) {
  std::string why;
  const std::vector<double> single{7.4};  // tone 37 of df 0.2 Hz
  auto p = CommonPeriod(single, 0.2, &why);
  ASSERT_TRUE(p) << why;
  EXPECT_NEAR(p->period_s, 1.0 / 7.4, 1e-15);
  const std::vector<double> tri{3.0, 7.4, 11.8};  // tones 15, 37, 59: gcd 1 -> 1/df
  p = CommonPeriod(tri, 0.2, &why);
  ASSERT_TRUE(p) << why;
  EXPECT_NEAR(p->period_s, 5.0, 1e-12);
  const std::vector<double> even{4.0, 10.0, 22.0};  // tones 8, 20, 44 of 0.5 Hz: gcd 4 -> 0.5 s
  p = CommonPeriod(even, 0.5, &why);
  ASSERT_TRUE(p) << why;
  EXPECT_NEAR(p->period_s, 0.5, 1e-15);
  const std::vector<double> off{3.0, 7.405};
  EXPECT_FALSE(CommonPeriod(off, 0.2, &why));
  EXPECT_NE(why.find("tone 7.405 Hz is not a whole multiple of df = 0.2 Hz"), std::string::npos) << why;
}

// A periodic signal with harmonics, given on a grid of its period that is not a whole number of
// samples (7.4 Hz at 2048 Hz: 276.76 samples per period), read at the record's sample times.
TEST(SamplePeriodic, ReproducesABandLimitedPeriodicSignalAtTheSampleTimes) {
  const double f = 7.4, fs = 2048, P = 1 / f;
  const auto y = [&](double t) {
    return 150 + 10 * std::sin(2 * kPi * f * t + 0.3) + 0.7 * std::cos(2 * kPi * 3 * f * t - 1.1) +
           0.02 * std::sin(2 * kPi * 11 * f * t);
  };
  const std::size_t grid = 277;  // ceil(P fs)
  std::vector<double> v(grid);
  for (std::size_t j = 0; j < grid; ++j) v[j] = y(P * static_cast<double>(j) / grid);
  const std::size_t n = 20480;
  // term by term (no block given), and by one inverse FFT over the 5 s block of df = 0.2 Hz
  for (const std::size_t block : {std::size_t{0}, std::size_t{10240}}) {
    const std::vector<double> s = SamplePeriodic(v, P, fs, n, block);
    ASSERT_EQ(s.size(), n);
    double worst = 0;
    for (std::size_t k = 0; k < n; ++k) worst = std::max(worst, std::abs(s[k] - y(static_cast<double>(k) / fs)));
    EXPECT_LT(worst, 1e-9) << "block " << block;
  }
  // A period of a whole number of samples (8 Hz: 256) is read by index.
  const double P8 = 1.0 / 8;
  std::vector<double> w(256);
  for (std::size_t j = 0; j < w.size(); ++j) w[j] = std::sin(2 * kPi * j / 256.0);
  const std::vector<double> s8 = SamplePeriodic(w, P8, fs, 1000);
  for (std::size_t k = 0; k < 1000; ++k) EXPECT_EQ(s8[k], w[k % 256]);
}

// The truth rig of one_stage_td_locked (friction slipping under 10 Nm, a PI-controlled dyno):
// the shooting's periodic state equals the state after a long settle on the same grid, modulo
// the rig's neutral angle shift.
TEST(PeriodicState, EqualsTheStateAfterALongSettleOnARigWithFriction) {
  const models::Model model = models::LoadModel(CampaignTruth("one_stage_td_locked"));
  models::OperatingPoint op;
  op.speed_rad_s = 1250 / 60.0 * 2 * kPi;
  op.mean_torque_Nm = 150;
  op.amplitude_Nm = 10;
  const models::Assembly a(*model.network, model.parameters.values(), op);
  models::SimulationOptions so;
  so.integrator = models::Integrator::Auto;
  so.rtol = models::kRecordRtol;
  so.fixed_step_max_s = 0.2 / (2 * kPi * 40);
  const auto make = CvodeSimulatorFactory();
  const double f = 9.4, fs = 2048, df = 0.2;
  const auto u = [&](double t) { return 150 + 10 * std::sin(2 * kPi * f * t + 0.4); };
  const std::vector<double> tones{f};
  const auto period = CommonPeriod(tones, df, nullptr);
  ASSERT_TRUE(period);
  const std::vector<double> atol = models::StateTolerances(a, so);
  const Eigen::MatrixXd neutral = NeutralDirections(a);
  EXPECT_EQ(neutral.cols(), 1);  // the whole rig turned by an angle: no torque changes

  auto sim = make(a, so);
  sim->ResetToSteadyState();
  PeriodicOptions po;
  po.max_periods = 80;
  const PeriodicResult pr = FindPeriodicState(*sim, u, *period, fs, {"T_out"}, sim->State(), atol, so.rtol, neutral, po);
  ASSERT_TRUE(pr.converged) << pr.reason;
  std::printf("[ periodic ] %d periods of %.4f s, defect %.2g\n", pr.periods, period->period_s, pr.defect);

  // The settle: 150 s. The linearised rig's slowest time constant (0.44 s, friction stuck)
  // says far less would do, but while the friction slips the transient decays much more slowly:
  // after 13 s (30 tau) the state is still 5e-3 off, after 65 s 6e-8, after 130 s 2e-11.
  const int periods = static_cast<int>(std::ceil(150 / period->period_s));
  const std::size_t grid = pr.grid;
  std::vector<double> times;
  for (int p = 0; p < periods; ++p)
    for (std::size_t j = 1; j <= grid; ++j) times.push_back(period->period_s * (p + static_cast<double>(j) / grid));
  auto settle = make(a, so);
  settle->ResetToSteadyState();
  const std::function<double(double)> uu = [&](double t) { return u(t); };
  (void)settle->Run(times, {}, uu);
  const std::vector<double> xs = settle->State();
  const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(pr.x0.data(), static_cast<Eigen::Index>(pr.x0.size()));
  const Eigen::VectorXd x1 = Eigen::Map<const Eigen::VectorXd>(xs.data(), static_cast<Eigen::Index>(xs.size()));
  // relative to the state's size (speeds ~0.1 rad/s, spring windups ~0.2 rad, controller state)
  Eigen::VectorXd d;
  (void)PeriodicityDefect(x0, x1, Eigen::VectorXd::Ones(x0.size()), neutral, &d);
  EXPECT_LT(d.cwiseAbs().maxCoeff() / x1.cwiseAbs().maxCoeff(), 1e-8)
      << "settled " << periods * period->period_s << " s";
}

// The virtual test of a few single tones and one tri-tone record at one point of that rig: the
// periodic states give the long settle's TTFRF (BDF at rtol 1e-10 both ways, a 40 s settle =
// 12 slowest time constants) to 1e-6, and a second test warm-started from the first's states
// gives the same TTFRF with fewer periods.
const char* kPlan = R"(name: periodic_small
sampling: {fs: 1024 Hz, settle: 40 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
records:
  - {tones: [3 Hz]}
  - {tones: [9.5 Hz]}
  - {tones: [21 Hz]}
  - {tones: [4.5 Hz, 10 Hz, 17.5 Hz], phases: [0 deg, 120 deg, 240 deg]}
points:
  - {speed: 1250 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1250rpm}
)";

TEST(PeriodicState, VirtualTestEqualsTheLongSettleAndWarmStartsAgree) {
  const models::Model model = models::LoadModel(CampaignTruth("one_stage_td_locked"));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "periodic_small.yaml");
  VirtualTestOptions settle;
  settle.simulation.integrator = models::Integrator::Bdf;
  settle.simulation.rtol = 1e-10;
  settle.simulation.atol_angle = 1e-12;
  settle.simulation.atol_speed = 1e-10;
  settle.simulation.atol_state = 1e-12;
  settle.periodic = false;
  VirtualTestOptions periodic = settle;
  periodic.periodic = true;
  periodic.warm_starts = std::make_shared<PeriodicWarmStarts>();
  const VirtualTestResult ref = RunVirtualTest(model, plan, settle);
  const VirtualTestResult cold = RunVirtualTest(model, plan, periodic);
  const VirtualTestResult warm = RunVirtualTest(model, plan, periodic);
  ASSERT_EQ(ref.points[0].settle_s, 40);
  EXPECT_EQ(cold.points[0].periodic_records, 4) << cold.points[0].settle_reason;
  EXPECT_EQ(warm.points[0].periodic_records, 4) << warm.points[0].settle_reason;
  EXPECT_LT(warm.points[0].periods, cold.points[0].periods);
  const auto& r = ref.dataset.points[0];
  const auto& c = cold.dataset.points[0];
  const auto& w = warm.dataset.points[0];
  ASSERT_EQ(r.frequency_Hz.size(), 6u);
  ASSERT_EQ(c.frequency_Hz, r.frequency_Hz);
  double worst = 0, worst_warm = 0;
  for (std::size_t i = 0; i < r.frequency_Hz.size(); ++i) {
    const std::complex<double> hr = std::polar(r.ttfrf[i], r.phase_deg[i] * kPi / 180);
    const std::complex<double> hc = std::polar(c.ttfrf[i], c.phase_deg[i] * kPi / 180);
    const std::complex<double> hw = std::polar(w.ttfrf[i], w.phase_deg[i] * kPi / 180);
    worst = std::max(worst, std::abs(hc / hr - 1.0));
    worst_warm = std::max(worst_warm, std::abs(hw / hc - 1.0));
  }
  std::printf("[ periodic ] TTFRF vs 40 s settle %.2g, warm vs cold %.2g; periods cold %ld warm %ld; %.2f s vs %.2f s\n", worst,
              worst_warm, cold.points[0].periods, warm.points[0].periods, cold.wall_time_s, ref.wall_time_s);
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_warm, 1e-6);
}

// Warm starts across a parameter step, as a fit makes them: the states of the model before a
// 2 % stiffness step start the virtual test after it (stored as offsets from the steady state:
// the damper's static twist, 150 Nm / 17 Nm/deg = 8.8 deg, moves by 2 %). The TTFRF is the cold
// search's, in fewer periods (measured: 48 against 55).
TEST(PeriodicState, WarmStartsCarryAcrossAStiffnessStep) {
  const models::Model model = models::LoadModel(CampaignTruth("one_stage_td_locked"));
  models::Model stepped = model;
  stepped.parameters.Set("damper.stiffness", 1.02 * model.parameters.Get("damper.stiffness"));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "periodic_small.yaml");
  VirtualTestOptions o;  // the records' defaults, as a fit runs them
  VirtualTestOptions warm_o = o;
  warm_o.warm_starts = std::make_shared<PeriodicWarmStarts>();
  (void)RunVirtualTest(model, plan, warm_o);  // fills the warm starts before the step
  const VirtualTestResult cold = RunVirtualTest(stepped, plan, o);
  const VirtualTestResult warm = RunVirtualTest(stepped, plan, warm_o);
  EXPECT_EQ(cold.points[0].periodic_records, 4) << cold.points[0].settle_reason;
  EXPECT_EQ(warm.points[0].periodic_records, 4) << warm.points[0].settle_reason;
  std::printf("[ periodic ] after a 2 %% stiffness step: periods cold %ld, warm %ld\n", cold.points[0].periods,
              warm.points[0].periods);
  EXPECT_LT(warm.points[0].periods, cold.points[0].periods);
  const auto& c = cold.dataset.points[0];
  const auto& w = warm.dataset.points[0];
  ASSERT_EQ(w.frequency_Hz, c.frequency_Hz);
  for (std::size_t i = 0; i < c.frequency_Hz.size(); ++i) {
    const std::complex<double> hc = std::polar(c.ttfrf[i], c.phase_deg[i] * kPi / 180);
    const std::complex<double> hw = std::polar(w.ttfrf[i], w.phase_deg[i] * kPi / 180);
    EXPECT_LT(std::abs(hw / hc - 1.0), 1e-6) << c.frequency_Hz[i] << " Hz";
  }
}

// An element's own time signal off the df grid (a speed source's 3.3 Hz tone against df =
// 0.5 Hz) leaves the record without a period on the grid: it settles, and the point says why.
// A record of one 12 Hz tone (df 0.5 Hz) on two inertias joined by a shaft, where `source`
// (YAML element lines) plays 3.3 Hz, off that grid: the record settles at once and says why,
// instead of searching for a periodic state that does not exist.
void ExpectTheOffGridOwnToneSettles(const std::string& source, const std::string& speed) {
  const models::Model model = models::LoadModelFromString(R"(model: own_signal
nodes:
  a: {inertia: 0.05 kg m^2}
  b: {inertia: 0.2 kg m^2}
elements:
  shaft: {type: spring_damper, between: [a, b], stiffness: 2000 Nm/rad, damping: 1 Nm s/rad}
)" + source + R"(excitation: {node: a}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
)",
                                                           "own_signal_model.yaml");
  const signal::TestPlan plan = signal::ParseTestPlan(R"(name: own_signal
sampling: {fs: 2048 Hz, settle: 1 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
records:
  - {tones: [12 Hz]}
points:
  - {speed: )" + speed + R"(, mean_torque: 0 Nm, amplitude: 5 Nm, label: p}
)",
                                                      "own_signal.yaml");
  const VirtualTestResult res = RunVirtualTest(model, plan, {});
  EXPECT_EQ(res.points[0].periodic_records, 0);
  EXPECT_EQ(res.points[0].settled_records, 1);
  EXPECT_NE(res.points[0].settle_reason.find("record 1: tone 3.3 Hz is not a whole multiple of df = 0.5 Hz"),
            std::string::npos)
      << res.points[0].settle_reason;
}

TEST(PeriodicState, AnOwnSignalOffTheGridSettlesAndSaysWhy) {  // a speed source's tone
  ExpectTheOffGridOwnToneSettles(
      "  drive: {type: speed_source, node: b, bandwidth: 500 Hz, tones: [{frequency: 3.3 Hz, amplitude: 5 rpm}]}\n"
      "operating: {speed_node: b}\n",
      "1000 rpm");
}

TEST(PeriodicState, ATorqueSourceToneOffTheGridSettlesAndSaysWhy) {  // a torque source's, the rig held by a spring
  ExpectTheOffGridOwnToneSettles(
      "  hold: {type: spring_damper, between: [b, ground], stiffness: 500 Nm/rad, damping: 2 Nm s/rad}\n"
      "  drive: {type: torque_source, node: b, tones: [{frequency: 3.3 Hz, amplitude: 2 Nm}]}\n",
      "0 rpm");
}

}  // namespace
}  // namespace ttfit::estimation
