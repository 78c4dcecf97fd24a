// Virtual test (dissertation appendix A.2): a model is "measured" exactly as the lab measures
// hardware. For every operating point of a test plan and every record, the time simulation
// starts from the operating point's steady state, plays the record's multi-sine through a
// settle time and the acquired record, samples T_in, T_out, S_in, S_out at fs over the record
// window only, and processes them with the lab's chain (signal::ComputeRecordResponse via
// data::ProcessRecords) into a data::MeasuredPoint. Records run in parallel; the output does not
// depend on the number of threads. `ttfit synth` adds sensor noise and an imbalance tone
// (synth.hpp). Documentation: docs/virtual_test.md.
#pragma once

#include "estimation/data/dataset.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/linear.hpp"
#include "models/network.hpp"
#include "models/simulation/simulator.hpp"

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace ttfit::estimation {

// The time integration of one assembly. The production back end wraps models::Simulator
// (CVODE); tests and other integrators can supply their own through VirtualTestOptions.
class RecordSimulator {
 public:
  virtual ~RecordSimulator() = default;
  virtual void ResetToSteadyState() = 0;
  // Same contract as models::Simulator::Run: integrates from the current state/time (0 after a
  // reset) through output_times, u(t) = total excitation torque (N m) at simulator time t.
  virtual models::SimulationResult Run(std::span<const double> output_times,
                                       const std::vector<std::string>& signals,
                                       const std::function<double(double)>& u) = 0;
};
using SimulatorFactory =
    std::function<std::unique_ptr<RecordSimulator>(const models::Assembly&, const models::SimulationOptions&)>;

// The CVODE back end (models::Simulator).
SimulatorFactory CvodeSimulatorFactory();

// Hook applied to each record's sampled signals before processing (used by synth to add noise
// and rig artifacts). point/record are 0-based; it must be deterministic in its arguments.
using RecordHook = std::function<void(std::size_t point, std::size_t record, const signal::OperatingPoint& op,
                                      signal::RecordSignals& signals)>;

struct VirtualTestOptions {
  models::SimulationOptions simulation;
  bool keep_raw = false;          // keep the raw time records in the MeasuredPoints
  unsigned threads = 0;           // 0 = std::thread::hardware_concurrency()
  bool progress = false;          // "point 2/4 record 17/34" on stderr
  // Settle time. The simulation starts at the steady state of the mean motion, but the
  // dynamic response still has a start-up transient that decays as exp(-t/tau) with
  // tau = 1/|Re(lambda)| of the slowest decaying (non-rigid) mode of the linearised model. The
  // simulated settle time is max(plan.settle_s, ln(1/settle_tolerance) * tau_max), capped at
  // max_settle_s, so the transient left in the record is below settle_tolerance of its
  // start-up size (1e-4 -> 9.2 tau: the 2-DOF dyno (tau = 0.74 s) needs 6.8 s, the rig's
  // 1 Hz controller mode with zeta 0.5 (tau = 0.32 s) 2.9 s). Extending the settle time does
  // not change the record: its time origin stays at the record start.
  bool auto_settle = true;
  double settle_tolerance = 1e-4;
  double max_settle_s = 60;
  SimulatorFactory simulator;     // empty = CvodeSimulatorFactory()
  RecordHook record_hook;         // optional (synth)
};

struct PointInfo {
  double settle_s = 0;            // settle time actually simulated
  double slowest_tau_s = 0;       // tau_max of the linearised model (0 if unknown)
};

struct VirtualTestResult {
  data::Dataset dataset;          // hardware = model name, one point per plan point
  std::vector<PointInfo> points;
  long rhs_evaluations = 0;
  double wall_time_s = 0;
};

// Checks that the plan can be run on the model before simulating (throws std::invalid_argument,
// one line naming the plan and the record/tone): every tone below Nyquist and on the bin grid,
// the record at least one block long (1/df), a model with an excitation node and the TTFRF
// output sensor.
void ValidatePlanForModel(const models::Network& net, const signal::TestPlan& plan);

// The records played at plan point `point` as the linear TTFRF takes them (models::ToneRecord:
// tones and excitation phases in rad), for the multi-tone describing function.
std::vector<models::ToneRecord> PlanToneRecords(const signal::TestPlan& plan, std::size_t point);

VirtualTestResult RunVirtualTest(const models::Model& model, const signal::TestPlan& plan,
                                 const VirtualTestOptions& options = {});

// One plan point with a given parameter vector (SI, the model's ParameterSet order); for
// time-domain calibration (no reload of the model).
data::MeasuredPoint SimulateDatasetPoint(const models::Model& model, const std::vector<double>& params,
                                         const signal::TestPlan& plan, std::size_t point,
                                         const VirtualTestOptions& options = {});

// Settle time used for an assembly (see VirtualTestOptions::auto_settle); fills info.
double RequiredSettle_s(const models::Assembly& assembly, const signal::TestPlan& plan,
                        const VirtualTestOptions& options, PointInfo* info = nullptr);

}  // namespace ttfit::estimation
