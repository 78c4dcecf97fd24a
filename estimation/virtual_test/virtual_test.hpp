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
#include "estimation/virtual_test/periodic.hpp"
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
  // State access for the periodic steady state (periodic.hpp). A back end without it keeps
  // HasState() false and its records settle.
  virtual bool HasState() const { return false; }
  virtual std::vector<double> State() const { return {}; }
  virtual void SetState(std::span<const double> x, double time_s) {}
  // Whether the last Run() took adaptive steps (its result is then noisy at the integrator's
  // error level as a function of the start state).
  virtual bool LastRunAdaptive() const { return true; }
  // The step limit of a Run() (0 = leave it): a periodic search bounds the work an extrapolated
  // start state may cost. Returns the previous limit (0 when the back end has none).
  virtual long SetMaxSteps(long max_steps) { return 0; }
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
  models::SimulationOptions simulation{.rtol = models::kRecordRtol};  // records: rtol 1e-7 (simulator.hpp)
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
  // Periodic steady state (periodic.hpp, docs/virtual_test.md): a record whose tones have a
  // common period on the df grid starts at its periodic state, found by Anderson-accelerated
  // shooting, and is that orbit sampled over one period and repeated; no settle time is
  // simulated. The settle above is the fallback, counted with its reason in PointInfo: a tone off
  // the grid, a back end without state access, or
  // no convergence within the budget (then the settle starts from the best iterate).
  // periodic_options.max_periods 0 = the periods the settle path would have simulated.
  bool periodic = true;
  PeriodicOptions periodic_options{.max_periods = 0};
  std::shared_ptr<PeriodicWarmStarts> warm_starts;  // optional: starts from earlier tests' states
};

struct PointInfo {
  double settle_s = 0;            // settle time of the settle path (records that fall back)
  double slowest_tau_s = 0;       // tau_max of the linearised model (0 if unknown)
  int periodic_records = 0;       // records started at their periodic state
  int settled_records = 0;        // records that fell back to the settle
  long periods = 0;               // periods integrated by the periodic search
  std::string settle_reason;      // why the first record that settled did (empty if none)
  // Where the point's time went, in seconds of the threads that ran it (summed over records):
  // set-up (assemblies, the modal analysis behind the settle time), the periodic searches (also
  // those that failed), the records read from their orbits, the settle path's integrations
  // (settle + record), the lab's processing.
  double setup_s = 0, search_s = 0, orbit_s = 0, settle_run_s = 0, processing_s = 0;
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
// info (may be null) receives the point's settle / periodic-state account.
data::MeasuredPoint SimulateDatasetPoint(const models::Model& model, const std::vector<double>& params,
                                         const signal::TestPlan& plan, std::size_t point,
                                         const VirtualTestOptions& options = {}, PointInfo* info = nullptr);

// Settle time used for an assembly (see VirtualTestOptions::auto_settle); fills info.
double RequiredSettle_s(const models::Assembly& assembly, const signal::TestPlan& plan,
                        const VirtualTestOptions& options, PointInfo* info = nullptr);

}  // namespace ttfit::estimation
