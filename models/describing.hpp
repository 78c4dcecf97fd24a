// Multiple-input describing function of the smoothed Coulomb law f(v) = tanh(v / w_s) (Gelb &
// Vander Velde, Multiple-Input Describing Functions and Nonlinear System Design, 1968), for the
// tones of one multi-tone record.
//
// The record's tones sit on a common grid: f_k = n_k / T with whole n_k, T the record's common
// period. In theta = 2 pi t / T the element's describing speed (relative speed of a friction,
// a pendulum's speed) is the trigonometric polynomial
//   v(theta) = sum_k Re(Z_k e^{i n_k theta}),
// Z_k its complex amplitude at tone k. The response of f at its own tones is the exact periodic
// average over T (no averaging over phases: the phases of the Z_k, set by the excitation phases
// of the test plan and the linear dynamics, enter as they are)
//   Phi_k = (1/pi) int_0^{2 pi} tanh(v(theta) / w_s) e^{-i n_k theta} dtheta,
// and the equivalent (complex) damping of tone k is F Phi_k / Z_k: its real part is a damping,
// its imaginary part (times -omega_k) a stiffness. Intermodulation products of the tones that
// land on a tone (f_3 = 2 f_1 + f_2, ...) are part of Phi_k; content off the tones is not.
// With one tone, Phi_1 / Z_1 = (4 / (pi |Z_1|)) g(|Z_1| / w_s), today's single-tone form.
#pragma once

#include <complex>
#include <functional>
#include <span>
#include <vector>

namespace ttfit::models {

// Phi_k for distinct positive harmonic numbers n (the same length as Z and phi), accurate to
// ~1e-7 relative to max|Phi| (tested against brute-force sums). tanh(v / w_s) is analytic in a
// strip about the real theta axis whose half-width d follows from the amplitudes, so the
// trapezoidal rule on N ~ 24 / d points (at most 2^18) converges to ~1e-10 (cost O(N): a few
// us to ~100 us
// for the amplitudes of a damper, v up to ~10 w_s). For large amplitudes, where tanh turns
// over within ~w_s / |v'| and N would grow with v, the zero crossings of v are found and their
// sign steps integrated exactly, the turn-over by the local model tanh(v'(theta - theta_c) /
// w_s) plus its curvature term (analytic transforms), and only a smooth remainder is sampled.
void TanhToneCoefficients(std::span<const int> n, std::span<const std::complex<double>> Z, double w_s,
                          std::span<std::complex<double>> phi);

// The number of uniform samples on which TanhToneCoefficients takes the trapezoidal rule for
// these amplitudes (n_max + 24 / d, at most 2^18), or 0 when it integrates the zero crossings
// instead (large amplitudes, where the rule would need more).
int TanhTrapezoidSamples(std::span<const int> n, std::span<const std::complex<double>> Z, double w_s);

// Phi_k as TanhToneCoefficients together with the coefficients of the law's slope,
//   S_m = (1/pi) int_0^{2 pi} sech^2(v(theta) / w_s) e^{-i m theta} dtheta,  m = 0 .. 2 max(n)
// (S is resized to 2 max(n) + 1; S_{-m} = conj(S_m)), from one sampling of v on a power-of-two
// grid of at least 4 max(n) + 4 points: d Phi_k / d Z_l follows from S_{n_k -+ n_l} (Newton
// solves of multi-tone balances). The grid also takes the trapezoidal rule's points for Phi
// (TanhTrapezoidSamples); where that asks for the crossing method or more than 2^16 points
// (strong slip, |v| / w_s beyond ~30), Phi comes from TanhToneCoefficients and S from the grid
// alone, which does not resolve the narrow sech^2 spikes at the zero crossings: the slope can
// then be off by O(1), and a Newton solve leans on its line search (and its caller's fallback).
void TanhToneCoefficientsAndSlopes(std::span<const int> n, std::span<const std::complex<double>> Z, double w_s,
                                   std::span<std::complex<double>> phi, std::vector<std::complex<double>>& S);

// The same by the trapezoidal rule on `samples` uniform points (reference for tests and
// benchmarks; exact only when samples * w_s >> max |v'|).
void TanhToneCoefficientsSampled(std::span<const int> n, std::span<const std::complex<double>> Z, double w_s,
                                 int samples, std::span<std::complex<double>> phi);

// A law of an element's describing angle and speed (a lash's dead zone): the torque along the
// describing coordinate at samples of the angle about the operating point (x_j, zero mean) and
// of the speed (v_j). The element chooses the mean angle the samples sit about (the lash keeps
// the mean torque its static state carries, as its single-tone describing function does).
using SampledLaw = std::function<void(std::span<const double> x, std::span<const double> v, std::span<double> tau)>;

// The number of uniform samples SampledLawCoefficients takes for harmonics up to n_max: a power
// of two of at least 2048 and 64 n_max (at most 2^18: beyond n_max = 4096 fewer points per period,
// beyond 131071 refused). The sampled laws integrate their kinks and
// steps exactly between samples (a lash: tests/models/elements/lash_test.cpp), so the rule is
// second order: ~1e-5 of the torque's scale at a tone of 680 points per period, ~5e-5 at the
// highest harmonic.
int SampledLawSamples(int n_max);

// The spectrum of a sampled law's torque over a record's common period 1/df for the describing
// speed v(theta) = sum Re(Z_c e^{i n_c theta}) (distinct positive n_c) and the angle it
// integrates to, x = sum Re(Z_c / (i 2 pi n_c df) e^{i n_c theta}): both sampled on N uniform
// points by one inverse FFT each, the law applied, and one forward FFT. spectrum[h] * 2 / N is
// the torque's phasor at harmonic h (h < N / 2; a harmonic beyond throws ComputationError). The law
// runs on this function's thread-local buffers: it must not call SampledLaw* itself.
void SampledLawSpectrum(const SampledLaw& law, std::span<const int> n, std::span<const std::complex<double>> Z, double df,
                        int N, std::vector<std::complex<double>>& spectrum);

// The torque's phasors F_c at the harmonics n_c themselves (SampledLawSamples points): the
// multiple-input describing function of the law, F_c / Z_c the equivalent complex damping.
void SampledLawCoefficients(const SampledLaw& law, std::span<const int> n, std::span<const std::complex<double>> Z,
                            double df, std::span<std::complex<double>> F);

}  // namespace ttfit::models
