// Virtual test: the processed TTFRF of linear models equals their linear FRF; determinism;
// plan validation. Time integration here is an RK4 integration of the model's own linear
// state space (exact for these linear models to ~1e-8), injected through
// VirtualTestOptions::simulator, so the pipeline (settle, sampling, channel mapping, lab
// processing, collection) is tested independently of the CVODE back end.
#include "estimation/virtual_test/synth.hpp"
#include "estimation/virtual_test/virtual_test.hpp"

#include "estimation/data/dataset.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ttfit::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;

// x' = A x + B u, y = C x + D u about the steady state (mean 0 here, so y is the signal).
class LinearRk4 final : public RecordSimulator {
 public:
  explicit LinearRk4(const models::Assembly& a) : ss_(models::ComputeStateSpace(a)) { ResetToSteadyState(); }
  void ResetToSteadyState() override {
    x_ = Eigen::VectorXd::Zero(ss_.A.rows());
    t_ = 0;
  }
  models::SimulationResult Run(std::span<const double> times, const std::vector<std::string>& signals,
                               const std::function<double(double)>& u) override {
    models::SimulationResult r;
    std::vector<int> rows;
    for (const auto& s : signals) {
      int row = -1;
      for (size_t i = 0; i < ss_.output_names.size(); ++i) {
        if (ss_.output_names[i] == s) row = static_cast<int>(i);
      }
      if (row < 0) throw std::invalid_argument("LinearRk4: unknown signal " + s);
      rows.push_back(row);
    }
    r.names = signals;
    r.values.assign(signals.size(), {});
    auto f = [&](double t, const Eigen::VectorXd& x) -> Eigen::VectorXd {
      return ss_.A * x + ss_.B.col(0) * u(t);
    };
    for (double target : times) {
      const int m = std::max(1, static_cast<int>(std::ceil((target - t_) * 8192.0 - 1e-9)));
      const double h = (target - t_) / m;
      for (int k = 0; k < m; ++k) {
        const Eigen::VectorXd k1 = f(t_, x_);
        const Eigen::VectorXd k2 = f(t_ + h / 2, x_ + h / 2 * k1);
        const Eigen::VectorXd k3 = f(t_ + h / 2, x_ + h / 2 * k2);
        const Eigen::VectorXd k4 = f(t_ + h, x_ + h * k3);
        x_ += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        t_ += h;
        ++r.rhs_evaluations;
      }
      t_ = target;
      r.time_s.push_back(target);
      const double ut = u(target);
      for (size_t i = 0; i < rows.size(); ++i) {
        r.values[i].push_back(ss_.C.row(rows[i]).dot(x_) + ss_.D(rows[i], 0) * ut);
      }
    }
    return r;
  }

 private:
  models::StateSpace ss_;
  Eigen::VectorXd x_;
  double t_ = 0;
};

SimulatorFactory Rk4Factory() {
  return [](const models::Assembly& a, const models::SimulationOptions&) -> std::unique_ptr<RecordSimulator> {
    return std::make_unique<LinearRk4>(a);
  };
}

// fs 2048 Hz, df 0.5 Hz (blocks of 2 s), 4 s records (3 Hann blocks at 50 %), tri-tones
// spaced over 2..38 Hz (13 tones, 5 records), mean torque 0 (the chapter-2 dyno has no speed
// controller: a mean torque would accelerate it without bound).
const char* kPlan = R"(name: vt_small
sampling: {fs: 2048 Hz, settle: 1 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
frequencies: {start: 2 Hz, stop: 38 Hz, step: 3 Hz}
excitation: {tones_per_record: 3, grouping: spaced, phases: random, seed: 42}
points:
  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 5 Nm, label: rest_5Nm}
)";

std::string ModelPath(const char* name) { return std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + name; }

VirtualTestOptions Rk4Options() {
  VirtualTestOptions o;
  o.simulator = Rk4Factory();
  return o;
}

void ExpectMatchesLinearFrf(const char* model_file, const VirtualTestOptions& options, const char* backend) {
  const models::Model model = models::LoadModel(ModelPath(model_file));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  const VirtualTestResult res = RunVirtualTest(model, plan, options);
  ASSERT_EQ(res.dataset.points.size(), 1u);
  const data::MeasuredPoint& p = res.dataset.points[0];
  ASSERT_EQ(p.frequency_Hz.size(), plan.frequencies_Hz.size());
  EXPECT_EQ(res.dataset.hardware, model.network->name);
  // Settle: the slowest mode's tau sets it (2-DOF: tau = 2 J_eff / c ~ 0.74 s -> ~6.8 s).
  EXPECT_GT(res.points[0].settle_s, 9.0 * res.points[0].slowest_tau_s);

  models::OperatingPoint op;
  op.amplitude_Nm = 5;
  const models::Assembly a(*model.network, model.parameters.values(), op);
  const models::Ttfrf ref = models::ComputeTtfrf(a, p.frequency_Hz);
  double worst_mag = 0, worst_phase = 0;
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    const double rel = std::abs(p.ttfrf[i] / ref.magnitude[i] - 1);
    double dphi = std::remainder(p.phase_deg[i] - ref.phase_deg[i], 360.0);
    worst_mag = std::max(worst_mag, rel);
    worst_phase = std::max(worst_phase, std::abs(dphi));
    EXPECT_LT(rel, 0.005) << model_file << " at " << p.frequency_Hz[i] << " Hz";
    EXPECT_LT(std::abs(dphi), 1.0) << model_file << " at " << p.frequency_Hz[i] << " Hz";
    EXPECT_GT(p.coherence[i], 0.999999);
  }
  std::printf("[ %s, %s ] worst |TTFRF| error %.3g %%, worst phase error %.3g deg, settle %.2f s, %.2f s wall\n",
              model_file, backend, 100 * worst_mag, worst_phase, res.points[0].settle_s, res.wall_time_s);
}

TEST(VirtualTest, Dyno2DofMatchesLinearFrf) { ExpectMatchesLinearFrf("dyno_2dof.yaml", Rk4Options(), "rk4"); }
TEST(VirtualTest, PtvaSunMatchesLinearFrf) { ExpectMatchesLinearFrf("ptva_sun.yaml", Rk4Options(), "rk4"); }
// The production path: models::Simulator (CVODE) at its default tolerances.
TEST(VirtualTest, Dyno2DofCvodeMatchesLinearFrf) { ExpectMatchesLinearFrf("dyno_2dof.yaml", {}, "cvode"); }
TEST(VirtualTest, PtvaSunCvodeMatchesLinearFrf) { ExpectMatchesLinearFrf("ptva_sun.yaml", {}, "cvode"); }

TEST(VirtualTest, OutputIndependentOfThreadCount) {
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof.yaml"));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  VirtualTestOptions o1 = Rk4Options(), o3 = Rk4Options();
  o1.threads = 1;
  o3.threads = 3;
  o1.keep_raw = o3.keep_raw = true;
  const auto a = RunVirtualTest(model, plan, o1).dataset.points[0];
  const auto b = RunVirtualTest(model, plan, o3).dataset.points[0];
  EXPECT_EQ(a.ttfrf, b.ttfrf);
  EXPECT_EQ(a.phase_deg, b.phase_deg);
  ASSERT_EQ(a.records.size(), 5u);
  EXPECT_EQ(a.records[2].t_out_Nm, b.records[2].t_out_Nm);
  // The recorded input of a model without a T_in sensor is the excitation torque itself.
  EXPECT_EQ(a.records[0].t_in_Nm, signal::RecordTorque_Nm(plan, 0, 0));
}

// The processed point says which tones were played together and with which excitation phase:
// tone f of plan record k (1-based) gets record k and that record's phase of f.
TEST(VirtualTest, EveryToneCarriesItsPlanRecordAndExcitationPhase) {
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof.yaml"));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  const data::MeasuredPoint p = RunVirtualTest(model, plan, Rk4Options()).dataset.points.at(0);
  const auto records = plan.RecordsAt(0);
  ASSERT_EQ(records.size(), 5u);
  ASSERT_EQ(p.record.size(), p.frequency_Hz.size());
  ASSERT_EQ(p.tone_phase_deg.size(), p.frequency_Hz.size());
  std::size_t found = 0;
  for (std::size_t k = 0; k < records.size(); ++k) {
    EXPECT_EQ(records[k].index, static_cast<int>(k + 1));
    for (std::size_t j = 0; j < records[k].tones_Hz.size(); ++j) {
      for (std::size_t i = 0; i < p.frequency_Hz.size(); ++i) {
        if (std::abs(p.frequency_Hz[i] - records[k].tones_Hz[j]) > 1e-9) continue;
        SCOPED_TRACE(p.frequency_Hz[i]);
        EXPECT_EQ(p.record[i], records[k].index);
        EXPECT_EQ(p.tone_phase_deg[i], records[k].phases_deg[j]);
        ++found;
      }
    }
  }
  EXPECT_EQ(found, p.frequency_Hz.size());
  // tri-tones: three tones per record number (13 tones: 3, 3, 3, 2, 2)
  EXPECT_EQ(std::count(p.record.begin(), p.record.end(), 1), 3);
}

TEST(VirtualTest, SimulateDatasetPointUsesGivenParameters) {
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof.yaml"));
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  std::vector<double> params = model.parameters.values();
  params[static_cast<size_t>(model.parameters.Index("shaft.stiffness"))] *= 1.2;
  const data::MeasuredPoint p = SimulateDatasetPoint(model, params, plan, 0, Rk4Options());
  const models::Assembly a(*model.network, params, models::OperatingPoint{0, 0, 5});
  const models::Ttfrf ref = models::ComputeTtfrf(a, p.frequency_Hz);
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) EXPECT_NEAR(p.ttfrf[i] / ref.magnitude[i], 1.0, 0.005);
  EXPECT_THROW(SimulateDatasetPoint(model, params, plan, 1, Rk4Options()), std::out_of_range);
}

TEST(VirtualTest, BadPlanIsRejectedBeforeSimulating) {
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof.yaml"));
  signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  int calls = 0;
  VirtualTestOptions o;
  o.simulator = [&calls](const models::Assembly& a, const models::SimulationOptions&) -> std::unique_ptr<RecordSimulator> {
    ++calls;
    return std::make_unique<LinearRk4>(a);
  };
  signal::TestPlan above = plan;
  above.records[1].tones_Hz.back() = 1100;  // fs/2 = 1024 Hz
  try {
    RunVirtualTest(model, above, o);
    FAIL() << "tone above Nyquist accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Nyquist"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("record 2"), std::string::npos) << e.what();
  }
  signal::TestPlan shortrec = plan;
  shortrec.record_s = 1.5;  // one block is 1/df = 2 s
  try {
    RunVirtualTest(model, shortrec, o);
    FAIL() << "record shorter than a block accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too short"), std::string::npos) << e.what();
  }
  signal::TestPlan offgrid = plan;
  offgrid.records[0].tones_Hz[0] = 2.25;
  EXPECT_THROW(RunVirtualTest(model, offgrid, o), std::invalid_argument);
  EXPECT_EQ(calls, 0);
}

// A test matrix (`records:` CSV) whose points play different tones: every point is simulated
// with its own records, and a tone above Nyquist at any point is refused before simulating.
TEST(VirtualTest, ExplicitRecordsPerPoint) {
  const auto dir = std::filesystem::temp_directory_path() / ("ttfit_vt_matrix_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "m.csv") << "point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg\n"
                                  "a,1,0,0,5,4,10,17,200\n"
                                  "a,2,0,0,5,9.5,45,,\n"
                                  "b,1,0,0,3,6,300,23,90\n";
  std::ofstream(dir / "plan.yaml") << "name: vt_matrix\n"
                                      "sampling: {fs: 2048 Hz, settle: 1 s, record: 4 s}\n"
                                      "spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}\n"
                                      "records: m.csv\n"
                                      "points:\n"
                                      "  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 5 Nm, label: a}\n"
                                      "  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 3 Nm, label: b}\n";
  const signal::TestPlan plan = signal::LoadTestPlan((dir / "plan.yaml").string());
  std::filesystem::remove_all(dir);
  ASSERT_EQ(plan.point_records.size(), 2u);
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof.yaml"));
  VirtualTestOptions o = Rk4Options();
  o.keep_raw = true;
  const VirtualTestResult res = RunVirtualTest(model, plan, o);
  ASSERT_EQ(res.dataset.points.size(), 2u);
  const std::vector<std::vector<double>> tones{{4, 9.5, 17}, {6, 23}};
  for (std::size_t p = 0; p < 2; ++p) {
    const data::MeasuredPoint& m = res.dataset.points[p];
    EXPECT_EQ(m.frequency_Hz, tones[p]);
    ASSERT_EQ(m.records.size(), plan.RecordsAt(p).size());
    for (std::size_t r = 0; r < m.records.size(); ++r) EXPECT_EQ(m.records[r].t_in_Nm, signal::RecordTorque_Nm(plan, p, r));
    models::OperatingPoint op;
    op.amplitude_Nm = plan.points[p].amplitude_Nm;
    const models::Assembly a(*model.network, model.parameters.values(), op);
    const models::Ttfrf ref = models::ComputeTtfrf(a, m.frequency_Hz);
    for (std::size_t i = 0; i < m.frequency_Hz.size(); ++i) EXPECT_NEAR(m.ttfrf[i] / ref.magnitude[i], 1.0, 0.005);
  }
  signal::TestPlan above = plan;
  above.point_records[1][0].tones_Hz.back() = 1100;  // fs/2 = 1024 Hz, at point b only
  int calls = 0;
  o.simulator = [&calls](const models::Assembly& a, const models::SimulationOptions&) -> std::unique_ptr<RecordSimulator> {
    ++calls;
    return std::make_unique<LinearRk4>(a);
  };
  try {
    RunVirtualTest(model, above, o);
    FAIL() << "tone above Nyquist accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record 1: tone 1100 Hz is at or above Nyquist"), std::string::npos) << e.what();
  }
  EXPECT_EQ(calls, 0);
}

// ---- synth -------------------------------------------------------------------------------

TEST(Synth, NoiseHasTheStatedSnr) {
  // A 4-channel record of n samples; the measured SNR of the added noise is
  // 20 log10(rms_dyn / rms(noise)). rms(noise)^2 of n Gaussian samples has relative standard
  // deviation sqrt(2/n), so the SNR estimate has standard deviation 8.686/sqrt(2n) dB
  // (n = 8192: 0.068 dB); tolerance 5 sigma = 0.34 dB.
  const size_t n = 8192;
  signal::RecordSignals clean;
  clean.fs_Hz = 2048;
  for (size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / 2048;
    clean.t_in_Nm.push_back(150 + 10 * std::sin(2 * kPi * 5 * t));
    clean.t_out_Nm.push_back(150 + 3 * std::sin(2 * kPi * 5 * t + 1));
    clean.s_in_rpm.push_back(1000 + 2 * std::sin(2 * kPi * 5 * t + 2));
    clean.s_out_rpm.push_back(1000 + 0.5 * std::sin(2 * kPi * 5 * t + 3));
  }
  SynthSettings s;
  s.seed = 99;
  s.snr_dB = 40;
  s.imbalance_Nm = 0;
  signal::RecordSignals noisy = clean;
  AddMeasurementEffects(s, 0, 3, 1000, noisy);
  auto snr = [](const std::vector<double>& c, const std::vector<double>& y) {
    double m = 0;
    for (double v : c) m += v;
    m /= c.size();
    double sc = 0, se = 0;
    for (size_t k = 0; k < c.size(); ++k) {
      sc += (c[k] - m) * (c[k] - m);
      se += (y[k] - c[k]) * (y[k] - c[k]);
    }
    return 10 * std::log10(sc / se);
  };
  const double tol = 5 * 8.686 / std::sqrt(2.0 * n);
  EXPECT_NEAR(snr(clean.t_in_Nm, noisy.t_in_Nm), 40, tol);
  EXPECT_NEAR(snr(clean.t_out_Nm, noisy.t_out_Nm), 40, tol);
  EXPECT_NEAR(snr(clean.s_in_rpm, noisy.s_in_rpm), 40, tol);
  EXPECT_NEAR(snr(clean.s_out_rpm, noisy.s_out_rpm), 40, tol);
  std::printf("[ snr ] measured %.3f %.3f %.3f %.3f dB (stated 40, tol %.2f)\n", snr(clean.t_in_Nm, noisy.t_in_Nm),
              snr(clean.t_out_Nm, noisy.t_out_Nm), snr(clean.s_in_rpm, noisy.s_in_rpm),
              snr(clean.s_out_rpm, noisy.s_out_rpm), tol);
  // The imbalance tone: amplitude imbalance_Nm at speed/60 Hz on T_out only.
  SynthSettings imb;
  imb.snr_dB.reset();
  imb.imbalance_Nm = 0.5;
  signal::RecordSignals with = clean;
  AddMeasurementEffects(imb, 0, 0, 1500, with);  // 25 Hz
  EXPECT_EQ(with.t_in_Nm, clean.t_in_Nm);
  std::vector<double> d(n);
  for (size_t k = 0; k < n; ++k) d[k] = with.t_out_Nm[k] - clean.t_out_Nm[k];
  double amp2 = 0;
  for (double v : d) amp2 += v * v;
  EXPECT_NEAR(std::sqrt(2 * amp2 / n), 0.5, 1e-9);  // 100 whole periods in 4 s
}

TEST(Synth, HiddenEffectsCommentBlock) {
  const std::string text =
      "# truth\n# hidden_effects:\n#   - speed-dependent friction\n#   - ATF damping 0.05 Nm/rpm\n# other\nmodel: x\n";
  EXPECT_EQ(ReadHiddenEffects(text), (std::vector<std::string>{"speed-dependent friction", "ATF damping 0.05 Nm/rpm"}));
  EXPECT_EQ(TruthSidecarPath("/a/b/D.h5"), "/a/b/D.truth.yaml");
}

std::string Slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A variant truth's sidecar holds the whole model it stands for: its truth_text loads alone (no
// base beside it) to the truth's values and pins.
TEST(Synth, SidecarOfAVariantTruthHoldsTheWholeModel) {
  const auto dir = std::filesystem::temp_directory_path() / ("ttfit_vt_variant_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string truth_path = (dir / "truth.yaml").string();
  const std::string truth_text = "base: " + ModelPath("ptva_sun.yaml") + "\nmodel: variant_truth\nset: {shaft.stiffness: 1300 Nm/rad}\n";
  std::ofstream(truth_path) << truth_text;
  const models::Model truth = models::LoadModelFromString(truth_text, truth_path);
  const std::string side = FormatTruthSidecar(truth, truth_path, truth_text, "plan.yaml", SynthSettings{}, "D.h5");
  const YAML::Node y = YAML::Load(side);
  const std::string recorded = y["truth_text"].as<std::string>();
  EXPECT_EQ(recorded.find("\nbase:"), std::string::npos);
  const models::Model back = models::LoadModelFromString(recorded, "elsewhere.yaml");
  ASSERT_EQ(back.parameters.size(), truth.parameters.size());
  for (int i = 0; i < truth.parameters.size(); ++i) EXPECT_EQ(back.parameters[i], truth.parameters[i]) << truth.parameters.info(i).path;
  EXPECT_EQ(back.network->name, "variant_truth");
  std::filesystem::remove_all(dir);
}

TEST(Synth, DeterministicForASeedAndSidecarComplete) {
  const std::string truth_path = ModelPath("ptva_sun.yaml");
  const std::string truth_text = "# hidden_effects:\n#   - none (test)\n" + Slurp(truth_path);
  const models::Model truth = models::LoadModelFromString(truth_text, truth_path);
  const signal::TestPlan plan = signal::ParseTestPlan(kPlan, "inline_plan.yaml");
  const auto dir = std::filesystem::temp_directory_path() / ("ttfit_vt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SynthSettings s;
  s.seed = 7;
  s.hidden_effects = {"from --hidden"};
  auto run = [&](const std::string& name, std::uint64_t seed, unsigned threads) {
    SynthSettings ss = s;
    ss.seed = seed;
    VirtualTestOptions o = Rk4Options();
    o.threads = threads;
    o.keep_raw = true;
    return RunSynth(truth, truth_path, truth_text, plan, "inline_plan.yaml", ss, o, (dir / name).string());
  };
  // Same file name in different directories, so the sidecars (which name the dataset) compare.
  for (const char* d : {"a", "b", "c"}) std::filesystem::create_directories(dir / d);
  run("a/D.h5", 7, 1);
  run("b/D.h5", 7, 2);
  run("c/D.h5", 8, 2);
  const data::Dataset a = data::ReadDataset((dir / "a" / "D.h5").string());
  const data::Dataset b = data::ReadDataset((dir / "b" / "D.h5").string());
  const data::Dataset c = data::ReadDataset((dir / "c" / "D.h5").string());
  EXPECT_EQ(a.points[0].ttfrf, b.points[0].ttfrf);
  EXPECT_EQ(a.points[0].coherence, b.points[0].coherence);
  EXPECT_EQ(a.points[0].records[4].t_out_Nm, b.points[0].records[4].t_out_Nm);
  EXPECT_NE(a.points[0].ttfrf, c.points[0].ttfrf);
  EXPECT_NE(a.points[0].records[4].t_in_Nm, c.points[0].records[4].t_in_Nm);
  // Noise makes the coherence < 1 but close at 40 dB.
  for (double g : a.points[0].coherence) {
    EXPECT_LT(g, 1.0);
    EXPECT_GT(g, 0.99);
  }
  const std::string side_a = Slurp((dir / "a" / "D.truth.yaml").string());
  EXPECT_EQ(side_a, Slurp((dir / "b" / "D.truth.yaml").string()));
  const YAML::Node y = YAML::Load(side_a);
  EXPECT_EQ(y["model"].as<std::string>(), "ptva_sun");
  EXPECT_EQ(y["truth_file"].as<std::string>(), truth_path);
  EXPECT_EQ(y["truth_text"].as<std::string>(), truth_text);
  EXPECT_EQ(y["synth"]["seed"].as<std::uint64_t>(), 7u);
  EXPECT_EQ(y["synth"]["snr_dB"].as<double>(), 40.0);
  ASSERT_EQ(y["hidden_effects"].size(), 2u);
  EXPECT_EQ(y["hidden_effects"][0].as<std::string>(), "from --hidden");
  EXPECT_EQ(y["hidden_effects"][1].as<std::string>(), "none (test)");
  ASSERT_EQ(static_cast<int>(y["parameters"].size()), truth.parameters.size());
  for (int i = 0; i < truth.parameters.size(); ++i) {
    EXPECT_EQ(y["parameters"][i]["path"].as<std::string>(), truth.parameters.info(i).path);
    EXPECT_EQ(y["parameters"][i]["si"].as<double>(), truth.parameters[i]);  // round-trip formatting
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "a" / "D.h5.tmp"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a" / "D.truth.yaml.tmp"));
  std::printf("[ synth ] HDF5 files byte-identical for the same seed: %s\n",
              Slurp((dir / "a" / "D.h5").string()) == Slurp((dir / "b" / "D.h5").string()) ? "yes" : "no");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ttfit::estimation
