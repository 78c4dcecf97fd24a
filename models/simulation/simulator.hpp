// Time simulation of an Assembly with SUNDIALS CVODE (BDF, Newton with a dense or banded
// direct linear solver and an element-assembled Jacobian). The state is x = [q; q'; z] in
// the assembly's perturbation coordinates. Contract agreed before implementation; the
// implementation lives in simulator.cpp.
#pragma once

#include "models/assembly.hpp"

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace ttfit::models {

struct SimulationOptions {
  double rtol = 1e-7;          // CVODE relative tolerance
  double atol_angle = 1e-9;    // absolute tolerance on angles (rad)
  double atol_speed = 1e-7;    // absolute tolerance on speeds (rad/s)
  double atol_state = 1e-9;    // absolute tolerance on element states
  double max_step_s = 0;       // 0 = no limit
  long max_steps = 10'000'000; // per Run()
};

// A signal to sample: sensor names ("T_in"), node angle/speed ("hub.phi", "hub.w"),
// element relative angle/speed/torque ("damper.phi_rel", "damper.w_rel", "damper.tau") and
// element-specific signals ("cpa.psi"). Values in SI (rad, rad/s, N m); "<...>.w_rpm" in rpm.
struct SimulationResult {
  std::vector<double> time_s;
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;   // values[signal][sample]
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long steps = 0;
};

class Simulator {
 public:
  Simulator(const Assembly& assembly, const SimulationOptions& options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Start from the operating point's steady state (q0, 0, z0): the rig's mean motion with
  // springs preloaded by the mean torque and the controller integrator at its steady value.
  void ResetToSteadyState();
  // Start from the model file's initial node angles and speeds (free simulations).
  void ResetToInitialConditions();

  // Integrates from the current state and time through `output_times` (increasing, >= the
  // current time), sampling `signals` at each. u(t) is the total torque at the excitation
  // node (mean + dynamic); pass nullptr for none. Throws ComputationError naming the time,
  // the state that blew up and its element or node when CVODE fails.
  SimulationResult Run(std::span<const double> output_times, const std::vector<std::string>& signals,
                       const std::function<double(double)>& u);

  double time() const;

 private:
  struct Impl;
  Impl* impl_;
};

// The names accepted by Run() for a network (for --help and error messages).
std::vector<std::string> AvailableSignals(const Network& net);

}  // namespace ttfit::models
