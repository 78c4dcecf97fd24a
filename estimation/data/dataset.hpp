// The ttfit-dataset, version 1 (../shared/design/data.md): one file per hardware campaign,
// a set of operating points each with a measured TTFRF and optional raw time records.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace ttfit::data {

// Raw time data of one record (/points/<id>/records/<k>).
struct RawRecord {
  std::string name;                 // <k>
  double fs_Hz = 0;
  std::vector<double> tones_Hz;
  std::vector<double> phases_deg;
  std::vector<double> t_in_Nm, t_out_Nm, s_in_rpm, s_out_rpm;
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

  std::vector<double> frequency_Hz;  // > 0, strictly increasing
  std::vector<double> ttfrf;         // |T_out/T_in|, linear, > 0
  std::vector<double> phase_deg;     // optional (empty = absent)
  std::vector<double> coherence;     // optional, 0..1
  std::vector<double> speed_frf;     // optional, |S_out/T_in| in rpm/Nm
  std::vector<RawRecord> records;    // optional raw time data
};

struct Dataset {
  std::string hardware;
  std::string description;
  std::vector<MeasuredPoint> points;

  const MeasuredPoint* FindPoint(const std::string& id) const;
};

}  // namespace ttfit::data
