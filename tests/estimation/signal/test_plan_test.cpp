// Test plans: parsing, grouping (appendix A.3), phase determinism, excitation, CSV, errors.
#include "estimation/signal/test_plan.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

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
            "description, sampling, spectral, frequencies, excitation, records, points)");
  try {
    LoadTestPlan("/nonexistent/plan.yaml");
    FAIL();
  } catch (const PlanError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/plan.yaml:0: cannot open plan file");
  }
}

// ---- explicit records (`records:`) --------------------------------------------------------

// Line numbers matter for the error tests: keep this text's layout.
const char* kRecPlan = R"(name: r
sampling:
  fs: 1024 Hz
  settle: 2 s
  record: 20 s
spectral:
  df: 0.1 Hz
records:
  - {tones: [29 Hz, 8.2 Hz, 62 Hz], phases: [200 deg, 12 deg, 45 deg]}
  - {record: 7, tones: [10 Hz], phases: [1.5707963267948966 rad]}
  - {tones: [3 Hz, 4 Hz]}
points:
  - {speed: 750 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, label: a}
  - {speed: 900 rpm, mean_torque: 100 Nm, amplitude: 5 Nm, label: b}
)";

const char* kRecLines = R"(records:
  - {tones: [29 Hz, 8.2 Hz, 62 Hz], phases: [200 deg, 12 deg, 45 deg]}
  - {record: 7, tones: [10 Hz], phases: [1.5707963267948966 rad]}
  - {tones: [3 Hz, 4 Hz]}
)";

// A folder of its own for the files of one test.
std::filesystem::path TestDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("ttfit_plan_{}_{}", name, ::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `text` without its top-level blocks `keys` (the key's line and the indented lines below it).
std::string WithoutTopLevel(const std::string& text, const std::set<std::string>& keys) {
  std::istringstream in(text);
  std::string out, line;
  bool skipping = false;
  while (std::getline(in, line)) {
    const bool top = !line.empty() && line[0] != ' ' && line[0] != '#';
    if (top) skipping = keys.count(line.substr(0, line.find(':'))) > 0;
    if (!skipping) out += line + "\n";
  }
  return out;
}

void ExpectSameRecords(const std::vector<PlanRecord>& a, const std::vector<PlanRecord>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t r = 0; r < a.size(); ++r) {
    EXPECT_EQ(a[r].index, b[r].index) << what << " record " << r;
    EXPECT_EQ(a[r].tones_Hz, b[r].tones_Hz) << what << " record " << r;
    EXPECT_EQ(a[r].phases_deg, b[r].phases_deg) << what << " record " << r;
  }
}

TEST(TestPlanRecords, InlineRecordsReproduceTonesAndPhases) {
  const TestPlan p = ParseTestPlan(kRecPlan, "p.yaml");
  EXPECT_TRUE(p.explicit_records);
  EXPECT_TRUE(p.point_records.empty());
  ASSERT_EQ(p.records.size(), 3u);
  // sorted with their phases; numbered by position unless `record:` says otherwise
  EXPECT_EQ(p.records[0].index, 1);
  EXPECT_EQ(p.records[0].tones_Hz, (std::vector<double>{8.2, 29, 62}));
  EXPECT_EQ(p.records[0].phases_deg, (std::vector<double>{12, 200, 45}));
  EXPECT_EQ(p.records[1].index, 7);
  EXPECT_EQ(p.records[1].tones_Hz, (std::vector<double>{10}));
  ASSERT_EQ(p.records[1].phases_deg.size(), 1u);
  EXPECT_NEAR(p.records[1].phases_deg[0], 90.0, 1e-12);  // pi/2 rad
  EXPECT_EQ(p.records[2].index, 3);
  EXPECT_EQ(p.records[2].phases_deg, (std::vector<double>{0, 0}));  // phases omitted: 0
  // the union of the tones; the most tones in one record
  EXPECT_EQ(p.frequencies_Hz, (std::vector<double>{3, 4, 8.2, 10, 29, 62}));
  EXPECT_EQ(p.tones_per_record, 3);
  for (std::size_t pt = 0; pt < 2; ++pt) ExpectSameRecords(p.RecordsAt(pt), p.records, "point");
  EXPECT_THROW(p.RecordsAt(2), std::out_of_range);
  // the CSV writes them as given
  std::istringstream csv(FormatPlanCsv(p));
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header,
            "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg,f3_Hz,phase3_deg");
  EXPECT_EQ(row, "a,1,750,150,10,8.2,12,29,200,62,45");
  // `excitation:` may stay, empty
  const TestPlan q = ParseTestPlan(Replace(kRecPlan, "records:\n", "excitation: {}\nrecords:\n"), "p.yaml");
  ExpectSameRecords(q.records, p.records, "with excitation: {}");
}

TEST(TestPlanRecords, ExplicitRecordTorqueIsTheMultiSine) {
  const TestPlan p = ParseTestPlan(kRecPlan, "p.yaml");
  // point b (mean 100 Nm, 5 Nm a tone), record 1: 8.2, 29, 62 Hz at 12, 200, 45 deg
  const auto expected = [](double t) {
    const double f[3] = {8.2, 29, 62}, ph[3] = {12, 200, 45};
    double v = 100;
    for (int i = 0; i < 3; ++i) v += 5 * std::sin(2 * std::numbers::pi * f[i] * t + ph[i] * std::numbers::pi / 180);
    return v;
  };
  const auto x = RecordTorque_Nm(p, 1, 0);
  ASSERT_EQ(x.size(), 20480u);
  for (std::size_t k : {0u, 1u, 777u, 12345u, 20479u}) EXPECT_NEAR(x[k], expected(k / 1024.0), 1e-9) << k;
  const auto xs = RecordTorque_Nm(p, 1, 0, true);  // settle first: t = -2 s + k/fs
  ASSERT_EQ(xs.size(), 20480u + 2048u);
  for (std::size_t k : {0u, 100u, 2048u, 22527u}) EXPECT_NEAR(xs[k], expected(-2.0 + k / 1024.0), 1e-9) << k;
  const MultiSine m = RecordExcitation(p, 0, 1);  // point a, record 7: 10 Hz at 90 deg
  EXPECT_DOUBLE_EQ(m.mean, 150);
  ASSERT_EQ(m.tones.size(), 1u);
  EXPECT_EQ(m.tones[0].frequency_Hz, 10);
  EXPECT_EQ(m.tones[0].amplitude, 10);
  EXPECT_NEAR(m.tones[0].phase_deg, 90, 1e-12);
  EXPECT_THROW(RecordExcitation(p, 0, 3), std::out_of_range);
}

// `ttfit plan` writes the CSV a plan with `records: FILE.csv` reads back: the records, tones and
// phases at every point are those of the generating plan.
TEST(TestPlanRecords, CsvRoundTripOfShippedPlans) {
  namespace fs = std::filesystem;
  const fs::path root(TTFIT_SOURCE_DIR);
  std::vector<std::pair<std::string, std::string>> plans;  // (name, text)
  plans.emplace_back("example_tritone", ReadText((root / "configs/plans/example_tritone.yaml").string()));
  for (const auto& c : fs::directory_iterator(root / "configs/campaigns")) {
    // named by its path: a plan with its own test matrix (records: matrix.csv) finds it beside it
    if (fs::exists(c.path() / "plan.yaml"))
      plans.emplace_back((c.path() / "plan.yaml").string(), ReadText((c.path() / "plan.yaml").string()));
  }
  ASSERT_GE(plans.size(), 8u);
  // per-point phases: the CSV's points differ, so the records are stored per point
  plans.emplace_back("example_tritone per point",
                     Replace(plans.front().second, "per_point_phases: false", "per_point_phases: true"));
  plans.emplace_back("kPlan (short last records)", kPlan);
  plans.emplace_back("kPlan per point", Replace(kPlan, "  seed: 42\n", "  seed: 42\n  per_point_phases: true\n"));
  const fs::path dir = TestDir("roundtrip");
  for (const auto& [name, text] : plans) {
    SCOPED_TRACE(name);
    const TestPlan a = ParseTestPlan(text, name);
    WritePlanCsv(a, (dir / "matrix.csv").string());
    const std::string replay = WithoutTopLevel(text, {"frequencies", "excitation", "records"}) + "records: matrix.csv\n";
    const TestPlan b = ParseTestPlan(replay, (dir / "replay.yaml").string());
    EXPECT_TRUE(b.explicit_records);
    EXPECT_EQ(b.point_records.empty(),
              a.explicit_records ? a.point_records.empty() : (!a.per_point_phases || a.points.size() == 1));
    ASSERT_EQ(b.points.size(), a.points.size());
    EXPECT_EQ(b.frequencies_Hz, a.frequencies_Hz);
    EXPECT_EQ(b.tones_per_record, a.tones_per_record);
    for (std::size_t p = 0; p < a.points.size(); ++p) ExpectSameRecords(b.RecordsAt(p), a.RecordsAt(p), a.points[p].label);
    EXPECT_EQ(FormatPlanCsv(b), FormatPlanCsv(a));
    EXPECT_EQ(RecordTorque_Nm(b, a.points.size() - 1, 0), RecordTorque_Nm(a, a.points.size() - 1, 0));
  }
  fs::remove_all(dir);
}

TEST(TestPlanRecords, PerPointMatrix) {
  const std::filesystem::path dir = TestDir("perpoint");
  WriteText(dir / "m.csv",
            "\xEF\xBB\xBFpoint,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg\r\n"
            "b,1,900,100,5,8.2,30,29,40\r\n"
            "a,1,750,150,10,29,200,8.2,12\r\n"
            "a,2,750,150,10,10,90,,\r\n"
            "b,2,900,100,5,10,0,,\r\n"
            "\r\n");
  const std::string text = Replace(kRecPlan, kRecLines, "records: m.csv\n");
  const TestPlan p = ParseTestPlan(text, (dir / "r.yaml").string());
  ASSERT_EQ(p.point_records.size(), 2u);
  const auto a = p.RecordsAt(0), b = p.RecordsAt(1);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].tones_Hz, (std::vector<double>{8.2, 29}));
  EXPECT_EQ(a[0].phases_deg, (std::vector<double>{12, 200}));
  EXPECT_EQ(a[1].index, 2);
  EXPECT_EQ(a[1].tones_Hz, (std::vector<double>{10}));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].phases_deg, (std::vector<double>{30, 40}));
  EXPECT_EQ(b[1].phases_deg, (std::vector<double>{0}));
  ExpectSameRecords(p.records, a, "records = point 0");
  EXPECT_EQ(p.frequencies_Hz, (std::vector<double>{8.2, 10, 29}));
  EXPECT_EQ(p.tones_per_record, 2);
  EXPECT_EQ(RecordExcitation(p, 1, 0).tones[1].phase_deg, 40);
  std::filesystem::remove_all(dir);
}

TEST(TestPlanRecords, ExampleMatrixLoads) {
  const TestPlan p = LoadTestPlan(std::string(TTFIT_SOURCE_DIR) + "/configs/plans/example_matrix.yaml");
  EXPECT_TRUE(p.explicit_records);
  ASSERT_EQ(p.points.size(), 2u);
  ASSERT_EQ(p.point_records.size(), 2u);  // the lab drew new phases for the second point
  for (std::size_t pt = 0; pt < 2; ++pt) {
    const auto recs = p.RecordsAt(pt);
    ASSERT_EQ(recs.size(), 3u);
    for (const auto& r : recs) EXPECT_EQ(r.tones_Hz.size(), 3u);
  }
  EXPECT_EQ(p.RecordsAt(0)[0].tones_Hz, (std::vector<double>{8.2, 29, 62}));
  EXPECT_EQ(p.RecordsAt(0)[0].phases_deg, (std::vector<double>{12, 200, 45}));
  EXPECT_EQ(p.RecordsAt(1)[0].tones_Hz, p.RecordsAt(0)[0].tones_Hz);
  EXPECT_NE(p.RecordsAt(1)[0].phases_deg, p.RecordsAt(0)[0].phases_deg);
  EXPECT_EQ(p.frequencies_Hz.size(), 9u);
  EXPECT_EQ(p.tones_per_record, 3);
  // `ttfit plan` writes the matrix back as it is
  EXPECT_EQ(FormatPlanCsv(p), ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/plans/example_matrix.csv"));
}

TEST(TestPlanRecordsErrors, InlineRecords) {
  const std::string t = kRecPlan;
  EXPECT_EQ(ErrorOf(Replace(t, "records:\n", "frequencies: 1 Hz\nrecords:\n")),
            "p.yaml:8: frequencies: not allowed together with records: (the records give the tones)");
  EXPECT_EQ(ErrorOf(Replace(t, "records:\n", "excitation: {tones_per_record: 3, seed: 3}\nrecords:\n")),
            "p.yaml:8: excitation.tones_per_record: not allowed together with records: (the records give the tones "
            "and phases)");
  EXPECT_EQ(ErrorOf(Replace(t, "records:\n", "excitation:\n  per_point_phases: true\nrecords:\n")),
            "p.yaml:9: excitation.per_point_phases: not allowed together with records: (the records give the tones "
            "and phases)");
  EXPECT_EQ(ErrorOf(Replace(t, kRecLines, "records: []\n")),
            "p.yaml:8: records: is empty (give a list of records or a CSV file name)");
  EXPECT_EQ(ErrorOf(Replace(t, kRecLines, "records: {tones: [1 Hz]}\n")),
            "p.yaml:8: records: must be a CSV file name or a list of records");
  EXPECT_EQ(ErrorOf(Replace(t, kRecLines, "records:\n")), "p.yaml:8: records: must be a CSV file name or a list of records");
  EXPECT_EQ(ErrorOf(Replace(t, "62 Hz", "600 Hz")),
            "p.yaml:9: records[0].tones[2]: 600 Hz is at or above Nyquist (512 Hz at fs = 1024 Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "8.2 Hz", "8.23 Hz")),
            "p.yaml:9: records[0].tones[1]: 8.23 Hz is not on the df = 0.1 Hz grid (nearest 8.2 Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[0 Hz, 4 Hz]")), "p.yaml:11: records[2].tones[0]: 0 Hz must be > 0");
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[-3 Hz, 4 Hz]")), "p.yaml:11: records[2].tones[0]: -3 Hz must be > 0");
  EXPECT_EQ(ErrorOf(Replace(t, "62 Hz", "62 rpm")),
            "p.yaml:9: records[0].tones[2]: unit 'rpm' in '62 rpm' is not a frequency (Hz)");
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[4 Hz, 3 Hz, 4 Hz]")),
            "p.yaml:11: records[2].tones[2]: 4 Hz is played twice in this record");
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[3 Hz, 29 Hz]")),
            "p.yaml:11: records[2].tones[1]: 29 Hz is also played in record 1 (the dataset would measure it twice)");
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[]")), "p.yaml:11: records[2]: the record has no tones");
  EXPECT_EQ(ErrorOf(Replace(t, "tones: [10 Hz]", "tones: 10 Hz")),
            "p.yaml:10: records[1].tones: must be a list of frequencies, e.g. [8.2 Hz, 29 Hz]");
  EXPECT_EQ(ErrorOf(Replace(t, "  - {tones: [3 Hz, 4 Hz]}\n", "  - {phases: [3 deg]}\n")),
            "p.yaml:11: records[2].tones: missing required key");
  EXPECT_EQ(ErrorOf(Replace(t, "[200 deg, 12 deg, 45 deg]", "[200 deg, 12 deg]")),
            "p.yaml:9: records[0].phases: 2 phases for 3 tones (give one phase per tone)");
  EXPECT_EQ(ErrorOf(Replace(t, "12 deg", "12 Hz")),
            "p.yaml:9: records[0].phases[1]: unit 'Hz' in '12 Hz' is not an angle (deg or rad)");
  EXPECT_EQ(ErrorOf(Replace(t, "12 deg", "12")),
            "p.yaml:9: records[0].phases[1]: '12' needs a unit (expected an angle (deg or rad), e.g. '45 deg')");
  EXPECT_EQ(ErrorOf(Replace(t, "12 deg", "nan deg")),
            "p.yaml:9: records[0].phases[1]: 'nan deg' is not a number with a unit (expected an angle (deg or rad))");
  EXPECT_EQ(ErrorOf(Replace(t, "12 deg", "inf deg")),
            "p.yaml:9: records[0].phases[1]: 'inf deg' is not a number with a unit (expected an angle (deg or rad))");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 7", "record: 1")),
            "p.yaml:10: records[1].record: record 1 is listed twice (give each record its own number)");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 7", "record: 3")),
            "p.yaml:11: records[2]: record 3 is listed twice (give each record its own number)");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 7", "record: 0")),
            "p.yaml:10: records[1].record: must be in 1..1000000000 (got 0)");
  EXPECT_EQ(ErrorOf(Replace(t, "record: 7", "rec: 7")),
            "p.yaml:10: records[1].rec: unknown key (allowed: record, tones, phases)");
  // more than 1000 tones in a record (the ceiling of tones_per_record)
  std::string many;
  for (int i = 1; i <= 1001; ++i) many += fmt::format("{}{} Hz", i > 1 ? ", " : "", i * 0.1);
  EXPECT_EQ(ErrorOf(Replace(t, "[3 Hz, 4 Hz]", "[" + many + "]")),
            "p.yaml:11: records[2]: the record has 1001 tones; at most 1000");
}

TEST(TestPlanRecordsErrors, MatrixCsv) {
  const std::filesystem::path dir = TestDir("matrix_errors");
  const std::string plan = (dir / "r.yaml").string(), csv = (dir / "m.csv").string();
  const std::string text = Replace(kRecPlan, kRecLines, "records: m.csv\n");
  const std::string good =
      "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg\n"
      "a,1,750,150,10,8.2,12,29,200\n"
      "a,2,750,150,10,10,90,,\n"
      "b,1,900,100,5,8.2,30,29,40\n"
      "b,2,900,100,5,10,0,,\n";
  const auto error_of = [&](const std::string& matrix) {
    WriteText(dir / "m.csv", matrix);
    try {
      ParseTestPlan(text, plan);
    } catch (const PlanError& e) {
      return std::string(e.what());
    }
    return std::string("<no PlanError>");
  };
  EXPECT_EQ(error_of(good), "<no PlanError>");
  const std::string layout = "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg,...";
  EXPECT_EQ(error_of(""), csv + ": line 1: the test matrix has no header (expected " + layout + ")");
  EXPECT_EQ(error_of(Replace(good, "speed_rpm", "speed")),
            csv + ": line 1, column 3: 'speed' should be 'speed_rpm' (the header is " + layout + ")");
  EXPECT_EQ(error_of(Replace(good, "f2_Hz,phase2_deg", "f3_Hz,phase3_deg")),
            csv + ": line 1, column 8: 'f3_Hz' should be 'f2_Hz' (the header is " + layout + ")");
  EXPECT_EQ(error_of(Replace(good, ",phase2_deg\n", "\n")),
            csv + ": line 1: the header has 8 columns: expected " + layout + " (a pair f<j>_Hz,phase<j>_deg per tone)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900,100,5,8.2,30", "b,1,900,100,5,8.2x,30")),
            csv + ": line 4, column f1_Hz: '8.2x' is not a number (a frequency in Hz)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900,100,5,8.2,30", "b,1,900,100,5,8.2,nan")),
            csv + ": line 4, column phase1_deg: 'nan' is not a number (a phase in degrees)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900,100,5,8.2,30", "b,1,900,100,5,8.2,0x1e")),
            csv + ": line 4, column phase1_deg: '0x1e' is not a number (a phase in degrees)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900,100,5", "b,1,fast,100,5")),
            csv + ": line 4, column speed_rpm: 'fast' is not a number");
  EXPECT_EQ(error_of(Replace(good, "b,1,900", "b,one,900")),
            csv + ": line 4, column record: 'one' is not a record number (an integer in 1..1000000000)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900", "c,1,900")),
            csv + ": line 4, column point: 'c' is not a point of " + plan + " (its points: a, b)");
  EXPECT_EQ(error_of(Replace(good, "b,1,900,100,5,8.2,30,29,40\nb,2,900,100,5,10,0,,\n", "")),
            csv + ": no rows for point 'b' of " + plan + " (line 11): the test matrix needs the records of every plan "
            "point");
  EXPECT_EQ(error_of(Replace(good, "a,2,750,150,10,10,90,,", "a,2,750,150,10,10,90,")),
            csv + ": line 3: 8 cells; the header has 9");
  EXPECT_EQ(error_of(Replace(good, "a,1,750", "a,1,700")),
            csv + ": line 2, column speed_rpm: 700 is not the speed of point 'a' in " + plan + " (750 rpm)");
  EXPECT_EQ(error_of(Replace(good, "a,1,750,150,10", "a,1,750,150,20")),
            csv + ": line 2, column amplitude_Nm: 20 is not the amplitude of point 'a' in " + plan + " (10 Nm)");
  EXPECT_EQ(error_of(Replace(good, "a,2,750,150,10,10,90,,", "a,2,750,150,10,29,90,,")),
            csv + ": line 3, column f1_Hz: 29 Hz is also played in record 1 (the dataset would measure it twice)");
  EXPECT_EQ(error_of(Replace(good, "a,1,750,150,10,8.2,12,29,200", "a,1,750,150,10,29,12,29,200")),
            csv + ": line 2, column f2_Hz: 29 Hz is played twice in this record");
  EXPECT_EQ(error_of(Replace(good, "a,2,750", "a,1,750")),
            csv + ": line 3, column record: record 1 is listed twice (give each record its own number)");
  EXPECT_EQ(error_of(Replace(good, "a,2,750,150,10,10,90,,", "a,2,750,150,10,,,,")), csv + ": line 3: the record has no tones");
  EXPECT_EQ(error_of(Replace(good, "a,2,750,150,10,10,90,,", "a,2,750,150,10,10,,,")),
            csv + ": line 3, column phase1_deg: empty, but f1_Hz holds a tone");
  EXPECT_EQ(error_of(Replace(good, "a,2,750,150,10,10,90,,", "a,2,750,150,10,,90,,")),
            csv + ": line 3, column f1_Hz: empty, but phase1_deg holds a phase");
  EXPECT_EQ(error_of(Replace(good, "a,1,750,150,10,8.2,12,29,200", "a,1,750,150,10,8.2,12,600,200")),
            csv + ": line 2, column f2_Hz: 600 Hz is at or above Nyquist (512 Hz at fs = 1024 Hz)");
  EXPECT_EQ(error_of(Replace(good, "a,1,750,150,10,8.2,12", "a,1,750,150,10,8.25,12")),
            csv + ": line 2, column f1_Hz: 8.25 Hz is not on the df = 0.1 Hz grid (nearest 8.3 Hz)");
  EXPECT_EQ(error_of(Replace(good, "a,1,750,150,10,8.2,12", "a,1,750,150,10,-8.2,12")),
            csv + ": line 2, column f1_Hz: -8.2 Hz must be > 0");
  // the file itself (errors on the plan's records: line)
  try {
    ParseTestPlan(Replace(text, "records: m.csv", "records: nothere.csv"), plan);
    ADD_FAILURE() << "no PlanError";
  } catch (const PlanError& e) {
    EXPECT_EQ(std::string(e.what()),
              plan + ":8: records: cannot open test matrix '" + (dir / "nothere.csv").string() + "' (no such file)");
  }
  try {
    ParseTestPlan(Replace(text, "records: m.csv", "records: ."), plan);
    ADD_FAILURE() << "no PlanError";
  } catch (const PlanError& e) {
    EXPECT_EQ(std::string(e.what()), plan + ":8: records: test matrix '" + (dir / ".").string() + "' is not a file");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ttfit::signal
