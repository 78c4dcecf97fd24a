// Multi-sine excitation (dissertation eq. 5.1): T(t) = T_m + sum_i A_i sin(2 pi f_i t + phi_i),
// and portable seeded random numbers (identical on every platform and standard library, unlike
// std::uniform_real_distribution / std::normal_distribution) for phases and synthetic noise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace ttfit::signal {

struct SineTone {
  double frequency_Hz = 0;
  double amplitude = 0;     // peak amplitude, signal unit
  double phase_deg = 0;     // phi in sin(2 pi f t + phi)
};

struct MultiSine {
  double mean = 0;
  std::vector<SineTone> tones;

  double Evaluate(double t_s) const;
  // n samples x[k] = Evaluate(t0_s + k/fs_Hz). Throws std::invalid_argument for fs <= 0.
  std::vector<double> Sample(double fs_Hz, std::size_t n, double t0_s = 0.0) const;
};

// Note on phases: a sine with phase phi on a bin gives a linear spectrum of angle phi - 90 deg
// when the block starts at t = 0.

// Uniform double in [0, 1) from the top 53 bits of one 64-bit draw.
double UniformFromBits(std::uint64_t bits);
double Uniform01(std::mt19937_64& rng);
// Standard normal variate (Box-Muller on two Uniform01 draws; one value per call, the second
// of each pair is discarded to keep the stream simple and reproducible).
double StandardNormal(std::mt19937_64& rng);
// n independent N(0, sigma^2) samples from seed.
std::vector<double> GaussianNoise(std::size_t n, double sigma, std::uint64_t seed);
// SplitMix64 mixing, to derive independent seeds (e.g. per point) from one seed.
std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream);

}  // namespace ttfit::signal
