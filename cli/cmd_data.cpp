// `ttfit data info FILE [--json]` and `ttfit data convert IN... OUT [--drop-records]`:
// inspect and convert ttfit-dataset files (.h5/.hdf5, .csv, .mat import with sidecar).
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/signal/frf.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::cli {
namespace {

struct DataOptions {
  std::string info_file;
  bool json = false;
  std::vector<std::string> convert_files;  // IN... OUT
  bool uff_binary = false;
  bool drop_records = false;
  bool process = false;
  double df_Hz = 0;  // 0: DefaultProcessResolution of the records
  double overlap = 0.5;
  std::string window = "hann";
};

nlohmann::json SummaryJson(const data::DatasetSummary& s) {
  nlohmann::json j;
  j["hardware"] = s.hardware;
  j["description"] = s.description;
  j["n_points"] = s.n_points;
  j["n_frequencies"] = s.n_frequencies;
  j["n_records"] = s.n_records;
  j["points"] = nlohmann::json::array();
  for (const auto& p : s.points) {
    nlohmann::json q;
    q["id"] = p.id;
    q["output_speed_rpm"] = p.output_speed_rpm;
    q["mean_torque_Nm"] = p.mean_torque_Nm;
    q["dynamic_torque_Nm"] = p.dynamic_torque_Nm;
    q["clutch"] = p.clutch;
    q["input_speed_rpm"] = p.input_speed_rpm ? nlohmann::json(*p.input_speed_rpm) : nullptr;
    q["speed_ratio"] = p.speed_ratio ? nlohmann::json(*p.speed_ratio) : nullptr;
    q["excitation"] = p.excitation ? nlohmann::json(*p.excitation) : nullptr;
    q["label"] = p.label ? nlohmann::json(*p.label) : nullptr;
    q["processing"] = p.processing ? nlohmann::json(*p.processing) : nullptr;
    q["n_frequencies"] = p.n_frequencies;
    q["f_min_Hz"] = p.n_frequencies ? nlohmann::json(p.f_min_Hz) : nullptr;
    q["f_max_Hz"] = p.n_frequencies ? nlohmann::json(p.f_max_Hz) : nullptr;
    q["has_phase"] = p.has_phase;
    q["has_coherence"] = p.has_coherence;
    q["has_speed_frf"] = p.has_speed_frf;
    q["has_record"] = p.has_record;
    q["has_tone_phase"] = p.has_tone_phase;
    q["n_records"] = p.n_records;
    j["points"].push_back(std::move(q));
  }
  return j;
}

int RunInfo(const DataOptions& o) {
  const data::Dataset d = data::ReadDataset(o.info_file);
  const data::DatasetSummary s = data::Summarize(d);
  if (o.json) {
    std::fputs((SummaryJson(s).dump(2) + "\n").c_str(), stdout);
  } else {
    std::fputs(fmt::format("file:        {}\n", o.info_file).c_str(), stdout);
    std::fputs(data::FormatSummary(s).c_str(), stdout);
  }
  return kExitOk;
}

int RunConvert(const DataOptions& o) {
  const std::vector<std::string>& f = o.convert_files;
  if (f.size() < 2) throw std::invalid_argument("data convert: give IN... OUT (at least two files)");
  const std::string& out = f.back();
  CheckOutputFile("OUT", out, {".h5", ".hdf5", ".csv", ".uff", ".unv", ".mat"}, false);
  if (o.uff_binary && data::FormatFromPath(out) != data::FileFormat::Uff) {
    throw std::invalid_argument(fmt::format("--uff-binary: OUT {} is not a .uff or .unv file", out));
  }
  data::Dataset merged;
  std::string first;
  for (std::size_t k = 0; k + 1 < f.size(); ++k) {
    data::Dataset d = data::ReadDataset(f[k]);
    if (k == 0) {
      merged = std::move(d);
      first = f[k];
      continue;
    }
    if (d.hardware != merged.hardware) {
      throw std::invalid_argument(fmt::format(
          "{}: hardware \"{}\" differs from \"{}\" in {} (one dataset per hardware campaign)",
          f[k], d.hardware, merged.hardware, first));
    }
    for (auto& p : d.points) {
      if (merged.FindPoint(p.id)) {
        throw std::invalid_argument(fmt::format("{}: point {}: duplicate point id (already in {})",
                                                f[k], p.id, first));
      }
      merged.points.push_back(std::move(p));
    }
  }
  if (o.process) {
    signal::SpectralSettings settings;
    settings.df_Hz = o.df_Hz > 0 ? o.df_Hz : data::DefaultProcessResolution(merged, f.front());
    settings.overlap = o.overlap;
    settings.window = signal::ParseWindow(o.window);
    for (auto& p : merged.points) {
      if (p.records.empty()) continue;
      try {
        data::ProcessRecords(p, settings);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("{}: {} (--process with --df {} Hz, --overlap {}; change --df)", f.front(),
                                                e.what(), settings.df_Hz, settings.overlap));
      }
    }
  }
  if (o.drop_records) data::DropRecords(merged);
  if (data::FormatFromPath(out) == data::FileFormat::Mat) {
    const auto files = data::ExportMat(merged, out);
    std::fputs(fmt::format("wrote {} MATLAB v7.3 file{} with their sidecars: {}{}\n", files.size(), files.size() == 1 ? "" : "s",
                           files.front(), files.size() > 1 ? fmt::format(" ... {}", files.back()) : "")
                   .c_str(),
               stdout);
    return kExitOk;
  }
  if (o.uff_binary) {
    data::WriteDatasetUffBinary(merged, out);
  } else {
    data::WriteDataset(merged, out);
  }
  std::size_t n = merged.points.size();
  std::fputs(fmt::format("wrote {} ({} point{})\n", out, n, n == 1 ? "" : "s").c_str(), stdout);
  return kExitOk;
}

CommandAction Setup(CLI::App& sub) {
  auto o = std::make_shared<DataOptions>();
  sub.require_subcommand(1);
  CLI::App* info = sub.add_subcommand(
      "info", "Summarise a dataset: points, operating conditions, frequency ranges, optional "
              "columns and raw records");
  info->add_option("FILE", o->info_file, "dataset (.h5, .hdf5, .csv, .uff/.unv, or .mat with FILE.yaml)")
      ->required();
  info->add_flag("--json", o->json, "print the summary as JSON");
  CLI::App* convert = sub.add_subcommand(
      "convert", "Convert between dataset formats (.h5/.hdf5, .csv, .uff/.unv UFF58, .mat: MATLAB v7.3 in the lab's layout, one file per point); several "
                 "inputs of the same hardware are merged into one output");
  convert->add_option("FILES", o->convert_files, "IN... OUT")->required();
  convert->add_flag("--uff-binary", o->uff_binary, "write binary UFF58 (58b, every frequency exact) to a .uff/.unv OUT");
  convert->add_flag("--drop-records", o->drop_records,
                    "discard raw time records (required to write CSV from a dataset with records)");
  convert->add_flag("--process", o->process,
                    "rebuild each point's FRF from its raw records (the lab's processing chain) "
                    "before writing");
  convert->add_option("--df", o->df_Hz,
                      "frequency resolution for --process, Hz, in (0, 1e6] (default: 2 / record length, "
                      "three half-overlapping blocks per record)")
      ->check(Real(0, 1e6, "Hz", true));
  convert->add_option("--overlap", o->overlap, "block overlap for --process, in [0, 0.95]")
      ->capture_default_str()
      ->check(Real(0, 0.95));
  convert->add_option("--window", o->window, "window for --process: uniform|hann|flattop")
      ->capture_default_str();
  return [o, info, convert]() -> int {
    if (info->parsed()) return RunInfo(*o);
    if (convert->parsed()) return RunConvert(*o);
    return kExitBadInput;
  };
}

static RegisterCommand kRegisterData("data", "Inspect and convert measurement datasets", Setup);

}  // namespace
}  // namespace ttfit::cli
