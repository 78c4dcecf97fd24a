// Synthetic measurements (`ttfit synth`): a virtual test of a truth model plus what real
// measurements have. The truth model contains the rig (dyno speed controller, shafts), so the
// controller mode and rig modes come from the simulation itself; synth adds
//  * white Gaussian sensor noise on every channel (T_in, T_out, S_in, S_out) at a stated SNR:
//    sigma = rms(x - mean(x)) / 10^(snr_dB/20) per channel and record, from the noise-free
//    record (so coherence drops where a response is small relative to the channel's level);
//  * a first-order imbalance tone on T_out at output speed / 60 Hz (amplitude imbalance_Nm,
//    random phase per record; none at speed 0),
// seeded per record with MixSeed(seed, point, record, channel), so the output is bit-for-bit
// identical for a seed whatever the number of threads. Writes the dataset and the truth
// sidecar D.truth.yaml (docs/virtual_test.md).
#pragma once

#include "estimation/virtual_test/virtual_test.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ttfit::estimation {

struct SynthSettings {
  std::uint64_t seed = 1;
  std::optional<double> snr_dB = 40.0;    // nullopt = no noise
  double imbalance_Nm = 0.5;              // peak amplitude of the 1st-order tone on T_out
  std::vector<std::string> hidden_effects;  // from --hidden and the truth file's comment block
};

// Adds noise and the imbalance tone to one record (deterministic in seed, point, record).
void AddMeasurementEffects(const SynthSettings& s, std::size_t point, std::size_t record, double output_speed_rpm,
                           signal::RecordSignals& sig);

// The `# hidden_effects:` comment block of a truth file: the lines "#   - text" that follow a
// line "# hidden_effects:" (until the first line that is not such an item).
std::vector<std::string> ReadHiddenEffects(const std::string& yaml_text);

// "<dir>/D.h5" -> "<dir>/D.truth.yaml".
std::string TruthSidecarPath(const std::string& dataset_path);

struct SynthResult {
  VirtualTestResult test;
  std::string sidecar_path;
};

// Loads nothing: the caller passes the truth model, its file path and text. Runs the virtual
// test with the effects, writes the dataset (atomically) and the sidecar (atomically).
SynthResult RunSynth(const models::Model& truth, const std::string& truth_path, const std::string& truth_text,
                     const signal::TestPlan& plan, const std::string& plan_path, const SynthSettings& settings,
                     VirtualTestOptions options, const std::string& out_path);

// The sidecar text (YAML).
std::string FormatTruthSidecar(const models::Model& truth, const std::string& truth_path, const std::string& truth_text,
                               const std::string& plan_path, const SynthSettings& settings,
                               const std::string& dataset_path);

}  // namespace ttfit::estimation
