// Test plans: the stepped (multi-)sine test matrix of dissertation appendix A.3, read from a
// PLAN.yaml (format: docs/plan_format.md). A plan is a list of operating points; at every point
// the actuator plays the same sequence of records, each a multi-sine (eq. 5.1)
//   T(t) = T_mean + A * sum_i sin(2 pi f_i t + phi_i)      (A: the point's amplitude, per tone)
// of `tones_per_record` frequencies taken from the plan's frequency list, grouped `spaced`
// (tone j of record r is f[j*R + r], R = ceil(n_freq/tones): the lab's spacing = 1) or
// `sequential` (record r holds f[r*tones .. r*tones+tones-1]: spacing = 0). The last records
// may hold fewer tones. Each frequency has one phase: 0 (phases: zero) or a random integer
// degree 0..359 drawn from std::mt19937_64(seed) in frequency order (phases: random); with
// per_point_phases: true point p uses the seed MixSeed(seed, p) instead, so points differ but
// stay reproducible.
//
// Explicit records (`records:`, a test matrix measured elsewhere) replace the frequency list
// and the generating excitation keys: the records are given inline or as a CSV in the format of
// FormatPlanCsv, either the same for every point or, from a CSV whose points differ, per point
// (`point_records`). frequencies_Hz is then the union of their tones and tones_per_record the
// most tones in one record.
//
// Time origin: t = 0 is the start of the acquired record; the settle time precedes it
// (t in [-settle, 0)), so a record's spectrum shows the tone phases as phi - 90 deg.
#pragma once

#include "estimation/signal/frf.hpp"
#include "estimation/signal/multisine.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::signal {

// Bad plan input. The message is one line: "<file>:<line>: <key path>: <problem>", e.g.
//   plan.yaml:14: points[1].amplitude: must be > 0 (got '-5 Nm')
class PlanError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Ceiling of samples per record and per settle time (fs * record, fs * settle): 1e8 (800 MB a
// channel), so a typo in fs or record is refused instead of exhausting memory.
inline constexpr double kMaxRecordSamples = 1e8;

// Quantities with units as strings: "750 rpm", "78.5 rad/s", "150 Nm", "0.5 Hz", "20 s",
// "45 deg", "0.5 rad".
enum class Quantity { Speed, Torque, Frequency, Time, Angle };
// Returns the value in rpm, Nm, Hz, s or deg. Throws std::invalid_argument (no location) for a bare
// number, an unknown unit, a unit of another kind, or a malformed/non-finite number.
double ParseQuantity(const std::string& text, Quantity kind);

enum class ToneGrouping { Spaced, Sequential };
enum class PhaseMode { Random, Zero };

struct OperatingPoint {
  std::string label;                // unique; default "<speed>rpm_<mean>Nm_<amplitude>Nm"
  double speed_rpm = 0;             // output speed, >= 0
  double mean_torque_Nm = 0;
  double amplitude_Nm = 0;          // dynamic amplitude of each tone, > 0
  std::string clutch = "locked";    // "locked" | "open"
  std::optional<double> speed_ratio;  // open converters: output/input speed, (0, 1]
  int line = 0;                     // line in the plan file (for messages)
};

struct PlanRecord {
  int index = 0;                    // 1-based record number (the lab's "Test pt n")
  std::vector<double> tones_Hz;     // ascending
  std::vector<double> phases_deg;   // one per tone
};

struct TestPlan {
  std::string source;               // file name (for messages)
  std::string name, description;
  double fs_Hz = 2048;
  double settle_s = 0;              // excitation time before each record
  double record_s = 20;             // acquired record length
  SpectralSettings spectral;
  std::vector<double> frequencies_Hz;  // all excitation frequencies, ascending, unique
  int tones_per_record = 3;         // explicit records: the most tones in one record
  ToneGrouping grouping = ToneGrouping::Spaced;
  PhaseMode phase_mode = PhaseMode::Random;
  std::uint64_t seed = 1;
  bool per_point_phases = false;
  std::vector<OperatingPoint> points;
  std::vector<PlanRecord> records;  // the records with the phases of seed (point-independent);
                                    // explicit records: those of every point, or of point 0
                                    // when point_records is set
  bool explicit_records = false;    // the records came from `records:` (inline or a CSV)
  // Explicit records that differ per point (a CSV test matrix): empty, or one list per point
  // in the order of `points`. Code that makes a plan of selected points must clear it.
  std::vector<std::vector<PlanRecord>> point_records;

  std::size_t RecordSamples() const;  // round(record_s * fs)
  std::size_t SettleSamples() const;  // round(settle_s * fs)
  // The records played at point p: point_records[p] if set, else the records of the seed
  // MixSeed(seed, p) with per_point_phases, else records. Throws std::out_of_range for a bad
  // index.
  std::vector<PlanRecord> RecordsAt(std::size_t point) const;
};

TestPlan LoadTestPlan(const std::string& path);
// A `records:` CSV file name is relative to the folder of source_name.
TestPlan ParseTestPlan(const std::string& yaml_text, const std::string& source_name);

// Groups frequencies into records (see the header comment); phases per frequency.
std::vector<PlanRecord> GroupTones(const std::vector<double>& frequencies_Hz,
                                   const std::vector<double>& phases_deg, int tones_per_record,
                                   ToneGrouping grouping);
// One phase per frequency: zeros, or integer degrees 0..359 from mt19937_64(seed).
std::vector<double> PlanPhases(std::size_t n_frequencies, PhaseMode mode, std::uint64_t seed);

// The excitation torque of record `record` (0-based position in RecordsAt(point)) at point
// `point` (0-based): mean + amplitude * sum of the record's tones.
MultiSine RecordExcitation(const TestPlan& plan, std::size_t point, std::size_t record);
// Its samples at fs: the acquired record (RecordSamples(), t = k/fs) or, with
// include_settle, settle + record (t = -settle_s + k/fs).
std::vector<double> RecordTorque_Nm(const TestPlan& plan, std::size_t point, std::size_t record,
                                    bool include_settle = false);

// CSV, one row per point and record:
//   point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg,f2_Hz,phase2_deg,...
// (as many tone column pairs as tones_per_record; empty cells for records with fewer tones).
// A plan's `records:` reads this format back (the test matrix of docs/plan_format.md).
std::string FormatPlanCsv(const TestPlan& plan);
// Atomic write (path.tmp, then rename). Throws std::runtime_error on I/O failure.
void WritePlanCsv(const TestPlan& plan, const std::string& path);

}  // namespace ttfit::signal
