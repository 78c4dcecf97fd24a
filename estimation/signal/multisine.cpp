// Multi-sine generator and portable random numbers.
#include "estimation/signal/multisine.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ttfit::signal {

double MultiSine::Evaluate(double t_s) const {
  double v = mean;
  for (const auto& tone : tones)
    v += tone.amplitude *
         std::sin(2.0 * std::numbers::pi * tone.frequency_Hz * t_s + tone.phase_deg * std::numbers::pi / 180.0);
  return v;
}

std::vector<double> MultiSine::Sample(double fs_Hz, std::size_t n, double t0_s) const {
  if (!(fs_Hz > 0)) throw std::invalid_argument("multi-sine: sampling rate must be > 0 Hz");
  std::vector<double> x(n, mean);
  for (const auto& tone : tones) {
    const double phi = tone.phase_deg * std::numbers::pi / 180.0;
    // Reduce f*t modulo 1 before multiplying by 2 pi, so long records lose no accuracy.
    for (std::size_t k = 0; k < n; ++k) {
      const double t = t0_s + static_cast<double>(k) / fs_Hz;
      const double cycles = tone.frequency_Hz * t;
      const double frac = cycles - std::floor(cycles);
      x[k] += tone.amplitude * std::sin(2.0 * std::numbers::pi * frac + phi);
    }
  }
  return x;
}

double UniformFromBits(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

double Uniform01(std::mt19937_64& rng) { return UniformFromBits(rng()); }

double StandardNormal(std::mt19937_64& rng) {
  double u1 = Uniform01(rng);
  const double u2 = Uniform01(rng);
  if (u1 <= 0) u1 = 0x1.0p-53;  // avoid log(0)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::vector<double> GaussianNoise(std::size_t n, double sigma, std::uint64_t seed) {
  if (!(sigma >= 0)) throw std::invalid_argument("noise standard deviation must be >= 0");
  std::mt19937_64 rng(seed);
  std::vector<double> v(n);
  for (auto& x : v) x = sigma * StandardNormal(rng);
  return v;
}

std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace ttfit::signal
