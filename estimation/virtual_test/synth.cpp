// ttfit synth: virtual test + sensor noise + imbalance tone + truth sidecar.
#include "estimation/virtual_test/synth.hpp"

#include "common/atomic_file.hpp"

#include "estimation/signal/multisine.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace ttfit::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;

double DynamicRms(const std::vector<double>& x) {
  if (x.empty()) return 0;
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size()));
}

void AddNoise(std::vector<double>& x, double snr_dB, std::uint64_t seed) {
  if (x.empty()) return;
  const double sigma = DynamicRms(x) / std::pow(10.0, snr_dB / 20.0);
  if (!(sigma > 0)) return;
  const std::vector<double> e = signal::GaussianNoise(x.size(), sigma, seed);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] += e[k];
}

void WriteTextAtomically(const std::string& path, const std::string& text) { WriteFileAtomically(path, text); }

std::string Shortest(double v) { return fmt::format("{}", v); }

}  // namespace

void AddMeasurementEffects(const SynthSettings& s, std::size_t point, std::size_t record, double output_speed_rpm,
                           signal::RecordSignals& sig) {
  const std::uint64_t rec_seed = signal::MixSeed(signal::MixSeed(s.seed, point), record);
  // Imbalance first: it is part of the measured torque, the noise level refers to the signal.
  const double f_imb = output_speed_rpm / 60.0;
  if (s.imbalance_Nm > 0 && f_imb > 0 && f_imb < sig.fs_Hz / 2) {
    std::mt19937_64 rng(signal::MixSeed(rec_seed, 100));
    const double phase = 2 * kPi * signal::Uniform01(rng);
    for (std::size_t k = 0; k < sig.t_out_Nm.size(); ++k) {
      const double t = static_cast<double>(k) / sig.fs_Hz;
      sig.t_out_Nm[k] += s.imbalance_Nm * std::sin(2 * kPi * f_imb * t + phase);
    }
  }
  if (s.snr_dB) {
    AddNoise(sig.t_in_Nm, *s.snr_dB, signal::MixSeed(rec_seed, 1));
    AddNoise(sig.t_out_Nm, *s.snr_dB, signal::MixSeed(rec_seed, 2));
    AddNoise(sig.s_in_rpm, *s.snr_dB, signal::MixSeed(rec_seed, 3));
    AddNoise(sig.s_out_rpm, *s.snr_dB, signal::MixSeed(rec_seed, 4));
  }
}

std::vector<std::string> ReadHiddenEffects(const std::string& yaml_text) {
  std::vector<std::string> out;
  std::istringstream in(yaml_text);
  std::string line;
  bool in_block = false;
  auto trim = [](std::string t) {
    const auto a = t.find_first_not_of(" \t\r");
    if (a == std::string::npos) return std::string();
    const auto b = t.find_last_not_of(" \t\r");
    return t.substr(a, b - a + 1);
  };
  while (std::getline(in, line)) {
    std::string t = trim(line);
    if (t.empty() || t[0] != '#') {
      in_block = false;
      continue;
    }
    t = trim(t.substr(1));
    if (t == "hidden_effects:") {
      in_block = true;
      continue;
    }
    if (in_block) {
      if (t.size() >= 2 && t[0] == '-' && (t[1] == ' ' || t[1] == '\t')) {
        out.push_back(trim(t.substr(1)));
      } else {
        in_block = false;
      }
    }
  }
  return out;
}

std::string TruthSidecarPath(const std::string& dataset_path) {
  std::filesystem::path p(dataset_path);
  p.replace_extension();
  return p.string() + ".truth.yaml";
}

std::string FormatTruthSidecar(const models::Model& truth, const std::string& truth_path, const std::string& truth_text,
                               const std::string& plan_path, const SynthSettings& settings,
                               const std::string& dataset_path) {
  YAML::Emitter e;
  e << YAML::Comment("ttfit synth truth sidecar: NOT read by any fitting command");
  e << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << "ttfit-truth";
  e << YAML::Key << "version" << YAML::Value << 1;
  e << YAML::Key << "dataset" << YAML::Value << std::filesystem::path(dataset_path).filename().string();
  e << YAML::Key << "model" << YAML::Value << truth.network->name;
  e << YAML::Key << "truth_file" << YAML::Value << truth_path;
  e << YAML::Key << "plan_file" << YAML::Value << plan_path;
  e << YAML::Key << "synth" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "seed" << YAML::Value << settings.seed;
  e << YAML::Key << "snr_dB" << YAML::Value;
  if (settings.snr_dB) {
    e << Shortest(*settings.snr_dB);
  } else {
    e << YAML::Null;
  }
  e << YAML::Key << "noise" << YAML::Value
    << "white Gaussian on T_in, T_out, S_in, S_out; sigma = dynamic RMS / 10^(snr_dB/20) per channel and record";
  e << YAML::Key << "imbalance_Nm" << YAML::Value << Shortest(settings.imbalance_Nm);
  e << YAML::Key << "imbalance" << YAML::Value << "first order (output speed / 60 Hz) on T_out, random phase per record";
  e << YAML::EndMap;
  e << YAML::Key << "hidden_effects" << YAML::Value << YAML::BeginSeq;
  for (const auto& h : settings.hidden_effects) e << h;
  e << YAML::EndSeq;
  e << YAML::Key << "parameters" << YAML::Value << YAML::BeginSeq;
  const auto& ps = truth.parameters;
  for (int i = 0; i < ps.size(); ++i) {
    const auto& info = ps.info(i);
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "path" << YAML::Value << info.path;
    e << YAML::Key << "si" << YAML::Value << Shortest(ps[i]);
    e << YAML::Key << "si_unit" << YAML::Value << models::SiUnit(info.quantity);
    if (!info.user_unit.empty()) {
      double uv = ps[i];
      try {
        uv = models::FromSi(ps[i], info.user_unit, info.quantity);
      } catch (const std::exception&) {
      }
      e << YAML::Key << "value" << YAML::Value << Shortest(uv);
      e << YAML::Key << "unit" << YAML::Value << info.user_unit;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  // a variant truth (docs/model_format.md "Variants") as the whole model it stands for: the
  // sidecar records the truth without the base file beside it
  e << YAML::Key << "truth_text" << YAML::Value << YAML::Literal << models::FlattenModelText(truth_text, truth_path);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error(fmt::format("truth sidecar: YAML emitter error: {}", e.GetLastError()));
  return std::string(e.c_str()) + "\n";
}

SynthResult RunSynth(const models::Model& truth, const std::string& truth_path, const std::string& truth_text,
                     const signal::TestPlan& plan, const std::string& plan_path, const SynthSettings& settings,
                     VirtualTestOptions options, const std::string& out_path) {
  if (settings.snr_dB && !std::isfinite(*settings.snr_dB)) {
    throw std::invalid_argument(fmt::format("synth: --snr-db must be finite (got {})", *settings.snr_dB));
  }
  if (!(settings.imbalance_Nm >= 0) || !std::isfinite(settings.imbalance_Nm)) {
    throw std::invalid_argument(fmt::format("synth: --imbalance must be >= 0 Nm (got {})", settings.imbalance_Nm));
  }
  SynthSettings s = settings;
  for (const auto& h : ReadHiddenEffects(truth_text)) s.hidden_effects.push_back(h);
  RecordHook inner = options.record_hook;
  options.record_hook = [s, inner](std::size_t p, std::size_t r, const signal::OperatingPoint& op,
                                   signal::RecordSignals& sig) {
    if (inner) inner(p, r, op, sig);
    AddMeasurementEffects(s, p, r, op.speed_rpm, sig);
  };
  SynthResult res;
  res.test = RunVirtualTest(truth, plan, options);
  res.test.dataset.description = fmt::format("synthetic measurement of truth model {} (seed {}, SNR {} dB)",
                                             truth.network->name, s.seed,
                                             s.snr_dB ? Shortest(*s.snr_dB) : std::string("inf"));
  data::WriteDataset(res.test.dataset, out_path);
  res.sidecar_path = TruthSidecarPath(out_path);
  WriteTextAtomically(res.sidecar_path, FormatTruthSidecar(truth, truth_path, truth_text, plan_path, s, out_path));
  return res;
}

}  // namespace ttfit::estimation
