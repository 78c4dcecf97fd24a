// The ttfit-dataset, version 1 (docs/design/data.md, docs/dataset_format.md): one file per
// hardware campaign, a set of operating points each with a measured TTFRF and optional raw time
// records. Formats: HDF5 (.h5/.hdf5, primary), CSV (.csv, no raw records) and a read-only import
// of the lab's MATLAB v7.3 .mat files (one point per file, attributes from a YAML sidecar).
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::signal {
struct SpectralSettings;
}

namespace ttfit::data {

// Bad dataset input (file content, sidecar, or a Dataset that breaks a rule before writing).
// The message is ONE line naming the file, the place and the problem, e.g.
//   d.h5: /points/750rpm/ttfrf[12]: value -0.3 must be > 0          (HDF5: 0-based index)
//   d.csv: line 14, point 750rpm, column ttfrf: value -0.3 must be > 0   (CSV: 1-based line)
class DataError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

inline constexpr const char* kFormatName = "ttfit-dataset";
inline constexpr int kFormatVersion = 1;

// Raw time data of one record (/points/<id>/records/<k>).
struct RawRecord {
  std::string name;                 // <k>
  double fs_Hz = 0;
  std::vector<double> tones_Hz;
  std::vector<double> phases_deg;   // empty or one per tone
  std::vector<double> t_in_Nm, t_out_Nm, s_in_rpm, s_out_rpm;  // s_* both empty or all equal length
};

// One operating point (/points/<id>).
struct MeasuredPoint {
  std::string id;
  double output_speed_rpm = 0;
  double mean_torque_Nm = 0;
  double dynamic_torque_Nm = 0;
  std::string clutch = "locked";    // "locked" | "open"
  std::optional<double> input_speed_rpm;
  std::optional<double> speed_ratio;
  std::optional<std::string> excitation;
  std::optional<std::string> label;
  // How ProcessRecords built this FRF from the raw records ("window=hann df_Hz=0.5 overlap=0.5");
  // absent for an FRF that came processed.
  std::optional<std::string> processing;

  std::vector<double> frequency_Hz;  // > 0, strictly increasing
  std::vector<double> ttfrf;         // |T_out/T_in|, linear, > 0
  std::vector<double> phase_deg;     // optional (empty = absent)
  std::vector<double> coherence;     // optional, 0..1
  std::vector<double> speed_frf;     // optional, |S_out/T_in| in rpm/Nm
  // Optional (empty = absent): per tone, the 1-based number of the record it was played in;
  // tones with the same number were played together (a tri-tone record: three tones). Stored
  // as float64 (whole numbers >= 1) in HDF5 and CSV.
  std::vector<int> record;
  // Optional, requires `record`: per tone, its excitation phase phi in degrees in the record's
  // T(t) = T_mean + A * sum sin(2 pi f t + phi), t = 0 at the record start (the convention of
  // signal::PlanRecord::phases_deg and RawRecord::phases_deg).
  std::vector<double> tone_phase_deg;
  std::vector<RawRecord> records;    // optional raw time data
};

struct Dataset {
  std::string hardware;
  std::string description;
  std::vector<MeasuredPoint> points;

  const MeasuredPoint* FindPoint(const std::string& id) const;
};

enum class FileFormat { Hdf5, Csv, Mat, Uff };

// By extension (case-insensitive): .h5/.hdf5, .csv, .mat, .uff/.unv (universal file format
// dataset 58, ASCII or binary). Throws DataError otherwise.
FileFormat FormatFromPath(const std::string& path);

// Reads and validates a dataset; the format is chosen by extension. A .mat file is imported
// with its sidecar "<path>.yaml" (see ReadMatSidecar). Throws DataError for bad content,
// std::runtime_error when the file cannot be opened/read at the I/O level.
Dataset ReadDataset(const std::string& path);

// Validates, then writes .h5/.hdf5 or .csv atomically (path.tmp, then rename; the tmp file is
// removed on any error, an existing file at `path` is untouched unless the write succeeded).
// Writing a dataset that holds raw records to CSV throws DataError (CSV cannot hold records;
// write HDF5, or drop the records explicitly with DropRecords).
void WriteDataset(const Dataset& dataset, const std::string& path);
// The same for .uff/.unv in binary UFF58 (58b: little-endian IEEE doubles), which holds every
// frequency exactly; WriteDataset writes ASCII UFF58.
void WriteDatasetUffBinary(const Dataset& dataset, const std::string& path);

// Checks every rule of the format and throws DataError naming `source` and the HDF5 path of
// the offending object, e.g. "<source>: /points/a/coherence[3]: value 1.2 must be in [0, 1]".
void ValidateDataset(const Dataset& dataset, const std::string& source);

// Removes all raw records (explicit, so converting to CSV never loses them silently). The
// per-tone `record` and `tone_phase_deg` stay: they say how the FRF's tones were played.
void DropRecords(Dataset& dataset);

// ---- MATLAB v7.3 import (the variables saved by the lab script, dissertation A.1) ----------
// Mapping: freq -> frequency_Hz, toti -> ttfrf, phz_toti -> phase_deg (optional),
// CohT -> coherence (optional), soti -> speed_frf (optional), and from ttfit's export record ->
// record, tone_phase -> tone_phase_deg (optional). 1xn and nx1 both accepted.
// The arrays of `attributes` are ignored; its id/operating-point fields are copied.
MeasuredPoint ImportMatPoint(const std::string& mat_path, const MeasuredPoint& attributes);

// Reads the sidecar YAML: required output_speed_rpm, mean_torque_Nm, dynamic_torque_Nm, clutch;
// optional id (default: the .mat file name without extension), input_speed_rpm, speed_ratio,
// excitation, label, processing, hardware, description. Unknown keys are errors.
struct MatSidecar {
  MeasuredPoint attributes;          // arrays empty
  std::optional<std::string> hardware;
  std::optional<std::string> description;
};
MatSidecar ReadMatSidecar(const std::string& yaml_path, const std::string& mat_path);

// Imports one .mat file into a one-point dataset (hardware defaults to the sidecar's or the
// file stem; an empty id too). Validated.
Dataset ImportMat(const std::string& mat_path, const MatSidecar& sidecar);

// ---- MATLAB v7.3 export: the import's layout, one file per point -------------------------
// The files ExportMat writes for `path`: `path` itself for a one-point dataset, else
// <folder>/<stem>_<point id>.mat per point, each with its sidecar <file>.yaml.
std::vector<std::string> MatExportFiles(const Dataset& dataset, const std::string& path);
// Validates, then writes every file (a MATLAB v7.3 .mat of 1xn double rows, MATLAB's header in
// the 512-byte user block, and its sidecar) under a temporary name first and renames them all at
// the end. A point with raw records is refused (DataError). Returns the .mat files.
std::vector<std::string> ExportMat(const Dataset& dataset, const std::string& path);

// ---- Raw records ------------------------------------------------------------------------
struct ProcessOptions {
  bool unwrap_phase = true;  // unwrap the H2 phase over the sorted tones, as the lab script does
};

// Rebuilds frequency_Hz, ttfrf, phase_deg, coherence and speed_frf (when all records carry
// speeds) from the point's raw records with ttfit::signal::ComputeRecordResponse. The tones of
// all records are collected and sorted by frequency; a tone that occurs twice is an error.
// Each tone's `record` is the 1-based position of its raw record in point.records, and its
// `tone_phase_deg` the record's phases_deg entry when every record has phases (else
// tone_phase_deg is left empty). Throws DataError if the point has no records.
void ProcessRecords(MeasuredPoint& point, const ttfit::signal::SpectralSettings& settings);
void ProcessRecords(MeasuredPoint& point, const ttfit::signal::SpectralSettings& settings,
                    const ProcessOptions& options);

// The resolution ProcessRecords is given unless the user chooses one: 2 / (record length), so
// that every record holds three half-overlapping blocks, as the lab's records do (a 4 s record:
// 0.5 Hz). Throws DataError when the dataset has no records, or when its records differ in
// length or sampling rate (naming the first two that differ).
double DefaultProcessResolution(const Dataset& dataset, const std::string& source);

// ---- Summary for `ttfit data info` ------------------------------------------------------
struct PointSummary {
  std::string id;
  double output_speed_rpm = 0, mean_torque_Nm = 0, dynamic_torque_Nm = 0;
  std::string clutch;
  std::optional<double> input_speed_rpm, speed_ratio;
  std::optional<std::string> excitation, label, processing;
  std::size_t n_frequencies = 0;
  double f_min_Hz = 0, f_max_Hz = 0;   // 0 when n_frequencies == 0
  bool has_phase = false, has_coherence = false, has_speed_frf = false;
  bool has_record = false, has_tone_phase = false;  // per-tone record numbers / excitation phases
  std::size_t n_records = 0;
};

struct DatasetSummary {
  std::string hardware, description;
  std::size_t n_points = 0, n_frequencies = 0, n_records = 0;
  std::vector<PointSummary> points;
};

DatasetSummary Summarize(const Dataset& dataset);
std::string FormatSummary(const DatasetSummary& summary);  // human-readable, ends in '\n'

}  // namespace ttfit::data
