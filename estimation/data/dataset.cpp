#include "estimation/data/dataset.hpp"

#include "estimation/data/io.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <filesystem>
#include <system_error>

namespace ttfit::data {

const MeasuredPoint* Dataset::FindPoint(const std::string& id) const {
  for (const MeasuredPoint& p : points) {
    if (p.id == id) return &p;
  }
  return nullptr;
}

FileFormat FormatFromPath(const std::string& path) {
  const std::string ext = detail::Extension(path);
  if (ext == ".h5" || ext == ".hdf5") return FileFormat::Hdf5;
  if (ext == ".csv") return FileFormat::Csv;
  if (ext == ".mat") return FileFormat::Mat;
  if (ext == ".uff" || ext == ".unv") return FileFormat::Uff;
  throw DataError(fmt::format("{}: unknown dataset extension \"{}\" (use .h5, .hdf5, .csv, .mat, .uff or .unv)",
                              path, ext));
}

void detail::RequireInputFile(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) throw DataError(fmt::format("{}: file does not exist", path));
  if (std::filesystem::is_directory(st)) throw DataError(fmt::format("{}: is a directory", path));
}

Dataset ReadDataset(const std::string& path) {
  switch (FormatFromPath(path)) {
    case FileFormat::Hdf5: return detail::ReadHdf5(path);
    case FileFormat::Csv: return detail::ReadCsv(path);
    case FileFormat::Uff: return detail::ReadUff(path);
    case FileFormat::Mat: {
      detail::RequireInputFile(path);
      return ImportMat(path, ReadMatSidecar(path + ".yaml", path));
    }
  }
  throw DataError(fmt::format("{}: unsupported format", path));
}

void ValidateDataset(const Dataset& dataset, const std::string& source) {
  detail::Validate(dataset, source, detail::Locator{});
}

namespace {

void WriteAs(const Dataset& dataset, const std::string& path, bool uff_binary) {
  const FileFormat format = FormatFromPath(path);
  if (format == FileFormat::Mat) {
    throw DataError(fmt::format("{}: writing .mat is not supported (write .h5, .csv or .uff)", path));
  }
  if (uff_binary && format != FileFormat::Uff) {
    throw DataError(fmt::format("{}: binary UFF58 is written to .uff or .unv", path));
  }
  ValidateDataset(dataset, path);
  const std::string tmp = path + ".tmp";
  try {
    if (format == FileFormat::Hdf5) detail::WriteHdf5(dataset, tmp, path);
    else if (format == FileFormat::Uff) detail::WriteUff(dataset, tmp, path, uff_binary);
    else detail::WriteCsv(dataset, tmp, path);
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
      throw std::runtime_error(
          fmt::format("{}: cannot rename {} into place: {}", path, tmp, ec.message()));
    }
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace

void WriteDataset(const Dataset& dataset, const std::string& path) { WriteAs(dataset, path, false); }
void WriteDatasetUffBinary(const Dataset& dataset, const std::string& path) { WriteAs(dataset, path, true); }

void DropRecords(Dataset& dataset) {
  for (MeasuredPoint& p : dataset.points) p.records.clear();
}

DatasetSummary Summarize(const Dataset& d) {
  DatasetSummary s;
  s.hardware = d.hardware;
  s.description = d.description;
  s.n_points = d.points.size();
  for (const MeasuredPoint& p : d.points) {
    PointSummary ps;
    ps.id = p.id;
    ps.output_speed_rpm = p.output_speed_rpm;
    ps.mean_torque_Nm = p.mean_torque_Nm;
    ps.dynamic_torque_Nm = p.dynamic_torque_Nm;
    ps.clutch = p.clutch;
    ps.input_speed_rpm = p.input_speed_rpm;
    ps.speed_ratio = p.speed_ratio;
    ps.excitation = p.excitation;
    ps.label = p.label;
    ps.processing = p.processing;
    ps.n_frequencies = p.frequency_Hz.size();
    if (!p.frequency_Hz.empty()) {
      ps.f_min_Hz = p.frequency_Hz.front();
      ps.f_max_Hz = p.frequency_Hz.back();
    }
    ps.has_phase = !p.phase_deg.empty();
    ps.has_coherence = !p.coherence.empty();
    ps.has_speed_frf = !p.speed_frf.empty();
    ps.has_record = !p.record.empty();
    ps.has_tone_phase = !p.tone_phase_deg.empty();
    ps.n_records = p.records.size();
    s.n_frequencies += ps.n_frequencies;
    s.n_records += ps.n_records;
    s.points.push_back(std::move(ps));
  }
  return s;
}

std::string FormatSummary(const DatasetSummary& s) {
  std::string out = fmt::format("hardware:    {}\n", s.hardware);
  if (!s.description.empty()) {
    std::string desc = s.description;
    std::replace(desc.begin(), desc.end(), '\n', ' ');
    out += fmt::format("description: {}\n", desc);
  }
  out += fmt::format("points:      {} ({} frequencies, {} raw records)\n", s.n_points,
                     s.n_frequencies, s.n_records);
  if (s.points.empty()) return out;
  std::size_t w = 5;
  for (const auto& p : s.points) w = std::max(w, p.id.size());
  auto optional_columns = [](const PointSummary& p) {
    std::vector<std::string_view> names;
    if (p.has_phase) names.push_back("phase");
    if (p.has_coherence) names.push_back("coherence");
    if (p.has_speed_frf) names.push_back("speed_frf");
    if (p.has_record) names.push_back("record");
    if (p.has_tone_phase) names.push_back("tone_phase");
    return names.empty() ? std::string("-") : fmt::format("{}", fmt::join(names, ","));
  };
  std::size_t wo = 17;
  for (const auto& p : s.points) wo = std::max(wo, optional_columns(p).size());
  out += fmt::format("{:<{}}  {:>9}  {:>9}  {:>9}  {:<6}  {:>5}  {:>17}  {:<{}}  {}\n", "point", w,
                     "speed_rpm", "mean_Nm", "dyn_Nm", "clutch", "n", "f_Hz", "optional", wo,
                     "records");
  for (const auto& p : s.points) {
    const std::string opt = optional_columns(p);
    const std::string range =
        p.n_frequencies ? fmt::format("{:g}..{:g}", p.f_min_Hz, p.f_max_Hz) : std::string("-");
    out += fmt::format("{:<{}}  {:>9g}  {:>9g}  {:>9g}  {:<6}  {:>5}  {:>17}  {:<{}}  {}\n", p.id,
                       w, p.output_speed_rpm, p.mean_torque_Nm, p.dynamic_torque_Nm, p.clutch,
                       p.n_frequencies, range, opt, wo, p.n_records);
    std::string extra;
    if (p.input_speed_rpm) extra += fmt::format(" input_speed_rpm={:g}", *p.input_speed_rpm);
    if (p.speed_ratio) extra += fmt::format(" speed_ratio={:g}", *p.speed_ratio);
    if (p.excitation) extra += fmt::format(" excitation={}", *p.excitation);
    if (p.label) extra += fmt::format(" label={}", *p.label);
    if (p.processing) extra += fmt::format(" processing: {}", *p.processing);
    if (!extra.empty()) out += fmt::format("{:<{}} {}\n", "", w, extra);
  }
  return out;
}

}  // namespace ttfit::data
