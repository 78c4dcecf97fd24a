// A network element: one torque law between its ports (nodes), optionally with its own extra
// coordinates (a pendulum angle) and first-order states (a controller integrator).
// Elements are const after construction; parameter values live in a ParameterSet and are
// read through the indices an element stores, so an estimator changes values freely.
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace ttfit::models {

inline constexpr int kGround = -1;
inline constexpr int kMaxLocal = 6;  // ports + extra dofs (or states) of one element

using LocalVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxLocal, 1>;
using LocalMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxLocal, kMaxLocal>;

// What an element sees, for its local dofs (ports first, then its extra dofs).
struct ElementState {
  double t = 0;
  LocalVector phi;         // angle relative to the mean motion (rad); absolute when not spinning
  LocalVector w;           // absolute speed (rad/s)
  LocalVector mean_w;      // mean speed at the operating point (rad/s)
  LocalVector z;           // the element's first-order states
  const double* p = nullptr;   // all parameter values (SI)
  bool mean_only = false;  // steady-state evaluation: time-varying sources give their mean
  // The steady-state solver's passes for elements with a gap (HasGap): 0 the exact law; 2 the
  // gap closed (a spring); +1 / -1 the branch of that side extended across the gap.
  int steady_branch = 0;
};

// Local tangent matrices (all zero-initialised by Resize).
struct ElementTangent {
  LocalMatrix K;   // -d f / d phi     (ndof x ndof)
  LocalMatrix C;   // -d f / d w       (ndof x ndof)
  LocalMatrix M;   // mass matrix contribution (ndof x ndof)
  LocalMatrix Kz;  // -d f / d z       (ndof x nz)
  LocalMatrix Zp;  // d zdot / d phi   (nz x ndof)
  LocalMatrix Zv;  // d zdot / d w     (nz x ndof)
  LocalMatrix Zz;  // d zdot / d z     (nz x nz)
  void Resize(int ndof, int nz);
};

// Extra information for linearisation about an operating point.
struct LinearizationContext {
  double frequency_rad_s = std::numeric_limits<double>::quiet_NaN();
  // Amplitude of the element's relative speed (port 0 minus port 1) at this frequency, for
  // amplitude-dependent elements (describing functions). NaN when unknown.
  double rel_speed_amplitude = std::numeric_limits<double>::quiet_NaN();
  // Multi-tone records (models/describing.hpp): the complex equivalent damping of the element's
  // law (tanh or sampled) at this tone, G = c + i c'' (N m s/rad): it adds c to the damping and
  // -omega c'' to the stiffness of its describing speed. Overrides rel_speed_amplitude when finite.
  std::complex<double> gain{std::numeric_limits<double>::quiet_NaN(), 0.0};
  bool HasGain() const { return std::isfinite(gain.real()); }
};

// The tanh law an amplitude-dependent element applies to its describing speed v (relative
// speed of its two ports, or the speed of its first extra dof): torque tanh(v / slip_speed),
// opposing v.
struct TanhLaw {
  double torque = 0;      // N m
  double slip_speed = 1;  // rad/s
};

// Exact stick-slip friction between an element's two ports (clutch, one_way_clutch,
// models/elements/clutch.hpp). The time simulation keeps each such element's mode itself:
// sliding (the torque below, opposing the relative speed w_rel = w_0 - w_1), stuck (w_rel held
// at zero by a constraint torque while that stays within the break-away torques) or
// disengaged; it switches modes at state events (models/simulation/simulator.hpp). Every value
// is in SI at time t with the parameter vector p.
class StickSlipLaw {
 public:
  virtual ~StickSlipLaw() = default;
  // A freewheel in parallel: w_rel may not become negative (port 0 may overrun port 1, never
  // lag it), whatever the torque; the element never disengages.
  virtual bool OneWay() const = 0;
  // The normal force (N); <= 0: disengaged (a clutch then carries nothing).
  virtual double NormalForce(const double* p, double t) const = 0;
  // Engaged where this is > 0: the normal force less a threshold of 1e-12 of its maximum, so
  // that a normal force resting at exactly zero reads as disengaged and its rise crosses zero
  // (a root function, never one that starts at zero). One definition for every use.
  virtual double EngagementMargin(const double* p, double t) const = 0;
  bool Engaged(const double* p, double t) const { return EngagementMargin(p, t) > 0; }
  // Magnitude of the sliding torque (N m, >= 0) at relative speed magnitude `slip` (rad/s).
  virtual double SlidingTorque(const double* p, double t, double slip) const = 0;
  // d SlidingTorque / d slip (N m s/rad).
  virtual double SlidingSlope(const double* p, double t, double slip) const = 0;
  // The largest torque the stuck element holds against sliding in `direction` (+1: w_rel would
  // grow positive, -1: negative); +inf where it never slides that way (a freewheel's -1).
  virtual double BreakAwayTorque(const double* p, double t, int direction) const = 0;
};

// What elements and constraints share: a name, ports (node indices, kGround for ground) and
// the parameter indices they read.
class NetworkPart {
 public:
  NetworkPart(std::string name, std::vector<int> ports) : name_(std::move(name)), ports_(std::move(ports)) {}
  virtual ~NetworkPart() = default;
  NetworkPart(const NetworkPart&) = delete;
  NetworkPart& operator=(const NetworkPart&) = delete;

  const std::string& name() const { return name_; }
  virtual std::string type() const = 0;
  const std::vector<int>& ports() const { return ports_; }
  int num_ports() const { return static_cast<int>(ports_.size()); }
  const std::vector<int>& parameter_indices() const { return params_; }

 protected:
  int UseParameter(int index) {
    params_.push_back(index);
    return index;
  }

 private:
  std::string name_;
  std::vector<int> ports_;
  std::vector<int> params_;
};

// The physical scales of the simulator's tolerance rule (simulator.hpp, "Tolerances"): the size
// of a drivetrain vibration's angle (0.57 deg), speed (about 10 rpm) and torque.
inline constexpr double kAngleScale_rad = 1e-2;
inline constexpr double kSpeedScale_rad_s = 1.0;
inline constexpr double kTorqueScale_Nm = 1.0;

class Element : public NetworkPart {
 public:
  using NetworkPart::NetworkPart;

  virtual int NumExtraDofs() const { return 0; }
  virtual std::vector<std::string> ExtraDofNames() const { return {}; }
  virtual int NumStates() const { return 0; }
  virtual std::vector<std::string> StateNames() const { return {}; }
  // The physical scale of each state (SI): the simulator's absolute tolerance of a state is
  // rtol times its scale (models/simulation/simulator.hpp, "Tolerances"). Default 1 per state.
  virtual std::vector<double> StateScales() const { return std::vector<double>(static_cast<size_t>(NumStates()), 1.0); }
  int num_local() const { return num_ports() + NumExtraDofs(); }

  // Adds the generalised forces on the local dofs to f (size num_local) and writes zdot.
  virtual void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const = 0;

  // Elements whose inertia depends on their configuration (a pendulum) add it here.
  virtual bool HasMass() const { return false; }
  virtual void AddMass(const ElementState& s, LocalMatrix& M) const {}

  // Exact tangent at s (used for Jacobians and, by default, for linearisation). The default
  // is a central finite difference of AddForces; linear elements override it exactly.
  virtual void ComputeTangent(const ElementState& s, ElementTangent& t) const;
  // An element whose law has a flat part where it carries no torque (a lash's gap): the
  // steady-state solver's Newton steps cannot cross it, so where they fail it solves again with
  // the element's branches extended (ElementState::steady_branch) and then exactly from there.
  virtual bool HasGap() const { return false; }
  // Whether fixed-step RK4 at a few steps per sample integrates the element as well as BDF
  // (Integrator::Auto, models/simulation/simulator.hpp). False for a law whose stiffness jumps
  // (a lash closing, a staged spring's knees and stop), a pendulum absorber and a speed source
  // (the stiff reference of its rig): Auto takes BDF for a network with one.
  virtual bool SmoothForFixedStep() const { return true; }

  // The linearisation used by the linear FRF about the operating point s. Default: the
  // tangent plus the mass at s. Amplitude-dependent elements (friction) override.
  virtual void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const;
  virtual bool IsAmplitudeDependent() const { return false; }
  // Amplitude-dependent elements: their tanh law at the operating point s.
  virtual TanhLaw DescribingLaw(const ElementState& s) const { return {}; }
  // Whether an amplitude-dependent element's describing function is its tanh law (friction,
  // the CPA's friction). An element with another describing function in Linearize (lash)
  // answers false; multi-tone records then sample its law (SampledTorque) where it has one, and
  // are refused where it has none (models/linear.hpp).
  virtual bool HasTanhLaw() const { return true; }
  // An amplitude-dependent element whose law is one of its describing angle and speed (a lash):
  // multi-tone records and their harmonic balance take its torque along the describing
  // coordinate (opposing positive motion, as a tanh law's) at samples of the angle about the
  // operating point (x, zero mean) and of the speed (v), over the record's common period. The
  // element places the samples about the mean angle its single-tone describing function would
  // choose (models/describing.hpp SampledLaw). It must also honour LinearizationContext::gain.
  virtual bool HasSampledLaw() const { return false; }
  virtual void SampledTorque(const ElementState& s, std::span<const double> x, std::span<const double> v,
                             std::span<double> tau) const {}
  // Where the sampled law is linear for every angle within +-X of the operating point (a lash
  // engaged all along, or inside its gap all along): true, with its stiffness and damping there,
  // which records then apply without sampling. False where it may not be.
  virtual bool SampledLawIsLinear(const ElementState& s, double X, double& k, double& c) const { return false; }

  // A compliant link (spring-like) to ground pins its node's mean speed to zero; any two-port
  // element between nodes makes them share a mean speed.
  virtual bool IsCompliant() const { return false; }
  // Whether the element's ports turn at one mean speed. An element that transmits torque through
  // a fluid (a torque converter) does not: the steady state finds the speed of the ports it
  // separates from the operating point's speed node by the torque balance.
  virtual bool SharesMeanSpeed() const { return true; }

  // Torque carried from port 0 to port 1, read by torque sensors: the force on port 1.
  virtual double CarriedTorque(const ElementState& s) const;

  // Named signals an element offers to free simulations besides phi_rel/w_rel/tau
  // (e.g. the pendulum angle). Default none.
  virtual std::vector<std::string> SignalNames() const { return {}; }
  virtual double Signal(const std::string& name, const ElementState& s) const { return 0.0; }

  // Frequencies (Hz) of the element's own time signals (a speed or torque source's tones), empty for
  // elements whose equations do not depend on time. A periodic steady state of a record must
  // have a period these fit too.
  virtual std::vector<double> OwnFrequencies_Hz(const double* p) const { return {}; }
  // Whether the element's own time signals do not repeat (a source's ramps, steps, tables and
  // sines that start at a time, models/waveform.hpp): the virtual test's periodic records refuse them.
  virtual bool HasAperiodicSignals() const { return false; }
  // Times (s) where the element's own time signals jump or kink (models/waveform.hpp corners):
  // the time simulation stops and restarts there. Default none.
  virtual std::vector<double> EventTimes(const double* p) const { return {}; }
  // Exact stick-slip friction (StickSlipLaw), or null.
  virtual const StickSlipLaw* AsStickSlip() const { return nullptr; }
};

// A linear holonomic constraint among node angles: sum_i a_i theta_i = 0 (gears, planetary,
// pinned hardware). Ground ports carry no coordinate and drop out.
class Constraint : public NetworkPart {
 public:
  using NetworkPart::NetworkPart;
  // Coefficients a_i for each port (same order as ports()); one row per equation.
  virtual std::vector<std::vector<double>> Equations(const double* p) const = 0;
  // A lock-up clutch holds only at operating points with the clutch locked (OperatingPoint).
  virtual bool HoldsOnlyWhenLocked() const { return false; }
  // The stuck state of an exact stick-slip clutch (models/elements/clutch.hpp): it holds in the
  // linear analysis and the steady state where the clutch is engaged (normal force > 0 at
  // t = 0), and the time simulation lets it slip (Assembly::WithClutchesFree). Null otherwise.
  virtual const StickSlipLaw* HeldStickSlip() const { return nullptr; }
};

}  // namespace ttfit::models
