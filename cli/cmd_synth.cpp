// `ttfit synth TRUTH.yaml --plan PLAN.yaml --out D.h5 [--seed N] [--snr-db 40] [--imbalance-Nm 0.5]
//  [--hidden TEXT]... [--raw] [--threads N]`: a virtual test of the truth model plus sensor noise
// and a first-order imbalance tone; writes D.h5 and D.truth.yaml (docs/virtual_test.md).
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/synth.hpp"
#include "models/model_loader.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::cli {
namespace {

struct SynthOptions {
  std::string truth_path, plan_path, out_path;
  std::uint64_t seed = 1;
  double snr_dB = 40;
  bool no_noise = false;
  double imbalance_Nm = 0.5;
  std::vector<std::string> hidden;
  bool raw = false;
  std::string steady_state = "settle";
  unsigned threads = 0;
};

std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::invalid_argument(fmt::format("{}: cannot open the truth model", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

CommandAction SetupSynth(CLI::App& sub) {
  auto o = std::make_shared<SynthOptions>();
  sub.add_option("truth", o->truth_path, "truth model (TRUTH.yaml, with the rig)")->required();
  sub.add_option("--plan", o->plan_path, "test plan (PLAN.yaml)")->required();
  sub.add_option("--out,-o", o->out_path, "dataset to write (.h5, or .csv without --raw)")->required();
  sub.add_option("--seed", o->seed, "noise seed, 0..2^64-1 (the output is bit-for-bit reproducible for a seed)")
      ->check(Unsigned64());
  sub.add_option("--snr-db", o->snr_dB, "sensor SNR in dB on every channel (dynamic RMS / noise RMS), in [-40, 300]")
      ->check(Real(-40, 300, "dB"));
  sub.add_flag("--no-noise", o->no_noise, "no sensor noise");
  sub.add_option("--imbalance-Nm", o->imbalance_Nm, "peak amplitude of the 1st-order imbalance tone on T_out (Nm), in [0, 1e7]")
      ->check(Real(0, 1e7, "Nm"));
  sub.add_option("--hidden", o->hidden, "a hidden effect to record in the truth sidecar (repeatable)");
  sub.add_flag("--raw", o->raw, "keep the raw time records in the dataset");
  sub.add_option("--steady-state", o->steady_state,
                 "settle: each record after the settle time, from rest, as the rig and the shipped datasets (default); "
                 "periodic: from its periodic steady state")
      ->capture_default_str()
      ->check(CLI::IsMember({"periodic", "settle"}));
  sub.add_option("--threads", o->threads, "worker threads, 0..1024 (default 0: all cores)")->check(Integer(0, kMaxThreads));
  return [o]() -> int {
    CheckOutputFile("--out", o->out_path,
                    o->raw ? std::vector<std::string>{".h5", ".hdf5"} : std::vector<std::string>{".h5", ".hdf5", ".csv"},
                    false);
    const std::string text = ReadText(o->truth_path);
    const models::Model truth = models::LoadModelFromString(text, o->truth_path);
    const signal::TestPlan plan = signal::LoadTestPlan(o->plan_path);
    estimation::SynthSettings s;
    s.seed = o->seed;
    if (o->no_noise) {
      s.snr_dB.reset();
    } else {
      s.snr_dB = o->snr_dB;
    }
    s.imbalance_Nm = o->imbalance_Nm;
    s.hidden_effects = o->hidden;
    estimation::VirtualTestOptions vo;
    vo.simulator = estimation::CvodeSimulatorFactory();
    vo.keep_raw = o->raw;
    vo.threads = o->threads;
    vo.progress = true;
    vo.periodic = o->steady_state == "periodic";
    const auto r = estimation::RunSynth(truth, o->truth_path, text, plan, o->plan_path, s, vo, o->out_path);
    std::fprintf(stderr, "ttfit synth: %zu points -> %s, truth -> %s (%.2f s)\n", r.test.dataset.points.size(),
                 o->out_path.c_str(), r.sidecar_path.c_str(), r.test.wall_time_s);
    return kExitOk;
  };
}

const RegisterCommand kRegisterSynth{"synth", "synthetic measurement: virtual test of a truth model + noise + imbalance",
                                     SetupSynth};

}  // namespace
}  // namespace ttfit::cli
