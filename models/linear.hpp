// Linear analysis about an operating point: state space (A, B, C, D), frequency response,
// TTFRF between two sensors, and modes (fn, zeta from the eigenvalues of A).
#pragma once

#include "models/assembly.hpp"

#include <Eigen/Dense>

#include <complex>
#include <span>
#include <string>
#include <vector>

namespace ttfit::models {

// x = [q; q'; z], u = excitation torque (N m), y = all sensors (SI) in network order.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  std::vector<std::string> state_names;
  std::vector<std::string> output_names;
};

// Linearises the assembly about its steady state. `ctx` (one per element, may be null) feeds
// amplitude-dependent elements (describing functions).
StateSpace ComputeStateSpace(const Assembly& a, const std::vector<LinearizationContext>* ctx = nullptr);

// Frequency response of every output, H(jw) = C (jw I - A)^-1 B + D: rows = frequencies,
// columns = outputs. Fast path: one Hessenberg reduction of A, then O(n^2) per frequency.
Eigen::MatrixXcd ComputeFrequencyResponse(const StateSpace& ss, std::span<const double> frequency_Hz);
// Baseline: a dense complex LU solve per frequency (for benchmarks and cross-checks).
Eigen::MatrixXcd ComputeFrequencyResponseDirect(const StateSpace& ss, std::span<const double> frequency_Hz);

struct Ttfrf {
  std::vector<double> frequency_Hz;
  std::vector<std::complex<double>> value;  // output / input
  std::vector<double> magnitude;
  std::vector<double> phase_deg;
};

// TTFRF of the network's output sensor over its input sensor (or over the excitation torque
// when the input sensor is absent). Amplitude-dependent elements are linearised per frequency
// by a fixed-point iteration on their relative-speed amplitude at op.amplitude_Nm.
Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz);

// The elements' linearisation contexts of the single-tone describing function at one tone (the
// amplitudes ComputeTtfrf's fixed point reaches there), for ComputeStateSpace(a, &ctx): every
// response of the network, not only the TTFRF, as the describing function sees it. Empty when
// no element depends on the amplitude.
std::vector<LinearizationContext> DescribingContexts(const Assembly& a, double frequency_Hz);

// A multi-tone record of a test: tones played together, each at the operating point's
// amplitude with its own excitation phase, T = T_mean + A sum_k sin(2 pi f_k t + phi_k).
struct ToneRecord {
  std::vector<double> frequency_Hz;  // every tone of the record (also those not asked for)
  std::vector<double> phase_rad;     // phi_k, one per tone
};

// The TTFRF as measured with these records: the tones of a record of two or more are
// linearised together by the multiple-input describing function of each amplitude-dependent
// element over the record's common period (models/describing.hpp), so the friction slip the
// resonant tone causes lowers the damping the other tones see. A frequency in no record, or in
// a record of one, is played alone (the single-tone form above, exactly). The tones of a
// record must lie on a common grid (f_k = n_k df, as the plans' tones do).
Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz, std::span<const ToneRecord> records);

// What the multi-tone form solved for each record (in the order of `records`; a record of one
// tone has an empty entry): the harmonic numbers of the balance's components on the record's
// grid df (the tones first, then the harmonic and intermodulation lines the balance kept), the
// tones' describing speeds at the describing-function fixed point (z_df, elements x tones) and
// the components' at the harmonic balance (z, elements x components; empty when no line was
// kept).
struct MultiToneState {
  struct Record {
    std::vector<int> harmonics;
    double df_Hz = 0;
    Eigen::MatrixXcd z_df, z;
  };
  std::vector<Record> records;
};

// The same, started from `from` where given (the state an evaluation of the same records a
// small parameter step away solved: a finite-difference column of a fit): a record whose
// balance kept harmonic lines starts its harmonic balance from their speeds (no screening, no
// tones' fixed point unless `solved` asks for it), one that kept none its tones' fixed point,
// so the values differ from a cold evaluation only within the balances' tolerance (1e-10) and
// by the lines kept; a record whose state does not fit (other tones, grid or elements) or whose
// balance does not reach that tolerance from it is solved cold. `solved`, where given, receives
// this evaluation's state.
Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz, std::span<const ToneRecord> records,
                   const MultiToneState* from, MultiToneState* solved);

struct Mode {
  double fn_Hz = 0;
  double zeta = 0;
  std::string kind;               // "oscillatory", "real" (overdamped/first-order) or "rigid"
  std::complex<double> eigenvalue;
  std::string dominant;           // coordinate with the largest modal displacement
};

std::vector<Mode> ComputeModes(const StateSpace& ss);

// Evenly spaced frequencies fmin..fmax (inclusive), `points` values.
std::vector<double> LinearFrequencies(double fmin_Hz, double fmax_Hz, int points);

}  // namespace ttfit::models
