// Import of the lab's MATLAB v7.3 .mat files (dissertation appendix A.1). A v7.3 file is HDF5
// with a 512-byte user block; each saved variable is a root dataset with a MATLAB_class
// attribute, and matrices are stored column-major, so a 1xn row vector appears as shape (n,1).
#include "estimation/data/dataset.hpp"
#include "estimation/data/h5_util.hpp"
#include "estimation/data/io.hpp"
#include "estimation/data/validate.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include "common/yaml_text.hpp"

#include <fstream>
#include <sstream>

#include <filesystem>
#include <map>
#include <set>

namespace ttfit::data {

namespace {

using h5::Ctx;
using h5::Handle;

// ttfit field -> lab script variable
const std::map<std::string, std::string> kMatName = {{"frequency_Hz", "freq"},
                                                     {"ttfrf", "toti"},
                                                     {"phase_deg", "phz_toti"},
                                                     {"coherence", "CohT"},
                                                     {"speed_frf", "soti"}};

class MatLocator : public detail::Locator {
 public:
  explicit MatLocator(std::string sidecar) : sidecar_(std::move(sidecar)) {}
  std::string Point(std::size_t, const MeasuredPoint& p) const override {
    return fmt::format("point {}", p.id);
  }
  std::string Attr(std::size_t, const MeasuredPoint&, std::string_view name) const override {
    return fmt::format("sidecar {} key {}", sidecar_, name);
  }
  std::string Field(std::size_t, const MeasuredPoint&, std::string_view name) const override {
    return fmt::format("variable {}", Var(name));
  }
  std::string Element(std::size_t, const MeasuredPoint&, std::string_view name,
                      std::size_t i) const override {
    return fmt::format("variable {}[{}]", Var(name), i);
  }

 private:
  static std::string Var(std::string_view name) {
    auto it = kMatName.find(std::string(name));
    return it == kMatName.end() ? std::string(name) : it->second;
  }
  std::string sidecar_;
};

std::vector<double> ReadMatVector(const Ctx& c, hid_t file, const std::string& var, bool required) {
  if (!h5::LinkExists(c, file, "/", var)) {
    if (required) h5::ContentFail(c, "variable " + var, "missing (the lab script saves it)");
    return {};
  }
  Handle d = h5::Check(c, H5Dopen2(file, var.c_str(), H5P_DEFAULT), H5Dclose, "variable " + var,
                       "open variable");
  if (h5::AttrExists(c, d, "/" + var, "MATLAB_class")) {
    const std::string cls = h5::ReadStringAttr(c, d, "/" + var, "MATLAB_class");
    if (cls != "double") {
      h5::ContentFail(c, "variable " + var,
                      fmt::format("MATLAB class \"{}\" (expected a double vector)", cls));
    }
  }
  return h5::ReadDoubleDataset(c, file, "/", var, true);
}

double SidecarNumber(const std::string& file, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw DataError(fmt::format("{}: line {}: key {}: value \"{}\" is not a number", file,
                                node.Mark().line + 1, key,
                                node.IsScalar() ? node.Scalar() : std::string("<not a scalar>")));
  }
}

std::string SidecarString(const std::string& file, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) {
    throw DataError(fmt::format("{}: line {}: key {}: must be a string", file,
                                node.Mark().line + 1, key));
  }
  return node.Scalar();
}

}  // namespace

MatSidecar ReadMatSidecar(const std::string& yaml_path, const std::string& mat_path) {
  std::error_code ec;
  if (!std::filesystem::exists(yaml_path, ec)) {
    throw DataError(fmt::format(
        "{}: file does not exist (importing {} needs this sidecar with output_speed_rpm, "
        "mean_torque_Nm, dynamic_torque_Nm, clutch)",
        yaml_path, mat_path));
  }
  YAML::Node root;
  try {
    std::ifstream in(yaml_path, std::ios::binary);
    if (!in) throw DataError(fmt::format("{}: cannot open for reading", yaml_path));
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    if (auto problem = PrepareYamlText(text)) {
      throw DataError(fmt::format("{}: line {}: {}", yaml_path, problem->line, problem->message));
    }
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw DataError(fmt::format("{}: line {}: YAML syntax error: {}", yaml_path, e.mark.line + 1,
                                e.msg));
  }
  if (!root.IsMap()) throw DataError(fmt::format("{}: must be a YAML mapping of key: value", yaml_path));
  static const std::set<std::string> kKeys = {
      "id",          "output_speed_rpm", "mean_torque_Nm", "dynamic_torque_Nm",
      "clutch",      "input_speed_rpm",  "speed_ratio",    "excitation",
      "label",       "hardware",         "description",    "processing"};
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!kKeys.count(key)) {
      std::string allowed;
      for (const auto& k : kKeys) {
        if (!allowed.empty()) allowed += ", ";
        allowed += k;
      }
      throw DataError(fmt::format("{}: line {}: unknown key {} (allowed: {})", yaml_path,
                                  kv.first.Mark().line + 1, key, allowed));
    }
  }
  auto need = [&](const char* key) {
    if (!root[key]) throw DataError(fmt::format("{}: missing key {}", yaml_path, key));
    return root[key];
  };
  MatSidecar s;
  MeasuredPoint& p = s.attributes;
  p.id = root["id"] ? SidecarString(yaml_path, root["id"], "id")
                    : std::filesystem::path(mat_path).stem().string();
  p.output_speed_rpm = SidecarNumber(yaml_path, need("output_speed_rpm"), "output_speed_rpm");
  p.mean_torque_Nm = SidecarNumber(yaml_path, need("mean_torque_Nm"), "mean_torque_Nm");
  p.dynamic_torque_Nm = SidecarNumber(yaml_path, need("dynamic_torque_Nm"), "dynamic_torque_Nm");
  p.clutch = SidecarString(yaml_path, need("clutch"), "clutch");
  if (p.clutch != "locked" && p.clutch != "open") {
    throw DataError(fmt::format("{}: line {}: key clutch: unknown value \"{}\" (must be \"locked\" "
                                "or \"open\")",
                                yaml_path, root["clutch"].Mark().line + 1, p.clutch));
  }
  if (root["input_speed_rpm"]) {
    p.input_speed_rpm = SidecarNumber(yaml_path, root["input_speed_rpm"], "input_speed_rpm");
  }
  if (root["speed_ratio"]) p.speed_ratio = SidecarNumber(yaml_path, root["speed_ratio"], "speed_ratio");
  if (root["excitation"]) p.excitation = SidecarString(yaml_path, root["excitation"], "excitation");
  if (root["label"]) p.label = SidecarString(yaml_path, root["label"], "label");
  if (root["processing"]) p.processing = SidecarString(yaml_path, root["processing"], "processing");
  if (root["hardware"]) s.hardware = SidecarString(yaml_path, root["hardware"], "hardware");
  if (root["description"]) {
    s.description = SidecarString(yaml_path, root["description"], "description");
  }
  return s;
}

namespace {

MeasuredPoint ImportMatPointInProcess(const std::string& mat_path, const MeasuredPoint& attributes) {
  h5::SilenceErrors();
  Ctx c{mat_path, true};
  if (H5Fis_hdf5(mat_path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw DataError(fmt::format(
        "{}: not a MATLAB v7.3 (HDF5) file; save it in MATLAB with save(..., '-v7.3')", mat_path));
  }
  Handle file = h5::Check(c, H5Fopen(mat_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                          "/", "open file");
  MeasuredPoint p = attributes;
  p.records.clear();
  p.frequency_Hz = ReadMatVector(c, file, "freq", true);
  p.ttfrf = ReadMatVector(c, file, "toti", true);
  p.phase_deg = ReadMatVector(c, file, "phz_toti", false);
  p.coherence = ReadMatVector(c, file, "CohT", false);
  p.speed_frf = ReadMatVector(c, file, "soti", false);
  // ttfit's export adds the tones' record numbers and excitation phases
  for (double v : ReadMatVector(c, file, "record", false)) p.record.push_back(detail::RecordNumber(mat_path, "variable record", v));
  p.tone_phase_deg = ReadMatVector(c, file, "tone_phase", false);
  return p;
}

void ImportMatDiscarded(const std::string& mat_path) { (void)ImportMatPointInProcess(mat_path, MeasuredPoint{}); }

}  // namespace

MeasuredPoint ImportMatPoint(const std::string& mat_path, const MeasuredPoint& attributes) {
  detail::RequireInputFile(mat_path);
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::PreflightRead(mat_path, &ImportMatDiscarded);
  return ImportMatPointInProcess(mat_path, attributes);
}

Dataset ImportMat(const std::string& mat_path, const MatSidecar& sidecar) {
  Dataset d;
  d.hardware = sidecar.hardware.value_or(std::filesystem::path(mat_path).stem().string());
  d.description = sidecar.description.value_or("");
  d.points.push_back(ImportMatPoint(mat_path, sidecar.attributes));
  if (d.points[0].id.empty()) d.points[0].id = std::filesystem::path(mat_path).stem().string();
  detail::Validate(d, mat_path, MatLocator(mat_path + ".yaml"));
  return d;
}

}  // namespace ttfit::data
