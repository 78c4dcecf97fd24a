// HDF5 back end of the ttfit-dataset (layout in docs/dataset_format.md).
#include "estimation/data/h5_util.hpp"
#include "estimation/data/io.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

namespace ttfit::data::detail {

namespace {

using h5::Ctx;
using h5::Handle;

const std::set<std::string> kRootAttrs = {"format", "version", "hardware", "description"};
const std::set<std::string> kPointAttrs = {"output_speed_rpm", "mean_torque_Nm",
                                           "dynamic_torque_Nm", "clutch", "input_speed_rpm",
                                           "speed_ratio", "excitation", "label", "processing"};
const std::set<std::string> kPointChildren = {"frequency_Hz", "ttfrf",     "phase_deg",
                                              "coherence",    "speed_frf", "record",
                                              "tone_phase_deg",            "records"};
const std::set<std::string> kRecordAttrs = {"fs_Hz", "tones_Hz", "phases_deg"};
const std::set<std::string> kRecordChildren = {"t_in_Nm", "t_out_Nm", "s_in_rpm", "s_out_rpm"};

std::string List(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) {
    if (!out.empty()) out += ", ";
    out += x;
  }
  return out;
}

void CheckKnownAttrs(const Ctx& c, hid_t obj, const std::string& path,
                     const std::set<std::string>& allowed) {
  for (const std::string& a : h5::AttrNames(c, obj, path)) {
    if (!allowed.count(a)) {
      h5::ContentFail(c, path, fmt::format("unknown attribute {} (allowed: {})", a, List(allowed)));
    }
  }
}

void CheckKnownChildren(const Ctx& c, const std::vector<std::string>& names,
                        const std::string& path, const std::set<std::string>& allowed) {
  for (const std::string& n : names) {
    if (!allowed.count(n)) {
      h5::ContentFail(c, path, fmt::format("unknown object {} (allowed: {})", n, List(allowed)));
    }
  }
}

std::optional<double> OptDouble(const Ctx& c, hid_t obj, const std::string& path,
                                const std::string& name) {
  if (!h5::AttrExists(c, obj, path, name)) return std::nullopt;
  return h5::ReadDoubleAttr(c, obj, path, name);
}

std::optional<std::string> OptString(const Ctx& c, hid_t obj, const std::string& path,
                                     const std::string& name) {
  if (!h5::AttrExists(c, obj, path, name)) return std::nullopt;
  return h5::ReadStringAttr(c, obj, path, name);
}

std::vector<double> OptArray(const Ctx& c, hid_t g, const std::string& path,
                             const std::string& name) {
  if (!h5::LinkExists(c, g, path, name)) return {};
  return h5::ReadDoubleDataset(c, g, path, name, false);
}

RawRecord ReadRecord(const Ctx& c, hid_t records, const std::string& records_path,
                     const std::string& name) {
  const std::string path = records_path + "/" + name;
  Handle g = h5::OpenGroup(c, records, records_path, name);
  CheckKnownAttrs(c, g, path, kRecordAttrs);
  CheckKnownChildren(c, h5::ChildNames(c, g, path), path, kRecordChildren);
  RawRecord r;
  r.name = name;
  r.fs_Hz = h5::ReadDoubleAttr(c, g, path, "fs_Hz");
  r.tones_Hz = h5::ReadDoubleArrayAttr(c, g, path, "tones_Hz");
  if (h5::AttrExists(c, g, path, "phases_deg")) {
    r.phases_deg = h5::ReadDoubleArrayAttr(c, g, path, "phases_deg");
  }
  r.t_in_Nm = h5::ReadDoubleDataset(c, g, path, "t_in_Nm", false);
  r.t_out_Nm = h5::ReadDoubleDataset(c, g, path, "t_out_Nm", false);
  const bool s_in = h5::LinkExists(c, g, path, "s_in_rpm");
  const bool s_out = h5::LinkExists(c, g, path, "s_out_rpm");
  if (s_in != s_out) {
    h5::ContentFail(c, path + (s_in ? "/s_out_rpm" : "/s_in_rpm"),
                    "missing dataset, but the other speed channel is present (give both or "
                    "neither)");
  }
  r.s_in_rpm = OptArray(c, g, path, "s_in_rpm");
  r.s_out_rpm = OptArray(c, g, path, "s_out_rpm");
  return r;
}

MeasuredPoint ReadPoint(const Ctx& c, hid_t points, const std::string& id) {
  const std::string path = "/points/" + id;
  Handle g = h5::OpenGroup(c, points, "/points", id);
  CheckKnownAttrs(c, g, path, kPointAttrs);
  const std::vector<std::string> children = h5::ChildNames(c, g, path);
  CheckKnownChildren(c, children, path, kPointChildren);
  MeasuredPoint p;
  p.id = id;
  p.output_speed_rpm = h5::ReadDoubleAttr(c, g, path, "output_speed_rpm");
  p.mean_torque_Nm = h5::ReadDoubleAttr(c, g, path, "mean_torque_Nm");
  p.dynamic_torque_Nm = h5::ReadDoubleAttr(c, g, path, "dynamic_torque_Nm");
  p.clutch = h5::ReadStringAttr(c, g, path, "clutch");
  p.input_speed_rpm = OptDouble(c, g, path, "input_speed_rpm");
  p.speed_ratio = OptDouble(c, g, path, "speed_ratio");
  p.excitation = OptString(c, g, path, "excitation");
  p.label = OptString(c, g, path, "label");
  p.processing = OptString(c, g, path, "processing");
  p.frequency_Hz = h5::ReadDoubleDataset(c, g, path, "frequency_Hz", false);
  p.ttfrf = h5::ReadDoubleDataset(c, g, path, "ttfrf", false);
  // An optional array that is present must not be empty, else "absent" and "empty" collide.
  std::vector<double> record;
  for (auto [name, out] : {std::pair{"phase_deg", &p.phase_deg}, std::pair{"coherence", &p.coherence},
                           std::pair{"speed_frf", &p.speed_frf}, std::pair{"record", &record},
                           std::pair{"tone_phase_deg", &p.tone_phase_deg}}) {
    std::vector<double> v = OptArray(c, g, path, name);
    if (h5::LinkExists(c, g, path, name) && v.size() != p.frequency_Hz.size()) {
      h5::ContentFail(c, path + "/" + name,
                      fmt::format("has {} values but frequency_Hz has {} (unequal lengths)",
                                  v.size(), p.frequency_Hz.size()));
    }
    *out = std::move(v);
  }
  // record numbers are stored as float64: whole numbers >= 1
  for (std::size_t i = 0; i < record.size(); ++i) {
    p.record.push_back(RecordNumber(c.file, fmt::format("{}/record[{}]", path, i), record[i]));
  }
  if (h5::LinkExists(c, g, path, "records")) {
    const std::string rpath = path + "/records";
    Handle rg = h5::OpenGroup(c, g, path, "records");
    for (const std::string& k : h5::ChildNames(c, rg, rpath)) {
      p.records.push_back(ReadRecord(c, rg, rpath, k));
    }
  }
  return p;
}

Dataset ReadHdf5InProcess(const std::string& path) {
  h5::SilenceErrors();
  Ctx c{path, true};
  htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw DataError(fmt::format("{}: not an HDF5 file", path));
  }
  Handle file = h5::Check(c, H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "/",
                          "open file");
  if (!h5::AttrExists(c, file, "/", "format")) {
    h5::ContentFail(c, "/", "missing attribute format (not a ttfit-dataset file)");
  }
  const std::string format = h5::ReadStringAttr(c, file, "/", "format");
  if (format != kFormatName) {
    h5::ContentFail(c, "/ attribute format",
                    fmt::format("value \"{}\" must be \"{}\"", format, kFormatName));
  }
  const double version = h5::ReadDoubleAttr(c, file, "/", "version");
  if (version != kFormatVersion) {
    h5::ContentFail(c, "/ attribute version",
                    fmt::format("unsupported version {} (this build reads version {})",
                                Num(version), kFormatVersion));
  }
  CheckKnownAttrs(c, file, "/", kRootAttrs);
  Dataset d;
  d.hardware = h5::ReadStringAttr(c, file, "/", "hardware");
  if (h5::AttrExists(c, file, "/", "description")) {
    d.description = h5::ReadStringAttr(c, file, "/", "description");
  }
  Handle root = h5::Check(c, H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, "/", "open root group");
  CheckKnownChildren(c, h5::ChildNames(c, root, "/"), "/", {"points"});
  Handle points = h5::OpenGroup(c, file, "/", "points");
  for (const std::string& id : h5::ChildNames(c, points, "/points")) {
    d.points.push_back(ReadPoint(c, points, id));
  }
  if (d.points.empty()) h5::ContentFail(c, "/points", "holds no points (a dataset needs at least one point)");
  Validate(d, path, Locator{});
  return d;
}

void ReadHdf5Discarded(const std::string& path) { (void)ReadHdf5InProcess(path); }

}  // namespace

Dataset ReadHdf5(const std::string& path) {
  RequireInputFile(path);
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::PreflightRead(path, &ReadHdf5Discarded);
  return ReadHdf5InProcess(path);
}

void WriteHdf5(const Dataset& d, const std::string& file_path, const std::string& name) {
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::SilenceErrors();
  Ctx c{name};
  Handle fcpl = h5::Check(c, H5Pcreate(H5P_FILE_CREATE), H5Pclose, "/", "create file property list");
  h5::CheckErr(c, H5Pset_obj_track_times(fcpl, 0), "/", "switch off time tracking");
  Handle file = h5::Check(c, H5Fcreate(file_path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT),
                          H5Fclose, "/", "create file");
  h5::WriteStringAttr(c, file, "/", "format", kFormatName);
  h5::WriteIntAttr(c, file, "/", "version", kFormatVersion);
  h5::WriteStringAttr(c, file, "/", "hardware", d.hardware);
  h5::WriteStringAttr(c, file, "/", "description", d.description);
  {
    Handle points = h5::CreateGroup(c, file, "points", "/points", true);
    for (const MeasuredPoint& p : d.points) {
      const std::string path = "/points/" + p.id;
      Handle g = h5::CreateGroup(c, points, p.id, path, false);
      h5::WriteDoubleAttr(c, g, path, "output_speed_rpm", p.output_speed_rpm);
      h5::WriteDoubleAttr(c, g, path, "mean_torque_Nm", p.mean_torque_Nm);
      h5::WriteDoubleAttr(c, g, path, "dynamic_torque_Nm", p.dynamic_torque_Nm);
      h5::WriteStringAttr(c, g, path, "clutch", p.clutch);
      if (p.input_speed_rpm) h5::WriteDoubleAttr(c, g, path, "input_speed_rpm", *p.input_speed_rpm);
      if (p.speed_ratio) h5::WriteDoubleAttr(c, g, path, "speed_ratio", *p.speed_ratio);
      if (p.excitation) h5::WriteStringAttr(c, g, path, "excitation", *p.excitation);
      if (p.label) h5::WriteStringAttr(c, g, path, "label", *p.label);
      if (p.processing) h5::WriteStringAttr(c, g, path, "processing", *p.processing);
      h5::WriteDoubleDataset(c, g, path, "frequency_Hz", p.frequency_Hz);
      h5::WriteDoubleDataset(c, g, path, "ttfrf", p.ttfrf);
      if (!p.phase_deg.empty()) h5::WriteDoubleDataset(c, g, path, "phase_deg", p.phase_deg);
      if (!p.coherence.empty()) h5::WriteDoubleDataset(c, g, path, "coherence", p.coherence);
      if (!p.speed_frf.empty()) h5::WriteDoubleDataset(c, g, path, "speed_frf", p.speed_frf);
      if (!p.record.empty()) {
        h5::WriteDoubleDataset(c, g, path, "record", std::vector<double>(p.record.begin(), p.record.end()));
      }
      if (!p.tone_phase_deg.empty()) {
        h5::WriteDoubleDataset(c, g, path, "tone_phase_deg", p.tone_phase_deg);
      }
      if (!p.records.empty()) {
        const std::string rpath = path + "/records";
        Handle rg = h5::CreateGroup(c, g, "records", rpath, true);
        for (const RawRecord& r : p.records) {
          const std::string kp = rpath + "/" + r.name;
          Handle k = h5::CreateGroup(c, rg, r.name, kp, false);
          h5::WriteDoubleAttr(c, k, kp, "fs_Hz", r.fs_Hz);
          h5::WriteDoubleArrayAttr(c, k, kp, "tones_Hz", r.tones_Hz);
          h5::WriteDoubleArrayAttr(c, k, kp, "phases_deg", r.phases_deg);
          h5::WriteDoubleDataset(c, k, kp, "t_in_Nm", r.t_in_Nm);
          h5::WriteDoubleDataset(c, k, kp, "t_out_Nm", r.t_out_Nm);
          if (!r.s_in_rpm.empty()) h5::WriteDoubleDataset(c, k, kp, "s_in_rpm", r.s_in_rpm);
          if (!r.s_out_rpm.empty()) h5::WriteDoubleDataset(c, k, kp, "s_out_rpm", r.s_out_rpm);
        }
      }
    }
  }
  if (!file.Close()) h5::IoFail(c, "/", "cannot close (flush) file");
}

}  // namespace ttfit::data::detail
