// Test plans: parsing, grouping (appendix A.3), phase determinism, excitation, CSV, errors.
#include "estimation/signal/test_plan.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

namespace ttfit::signal {
namespace {

// Line numbers matter for the error tests: keep this text's layout.
const char* kPlan = R"(name: t
sampling:
  fs: 1024 Hz
  settle: 2 s
  record: 6 s
spectral:
  df: 0.5 Hz
  overlap: 0.5
  window: hann
frequencies:
  - {start: 1 Hz, stop: 3 Hz, step: 0.5 Hz}
  - 10 Hz
  - 7 Hz
excitation:
  tones_per_record: 3
  grouping: spaced
  phases: random
  seed: 42
points:
  - {speed: 750 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: a}
  - {speed: 157.07963267948966 rad/s, mean_torque: 100 Nm, amplitude: 5 Nm}
)";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseTestPlan(text, "p.yaml");
  } catch (const PlanError& e) {
    return e.what();
  }
  return "<no PlanError>";
}

TEST(TestPlan, ParsesValuesUnitsAndFrequencies) {
  const TestPlan p = ParseTestPlan(kPlan, "p.yaml");
  EXPECT_EQ(p.name, "t");
  EXPECT_DOUBLE_EQ(p.fs_Hz, 1024);
  EXPECT_DOUBLE_EQ(p.settle_s, 2);
  EXPECT_DOUBLE_EQ(p.record_s, 6);
  EXPECT_EQ(p.RecordSamples(), 6144u);
  EXPECT_DOUBLE_EQ(p.spectral.df_Hz, 0.5);
  EXPECT_EQ(p.spectral.window, Window::Hann);
  // ranges and single values, sorted
  const std::vector<double> f{1, 1.5, 2, 2.5, 3, 7, 10};
  EXPECT_EQ(p.frequencies_Hz, f);
  ASSERT_EQ(p.points.size(), 2u);
  EXPECT_EQ(p.points[0].label, "a");
  EXPECT_EQ(p.points[0].clutch, "locked");
  EXPECT_EQ(p.points[0].line, 20);
  // 50 pi rad/s = 1500 rpm; default label
  EXPECT_NEAR(p.points[1].speed_rpm, 1500.0, 1e-9);
  EXPECT_EQ(p.points[1].label, fmt::format("{}rpm_100Nm_5Nm", p.points[1].speed_rpm));
}

TEST(TestPlan, UnitParser) {
  EXPECT_DOUBLE_EQ(ParseQuantity("750 rpm", Quantity::Speed), 750);
  EXPECT_NEAR(ParseQuantity("1 rad/s", Quantity::Speed), 60 / (2 * std::numbers::pi), 1e-14);
  EXPECT_DOUBLE_EQ(ParseQuantity(" 150Nm ", Quantity::Torque), 150);
  EXPECT_DOUBLE_EQ(ParseQuantity("0.5 Hz", Quantity::Frequency), 0.5);
  EXPECT_DOUBLE_EQ(ParseQuantity("2e1 s", Quantity::Time), 20);
  auto err = [](const char* t, Quantity q) {
    try {
      ParseQuantity(t, q);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("<none>");
  };
  EXPECT_EQ(err("150", Quantity::Torque), "'150' needs a unit (expected a torque (Nm), e.g. '150 Nm')");
  EXPECT_EQ(err("150 Hz", Quantity::Torque), "unit 'Hz' in '150 Hz' is not a torque (Nm)");
  EXPECT_EQ(err("fast", Quantity::Speed), "'fast' is not a number with a unit (expected a speed (rpm or rad/s))");
}

TEST(TestPlan, GroupingLikeTheLabScript) {
  // freqs 1..7, 3 tones: N = ceil(7/3) = 3 records; spacing=1 fills columns:
  // fmat = [1 4 7; 2 5 0; 3 6 0]; spacing=0 fills rows: [1 2 3; 4 5 6; 7 0 0].
  const std::vector<double> f{1, 2, 3, 4, 5, 6, 7}, ph{10, 20, 30, 40, 50, 60, 70};
  const auto sp = GroupTones(f, ph, 3, ToneGrouping::Spaced);
  ASSERT_EQ(sp.size(), 3u);
  EXPECT_EQ(sp[0].tones_Hz, (std::vector<double>{1, 4, 7}));
  EXPECT_EQ(sp[0].phases_deg, (std::vector<double>{10, 40, 70}));
  EXPECT_EQ(sp[1].tones_Hz, (std::vector<double>{2, 5}));
  EXPECT_EQ(sp[2].tones_Hz, (std::vector<double>{3, 6}));
  EXPECT_EQ(sp[2].index, 3);
  const auto sq = GroupTones(f, ph, 3, ToneGrouping::Sequential);
  ASSERT_EQ(sq.size(), 3u);
  EXPECT_EQ(sq[0].tones_Hz, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(sq[1].tones_Hz, (std::vector<double>{4, 5, 6}));
  EXPECT_EQ(sq[2].tones_Hz, (std::vector<double>{7}));
  // stepped sine: one tone per record
  EXPECT_EQ(GroupTones(f, ph, 1, ToneGrouping::Spaced).size(), 7u);
}

TEST(TestPlan, PhasesAreDeterministicPerSeed) {
  const auto a = PlanPhases(50, PhaseMode::Random, 42), b = PlanPhases(50, PhaseMode::Random, 42);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, PlanPhases(50, PhaseMode::Random, 43));
  for (double v : a) {
    EXPECT_GE(v, 0);
    EXPECT_LE(v, 359);
    EXPECT_EQ(v, std::floor(v));
  }
  // std::mt19937_64 is fully specified: its 10000th output from the default seed is
  // 9981545732273789042 (C++ standard [rand.predef]); our mapping is floor(bits/2^64 * 360).
  std::mt19937_64 rng;
  rng.discard(9999);
  EXPECT_EQ(rng(), 9981545732273789042ull);
  EXPECT_EQ(std::floor(UniformFromBits(9981545732273789042ull) * 360), 194);
  EXPECT_EQ(PlanPhases(3, PhaseMode::Zero, 42), (std::vector<double>{0, 0, 0}));

  // in a plan: each frequency keeps its phase wherever grouping puts it
  const TestPlan p = ParseTestPlan(kPlan, "p.yaml");
  const auto ph = PlanPhases(p.frequencies_Hz.size(), PhaseMode::Random, 42);
  ASSERT_EQ(p.records.size(), 3u);  // 7 frequencies, 3 tones: [1 2.5 10] [1.5 3] [2 7]
  EXPECT_EQ(p.records[0].tones_Hz, (std::vector<double>{1, 2.5, 10}));
  EXPECT_EQ(p.records[0].phases_deg, (std::vector<double>{ph[0], ph[3], ph[6]}));
  EXPECT_EQ(p.RecordsAt(1)[2].phases_deg, p.records[2].phases_deg);  // same at every point

  // per-point phases: reproducible, different between points
  const TestPlan q = ParseTestPlan(Replace(kPlan, "  seed: 42\n", "  seed: 42\n  per_point_phases: true\n"), "q.yaml");
  EXPECT_EQ(q.RecordsAt(0)[0].phases_deg, ParseTestPlan(Replace(kPlan, "  seed: 42\n", "  seed: 42\n  per_point_phases: true\n"), "q.yaml").RecordsAt(0)[0].phases_deg);
  const auto p0 = q.RecordsAt(0), p1 = q.RecordsAt(1);
  bool differ = false;
  for (std::size_t r = 0; r < p0.size(); ++r) differ |= p0[r].phases_deg != p1[r].phases_deg;
  EXPECT_TRUE(differ);
  EXPECT_EQ(p0[0].phases_deg[0], PlanPhases(7, PhaseMode::Random, MixSeed(42, 0))[0]);
}

TEST(TestPlan, ExcitationRecoversAmplitudesAndPhases) {
  const TestPlan p = ParseTestPlan(kPlan, "p.yaml");
  const auto x = RecordTorque_Nm(p, 0, 0);
  ASSERT_EQ(x.size(), 6144u);
  const auto with_settle = RecordTorque_Nm(p, 0, 0, true);
  ASSERT_EQ(with_settle.size(), 6144u + 2048u);
  // the record is the tail of the settle + record series (t = 0 at the record start)
  EXPECT_NEAR(with_settle[2048 + 100], x[100], 1e-9);
  const MultiSine m = RecordExcitation(p, 0, 0);
  EXPECT_DOUBLE_EQ(m.mean, 150);
  SpectralSettings s = p.spectral;
  s.window = Window::Uniform;
  const auto r = ComputeToneResponse(x, x, p.fs_Hz, p.records[0].tones_Hz, s);
  for (const auto& t : r) EXPECT_NEAR(t.amplitude_x, 10.0, 1e-10);
  const auto X = LinearSpectrum(std::span<const double>(x).first(2048), Window::Uniform);
  for (std::size_t i = 0; i < 3; ++i) {
    const double f = p.records[0].tones_Hz[i];
    const auto c = X[static_cast<std::size_t>(std::lround(f / 0.5))];
    double d = std::arg(c) * 180 / std::numbers::pi - (p.records[0].phases_deg[i] - 90);
    d = std::remainder(d, 360.0);
    EXPECT_NEAR(d, 0.0, 1e-8) << f;
  }
  EXPECT_THROW(RecordExcitation(p, 0, 3), std::out_of_range);
  EXPECT_THROW(RecordExcitation(p, 2, 0), std::out_of_range);
}

TEST(TestPlan, CsvOutputAndAtomicWrite) {
  const TestPlan p = ParseTestPlan(kPlan, "p.yaml");
  const std::string csv = FormatPlanCsv(p);
  std::istringstream in(csv);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header,
            "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg,f3_Hz,phase3_deg");
  EXPECT_EQ(row1, fmt::format("a,1,750,150,10,1,{},2.5,{},10,{}", p.records[0].phases_deg[0],
                              p.records[0].phases_deg[1], p.records[0].phases_deg[2]));
  EXPECT_EQ(row2, fmt::format("a,2,750,150,10,1.5,{},3,{},,", p.records[1].phases_deg[0],
                              p.records[1].phases_deg[1]));
  std::size_t lines = 0;
  for (char ch : csv) lines += ch == '\n';
  EXPECT_EQ(lines, 1u + 2u * 3u);  // header + points x records

  const auto dir = std::filesystem::temp_directory_path() / "ttfit_signal_plan_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "plan.csv").string();
  WritePlanCsv(p, path);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), csv);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove_all(dir);
  EXPECT_THROW(WritePlanCsv(p, "/nonexistent_dir_ttfit/x.csv"), std::runtime_error);
}

TEST(TestPlan, ExamplePlanLoads) {
  const TestPlan p = LoadTestPlan(std::string(TTFIT_SOURCE_DIR) + "/configs/plans/example_tritone.yaml");
  // the lab's CPA vector: 7 + 21 + 15 + 21 + 8 + 30 = 102 frequencies, 34 tri-tone records
  EXPECT_EQ(p.frequencies_Hz.size(), 102u);
  EXPECT_EQ(p.records.size(), 34u);
  EXPECT_EQ(p.points.size(), 6u);
  // spaced: record 1 = f[0], f[34], f[68]
  EXPECT_EQ(p.records[0].tones_Hz, (std::vector<double>{1, 19, 37}));
  for (const auto& r : p.records) EXPECT_EQ(r.tones_Hz.size(), 3u);
  const auto seg = ComputeSegmentation(p.RecordSamples(), p.fs_Hz, p.spectral);
  EXPECT_EQ(seg.n_blocks, 3u);
}

TEST(TestPlanErrors, NameFileLineAndKey) {
  const std::string t = kPlan;
  EXPECT_EQ(ErrorOf(Replace(t, "amplitude: 10 Nm", "amplitude: -5 Nm")),
            "p.yaml:20: points[0].amplitude: must be > 0 (got '-5 Nm')");
  EXPECT_EQ(ErrorOf(Replace(t, "amplitude: 10 Nm", "amplitude: 0 Nm")),
            "p.yaml:20: points[0].amplitude: must be > 0 (got '0 Nm')");
  EXPECT_EQ(ErrorOf(Replace(t, "  - 10 Hz\n", "  - 600 Hz\n")),
            "p.yaml:12: frequencies: 600 Hz is at or above Nyquist (512 Hz at fs = 1024 Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "  - 10 Hz\n", "  - 10.2 Hz\n")),
            "p.yaml:12: frequencies: 10.2 Hz is not on the df = 0.5 Hz grid (nearest 10 Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 6 s", "record: 1.5 s")),
            "p.yaml:5: sampling.record: 1.5 s is shorter than one block 1/df = 2 s");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 6 s", "record: 6.5 s")),
            "p.yaml:5: sampling.record: 6.5 s does not hold a whole number of blocks (5 blocks of "
            "2 s with overlap 0.5 use 6 s)");
  EXPECT_EQ(ErrorOf(Replace(t, "  overlap: 0.5\n", "  overlap: 0.5\n  windw: hann\n")),
            "p.yaml:9: spectral.windw: unknown key (allowed: df, overlap, window, symmetry, tone_tolerance)");
  EXPECT_EQ(ErrorOf(Replace(t, "clutch: locked, label: a", "clutch: locked, lable: a")),
            "p.yaml:20: points[0].lable: unknown key (allowed: speed, mean_torque, amplitude, clutch, "
            "label, speed_ratio)");
  EXPECT_EQ(ErrorOf(Replace(t, "  fs: 1024 Hz\n", "")), "p.yaml:3: sampling.fs: missing required key");
  EXPECT_EQ(ErrorOf(Replace(t, "  seed: 42\n", "")), "p.yaml:15: excitation.seed: missing required key");
  EXPECT_EQ(ErrorOf(Replace(t, "speed: 750 rpm", "speed: 750")),
            "p.yaml:20: points[0].speed: '750' needs a unit (expected a speed (rpm or rad/s), e.g. '750 rpm')");
  EXPECT_EQ(ErrorOf(Replace(t, "mean_torque: 100 Nm", "mean_torque: 100 rpm")),
            "p.yaml:21: points[1].mean_torque: unit 'rpm' in '100 rpm' is not a torque (Nm)");
  EXPECT_EQ(ErrorOf(Replace(t, "clutch: locked", "clutch: slipping")),
            "p.yaml:20: points[0].clutch: 'slipping' is not locked or open");
  EXPECT_EQ(ErrorOf(Replace(t, "stop: 3 Hz", "stop: 3.2 Hz")),
            "p.yaml:11: frequencies[0].stop: 3.2 Hz is not start + k*step (1 Hz + k*0.5 Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "  - 7 Hz\n", "  - 3 Hz\n")), "p.yaml:13: frequencies: 3 Hz is listed twice");
  EXPECT_EQ(ErrorOf(Replace(t, "label: a}", "label: a}\n  - {speed: 750 rpm, mean_torque: 1 Nm, amplitude: 1 Nm, label: a}")),
            "p.yaml:21: points[1].label: duplicate point 'a' (give each point a unique label)");
  EXPECT_EQ(ErrorOf(Replace(t, "df: 0.5 Hz", "df: 0.3 Hz")),
            "p.yaml:7: spectral.df: fs/df = 1024/0.3 is not a whole number of samples");
  EXPECT_EQ(ErrorOf(Replace(t, "tones_per_record: 3", "tones_per_record: 0")),
            "p.yaml:15: excitation.tones_per_record: must be in 1..1000 (got 0)");
}

TEST(TestPlanErrors, SyntaxAndFiles) {
  EXPECT_EQ(ErrorOf("sampling: [a, b\n"), ErrorOf("sampling: [a, b\n"));
  EXPECT_EQ(ErrorOf("sampling: [a, b\n").rfind("p.yaml:", 0), 0u);
  EXPECT_NE(ErrorOf("sampling: [a, b\n").find("YAML syntax error"), std::string::npos);
  EXPECT_EQ(ErrorOf("- 1\n- 2\n"), "p.yaml:1: (top level): a plan must be a YAML map");
  EXPECT_EQ(ErrorOf(std::string(kPlan) + "extra: 1\n"), "p.yaml:22: extra: unknown key (allowed: name, "
            "description, sampling, spectral, frequencies, excitation, points)");
  try {
    LoadTestPlan("/nonexistent/plan.yaml");
    FAIL();
  } catch (const PlanError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/plan.yaml:0: cannot open plan file");
  }
}

}  // namespace
}  // namespace ttfit::signal
