// MATLAB v7.3 export of a dataset in the lab script's own layout (docs/dataset_format.md
// "MATLAB v7.3 export"): one .mat file per point with the variables the lab script saves
// (freq, toti, phz_toti, CohT, soti) and ttfit's per-tone record numbers and excitation phases
// (record, tone_phase), each a 1xn double row, beside its sidecar <file>.mat.yaml with the
// operating point; so a MATLAB user loads each file as the lab's own, and ttfit reads them back
// with its MAT import. A v7.3 file is HDF5 behind a 512-byte user block holding MATLAB's header.
#include "estimation/data/dataset.hpp"
#include "estimation/data/mat_file.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

namespace ttfit::data {
namespace {

void WritePointMat(const MeasuredPoint& p, const std::string& file, const std::string& name) {
  MatWriter m(file, name);
  m.Row("freq", p.frequency_Hz);
  m.Row("toti", p.ttfrf);
  if (!p.phase_deg.empty()) m.Row("phz_toti", p.phase_deg);
  if (!p.coherence.empty()) m.Row("CohT", p.coherence);
  if (!p.speed_frf.empty()) m.Row("soti", p.speed_frf);
  if (!p.record.empty()) m.Row("record", std::vector<double>(p.record.begin(), p.record.end()));
  if (!p.tone_phase_deg.empty()) m.Row("tone_phase", p.tone_phase_deg);
  m.Close();
}

// YAML double-quoted scalar.
std::string Quoted(const std::string& s) {
  std::string o = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += static_cast<char>(ch);
    } else if (ch < 0x20) {
      o += fmt::format("\\x{:02x}", ch);
    } else {
      o += static_cast<char>(ch);
    }
  }
  return o + "\"";
}

std::string Sidecar(const Dataset& ds, const MeasuredPoint& p) {
  std::string s = "# The operating point of the .mat file beside this one (ttfit's MATLAB v7.3 export)\n";
  s += fmt::format("id: {}\n", Quoted(p.id));
  s += fmt::format("hardware: {}\n", Quoted(ds.hardware));
  if (!ds.description.empty()) s += fmt::format("description: {}\n", Quoted(ds.description));
  s += fmt::format("output_speed_rpm: {}\n", detail::Num(p.output_speed_rpm));
  s += fmt::format("mean_torque_Nm: {}\n", detail::Num(p.mean_torque_Nm));
  s += fmt::format("dynamic_torque_Nm: {}\n", detail::Num(p.dynamic_torque_Nm));
  s += fmt::format("clutch: {}\n", p.clutch);
  if (p.input_speed_rpm) s += fmt::format("input_speed_rpm: {}\n", detail::Num(*p.input_speed_rpm));
  if (p.speed_ratio) s += fmt::format("speed_ratio: {}\n", detail::Num(*p.speed_ratio));
  if (p.excitation) s += fmt::format("excitation: {}\n", Quoted(*p.excitation));
  if (p.label) s += fmt::format("label: {}\n", Quoted(*p.label));
  if (p.processing) s += fmt::format("processing: {}\n", Quoted(*p.processing));
  return s;
}

}  // namespace

std::vector<std::string> MatExportFiles(const Dataset& dataset, const std::string& path) {
  if (dataset.points.size() == 1) return {path};
  const std::filesystem::path p(path);
  std::vector<std::string> files;
  for (const auto& pt : dataset.points) {
    files.push_back((p.parent_path() / (p.stem().string() + "_" + pt.id + ".mat")).string());
  }
  return files;
}

std::vector<std::string> ExportMat(const Dataset& dataset, const std::string& path) {
  ValidateDataset(dataset, path);
  for (const auto& pt : dataset.points) {
    if (!pt.records.empty()) {
      throw DataError(fmt::format("{}: point {}: holds raw records, which the lab's .mat layout cannot (write .h5, or convert with "
                                  "--drop-records)", path, pt.id));
    }
    for (char ch : pt.id) {
      if (ch == '/' || ch == '\\') throw DataError(fmt::format("{}: point id \"{}\" cannot be part of a file name", path, pt.id));
    }
  }
  const std::vector<std::string> files = MatExportFiles(dataset, path);
  // every file is written whole under a temporary name first, then all are renamed
  std::vector<std::string> tmps;
  try {
    for (size_t k = 0; k < files.size(); ++k) {
      tmps.push_back(files[k] + ".tmp");
      WritePointMat(dataset.points[k], tmps.back(), files[k]);
      tmps.push_back(files[k] + ".yaml.tmp");
      std::ofstream y(tmps.back(), std::ios::binary);
      if (!y || !(y << Sidecar(dataset, dataset.points[k])) || !y.flush()) {
        throw std::runtime_error(fmt::format("{}: cannot write", files[k] + ".yaml"));
      }
    }
    for (size_t k = 0; k < files.size(); ++k) {
      std::filesystem::rename(files[k] + ".tmp", files[k]);
      std::filesystem::rename(files[k] + ".yaml.tmp", files[k] + ".yaml");
    }
  } catch (...) {
    std::error_code ec;
    for (const auto& t : tmps) std::filesystem::remove(t, ec);
    throw;
  }
  return files;
}

}  // namespace ttfit::data
