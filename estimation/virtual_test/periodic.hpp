// Periodic steady state of a record (docs/virtual_test.md, "Periodic steady state").
//
// A record's excitation is periodic: its tones sit on the df grid, so the mean torque plus
// tones repeats after P = 1 / (gcd of the tone numbers * df), and the rig's response settles
// onto an orbit of that period. Instead of simulating a settle time long enough for the
// slowest mode's start-up transient to decay (ln(1e4) time constants, up to a minute for a
// lightly damped rig mode), the state x0 at the record's start with Phi_P(x0) = x0 (Phi_P =
// the simulator's flow over one period) is found directly: fixed-point iteration on the period
// map accelerated by Anderson mixing (Walker & Ni, SIAM J. Numer. Anal. 49, 2011), which for a
// linear map is GMRES on (M - I) x = b with M the monodromy matrix: the slow modes the plain
// iteration would need hundreds of periods for are removed in a few. The record is then the
// orbit: sampled over one period on a uniform grid no coarser than 1/fs (the grid the period map
// integrates on, so the orbit is exactly periodic for the integrator), then read at the record's
// sample times t mod P, directly when the period holds a whole number of samples, else from the
// orbit's Fourier series (every harmonic below the grid's Nyquist: what the record resolves).
// No settle and no record is integrated.
#pragma once

#include "models/simulation/simulator.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ttfit::estimation {

class RecordSimulator;

// The common period of tones (Hz) on a df grid, 1 / (gcd of the tone numbers * df). Empty with
// *why set when the record is not periodic on the grid (a tone off it).
struct RecordPeriod {
  double period_s = 0;
};
std::optional<RecordPeriod> CommonPeriod(std::span<const double> tones_Hz, double df_Hz, std::string* why);

struct PeriodicOptions {
  int max_periods = 60;      // periods integrated at most
  // Anderson history, capped at the state size n: with the whole history the mixing is GMRES on
  // the linearised map and ends in at most n + 1 periods even when every mode is slow against a
  // short period (a 20 Hz tone's 0.05 s against a 1 Hz controller mode).
  int depth = 64;
  // Converged when max_i W_i |Phi(x)_i - x_i| <= tolerance, W_i = 1 / (rtol |x_i| + atol_i)
  // the integrator's own error weights: 1e-3 leaves a periodicity defect a thousandth of what
  // the integrator resolves in one step.
  double tolerance = 1e-3;
  // An adaptive integrator (BDF) makes the period map noisy at its global error, well above
  // its local tolerance: with it, a defect that stops falling (2 periods without a new best)
  // at or below noise_tolerance is converged (1e3 at rtol 1e-7: 1e-4 of the
  // state; the settle path's default settle leaves 5e-3 on a rig whose friction slips,
  // tests/estimation/virtual_test/periodic_test.cpp).
  double noise_tolerance = 1e3;
  // Stop (not converged) when the best defect has not fallen for this many periods once the
  // history is full (depth + 2 periods).
  int stall_periods = 8;
};

struct PeriodicResult {
  bool converged = false;
  int periods = 0;                     // periods integrated
  double defect = 0;                   // weighted defect of x0 (see PeriodicOptions::tolerance)
  std::string reason;                  // why it did not converge
  std::vector<double> x0;              // the periodic state (best iterate when not converged)
  // The requested signals over one period from x0 on the period map's grid: values[s][j] at
  // t = j P / grid, j < grid.
  std::vector<std::vector<double>> values;
  std::size_t grid = 0;
  long rhs_evaluations = 0;
};

// Periodic states of earlier virtual tests, by (plan point, record): successive virtual tests of
// a fit differ by small parameter steps, so the last periodic state of a record is a start that
// leaves little transient to remove. The virtual test stores each state as its offset from the
// point's steady state (the static twist and controller states at the mean torque) and adds the
// new steady state back: a stiffness step moves the static twist by far more than it moves the
// vibration about it. Shared by the threads of a virtual test.
class PeriodicWarmStarts {
 public:
  std::vector<double> Get(std::size_t point, std::size_t record) const {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = x_.find({point, record});
    return it == x_.end() ? std::vector<double>{} : it->second;
  }
  void Put(std::size_t point, std::size_t record, std::vector<double> x) {
    std::lock_guard<std::mutex> lock(mu_);
    x_[{point, record}] = std::move(x);
  }

 private:
  mutable std::mutex mu_;
  std::map<std::pair<std::size_t, std::size_t>, std::vector<double>> x_;
};

// Finds the periodic state of sim under u(t) (t = 0 at the period start) from x_start.
// atol, rtol: the error weights (see PeriodicOptions::tolerance). neutral (states x r, may be
// empty): state directions no force depends on (a shift of every angle of a group of nodes),
// along which the orbit may drift from period to period without changing any torque or speed
// (a converter's pump whose mean speed shifts under the tones): the state is periodic modulo
// them, and the defect leaves them out.
// The period map integrates on grid = ceil(P fs) equal intervals (grid = P fs exactly when the
// period holds a whole number of samples) and samples `signals` there.
PeriodicResult FindPeriodicState(RecordSimulator& sim, const std::function<double(double)>& u,
                                 const RecordPeriod& period, double fs_Hz, const std::vector<std::string>& signals,
                                 std::vector<double> x_start, const std::vector<double>& atol, double rtol,
                                 const Eigen::MatrixXd& neutral, const PeriodicOptions& options);

// The record's n samples at t_k = k / fs of a periodic signal given on `grid` equal intervals
// of its period P (values[j] at j P / grid): by index when P fs = grid, else from the signal's
// Fourier series over the period (harmonics below grid / 2) — by one inverse FFT over a block of
// block_samples samples when the signal repeats over it (a whole number of periods: fs / df
// samples for tones on the df grid), else term by term at each sample time.
std::vector<double> SamplePeriodic(const std::vector<double>& values, double period_s, double fs_Hz, std::size_t n,
                                   std::size_t block_samples = 0);

// The integrator's error weights W_i = 1 / (rtol |x_i| + atol_i), and the periodicity defect
// max_i W_i |f_i| of f = x_next - x with its neutral components (least squares in W) removed;
// f_out receives f.
Eigen::VectorXd ErrorWeights(const Eigen::VectorXd& x, const std::vector<double>& atol, double rtol);
double PeriodicityDefect(const Eigen::VectorXd& x, const Eigen::VectorXd& x_next, const Eigen::VectorXd& w,
                         const Eigen::MatrixXd& neutral, Eigen::VectorXd* f_out = nullptr);

// The neutral directions of an assembly at its steady state: the null space of the angle
// tangent of the forces and element-state rates, as full-state vectors (angles only).
Eigen::MatrixXd NeutralDirections(const models::Assembly& a);

}  // namespace ttfit::estimation
