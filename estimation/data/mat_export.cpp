// MATLAB v7.3 export of a dataset in the lab script's own layout (docs/dataset_format.md
// "MATLAB v7.3 export"): one .mat file per point with the variables the lab script saves
// (freq, toti, phz_toti, CohT, soti) and ttfit's per-tone record numbers and excitation phases
// (record, tone_phase), each a 1xn double row, beside its sidecar <file>.mat.yaml with the
// operating point; so a MATLAB user loads each file as the lab's own, and ttfit reads them back
// with its MAT import. A v7.3 file is HDF5 behind a 512-byte user block holding MATLAB's header.
#include "estimation/data/dataset.hpp"
#include "estimation/data/h5_util.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>

namespace ttfit::data {
namespace {

using h5::Ctx;
using h5::Handle;

// A 1xn MATLAB double row: HDF5 holds MATLAB's column-major data with the dimensions reversed,
// so (n, 1); MATLAB_class "double".
void WriteRow(const Ctx& c, hid_t file, const std::string& var, const std::vector<double>& v) {
  const std::string where = "/" + var;
  hsize_t dims[2] = {v.size(), 1};
  Handle space = h5::Check(c, H5Screate_simple(2, dims, nullptr), H5Sclose, where, "create dataspace");
  Handle dset = h5::Check(c, H5Dcreate2(file, var.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                          H5Dclose, where, "create dataset");
  h5::CheckErr(c, H5Dwrite(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), where, "write dataset");
  h5::WriteStringAttr(c, dset, where, "MATLAB_class", "double");
}

// MATLAB's 128-byte header in the user block: text (116 bytes, space-padded), subsystem data
// offset (8 bytes), version 0x0200 and the endian indicator "IM" (little-endian).
void WriteMatHeader(const std::string& file) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("{}: cannot reopen to write the MATLAB header", file));
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%a %b %d %H:%M:%S %Y", std::gmtime(&now));
  std::string text = fmt::format("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: {} HDF5 schema 1.00 .", date);
  text.resize(116, ' ');
  std::string header = text + std::string(8, ' ');
  header += std::string("\x00\x02", 2);
  header += "IM";
  f.seekp(0);
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (!f.flush()) throw std::runtime_error(fmt::format("{}: cannot write the MATLAB header", file));
}

void WritePointMat(const MeasuredPoint& p, const std::string& file, const std::string& name) {
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::SilenceErrors();
  Ctx c{name};
  Handle fcpl = h5::Check(c, H5Pcreate(H5P_FILE_CREATE), H5Pclose, "/", "create file property list");
  h5::CheckErr(c, H5Pset_userblock(fcpl, 512), "/", "set the 512-byte user block");
  Handle f = h5::Check(c, H5Fcreate(file.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), H5Fclose, "/", "create file");
  WriteRow(c, f, "freq", p.frequency_Hz);
  WriteRow(c, f, "toti", p.ttfrf);
  if (!p.phase_deg.empty()) WriteRow(c, f, "phz_toti", p.phase_deg);
  if (!p.coherence.empty()) WriteRow(c, f, "CohT", p.coherence);
  if (!p.speed_frf.empty()) WriteRow(c, f, "soti", p.speed_frf);
  if (!p.record.empty()) WriteRow(c, f, "record", std::vector<double>(p.record.begin(), p.record.end()));
  if (!p.tone_phase_deg.empty()) WriteRow(c, f, "tone_phase", p.tone_phase_deg);
  if (!f.Close()) throw std::runtime_error(fmt::format("{}: cannot close", name));
  WriteMatHeader(file);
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
