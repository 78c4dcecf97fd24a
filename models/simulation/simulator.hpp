// Time simulation of an Assembly: SUNDIALS CVODE (BDF, Newton with a dense direct linear
// solver and an element-assembled Jacobian) or fixed-step RK4 (SimulationOptions::integrator
// below). The state is x = [q; q'; z] in the assembly's perturbation coordinates. The
// implementation lives in simulator.cpp.
#pragma once

#include "models/assembly.hpp"

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace ttfit::models {

// Integrator of Run():
//  Bdf      CVODE BDF with Newton and a dense direct solver (the reference path; tolerances
//           below).
//  FixedRk4 classical RK4 at a fixed step: every output interval is cut into equal sub-steps
//           no longer than min(fixed_step_stability / rho, max_step_s, fixed_step_max_s), rho = spectral radius
//           of the Jacobian at the steady state (where tanh friction is stuck, i.e. at its
//           stiffest). For forced responses at tones f the TTFRF error scales as
//           (2 pi f h)^4 / 120 (2e-6 at 40 Hz with h = 1/2048 s); see docs/virtual_test.md.
//  Auto     FixedRk4 when it needs at most fixed_step_max_substeps sub-steps per output
//           interval and the network has no stiffening or configuration-mass element (lash,
//           staged spring, pendulum absorber, speed source), else Bdf; and Bdf again if the
//           fixed-step run goes non-finite.
//  Default  Bdf for models::Simulator; the virtual test's record back end reads it as Auto.
enum class Integrator { Default, Bdf, FixedRk4, Auto };

// Default relative tolerances (SimulationOptions::rtol): free simulations, and the virtual
// test's records (estimation::VirtualTestOptions).
inline constexpr double kFreeSimulationRtol = 1e-10;
inline constexpr double kRecordRtol = 1e-7;

struct SimulationOptions {
  Integrator integrator = Integrator::Default;
  double fixed_step_stability = 1.5;  // rho h bound of the fixed-step path (RK4 limit ~2.8)
  int fixed_step_max_substeps = 4;    // Auto: fixed step only up to this many per interval
  double fixed_step_max_s = 0;        // fixed-step path: step bound for accuracy (0 = none);
                                      // the virtual test sets 0.2 / (2 pi f_max of the plan)
  // Tolerances. CVODE's error weight of state i is 1 / (rtol |x_i| + atol_i), and the rule is
  // atol_i = rtol * (the state's physical scale): kAngleScale_rad (1e-2 rad) for angles (node
  // angles and extra dofs: a pendulum's angle), kSpeedScale_rad_s (1 rad/s) for speeds, and
  // Element::StateScales() for element states (a controller's integral 1e-2 rad, a converter's
  // lag torques 1 N m, the toroidal flow 1e-3 m^3/s): one number sets the accuracy of every kind
  // of state alike (the scales are per kind, not per state). The
  // default rtol is the one at which halving every tolerance moves no sensor of a shipped
  // campaign's rig and no signal of a Modelica reference model by 1e-4 of its range
  // (tests/estimation/virtual_test/tolerance_halving_test.cpp); the virtual test's records ask
  // less (kRecordRtol, their TTFRFs are what is compared). atol_* > 0 override a whole class.
  double rtol = kFreeSimulationRtol;
  double atol_angle = 0;       // > 0: absolute tolerance on every angle (rad), else the rule
  double atol_speed = 0;       // > 0: absolute tolerance on every speed (rad/s), else the rule
  double atol_state = 0;       // > 0: absolute tolerance on every element state, else the rule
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
  long events = 0;  // restarts at state events (clutch mode switches) and at time-signal corners
  std::vector<double> event_times;  // the state events' times (s): where a clutch's mode ended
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
  // Whether the last Run() integrated with CVODE (adaptive steps) rather than the fixed step.
  bool LastRunAdaptive() const;
  // The step limit of each Run() (SimulationOptions::max_steps), e.g. tightened while a
  // periodic search tries extrapolated states.
  void SetMaxSteps(long max_steps);
  long max_steps() const;
  // The state x = [q; q'; z] (perturbation coordinates, size 2 nq + nz) and its replacement
  // (in the coordinates of assembly(): with an engaged clutch, the given assembly's with the
  // clutch free to slip, Assembly::WithClutchesFree)
  // (for periodic steady states and warm starts). SetState checks the size and finiteness.
  std::vector<double> State() const;
  void SetState(std::span<const double> x, double time_s);
  // The assembly the simulation integrates: the one given, or its WithClutchesFree().
  const Assembly& assembly() const;

 private:
  struct Impl;
  Impl* impl_;
};

// The absolute tolerance of each state x = [q; q'; z] by the rule of SimulationOptions (rtol times
// the state's scale, or atol_angle / atol_speed / atol_state where > 0): the integrator's error
// weights, also those of the virtual test's periodic search.
std::vector<double> StateTolerances(const Assembly& assembly, const SimulationOptions& options);
// The absolute tolerance on speeds by that rule (a clutch's slip-stop margin is ten of it).
double SpeedTolerance(const SimulationOptions& options);

// The names accepted by Run() for a network (for --help and error messages).
std::vector<std::string> AvailableSignals(const Network& net);

}  // namespace ttfit::models
