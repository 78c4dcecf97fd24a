// Closed-form FRFs and the dissertation's tone grid for the modal tests.
#pragma once

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

namespace ttfit::modal::testing {

using cd = std::complex<double>;

// Tone vector of the chapter 3 test scripts (appendix A.3):
// freqs = [1:7, (40:60)/5, 13:27, (140:160)/5, 33:40, 42:2:100]
// i.e. 0.2 Hz steps at 8-12 Hz (damper mode) and 28-32 Hz, 1 Hz or 2 Hz elsewhere.
inline std::vector<double> DissertationTones() {
  std::vector<double> f;
  for (int i = 1; i <= 7; ++i) f.push_back(i);
  for (int i = 40; i <= 60; ++i) f.push_back(i / 5.0);
  for (int i = 13; i <= 27; ++i) f.push_back(i);
  for (int i = 140; i <= 160; ++i) f.push_back(i / 5.0);
  for (int i = 33; i <= 40; ++i) f.push_back(i);
  for (int i = 42; i <= 100; i += 2) f.push_back(i);
  return f;
}

inline std::vector<double> Tones(double lo, double hi, double step) {
  std::vector<double> f;
  for (int i = 0; lo + i * step <= hi + 1e-9; ++i) f.push_back(lo + i * step);
  return f;
}

// H = wn^2 / (wn^2 - w^2 + 2 j zeta wn w)
inline cd Sdof(double f, double fn, double zeta) {
  const double r = f / fn;
  return 1.0 / cd(1 - r * r, 2 * zeta * r);
}
// base-excitation transmissibility (1 + 2 j zeta r) / (1 - r^2 + 2 j zeta r)
inline cd Transmissibility(double f, double fn, double zeta) {
  const double r = f / fn;
  return cd(1, 2 * zeta * r) / cd(1 - r * r, 2 * zeta * r);
}

template <class H>
std::vector<double> Mag(const std::vector<double>& f, H h) {
  std::vector<double> m;
  for (double x : f) m.push_back(std::abs(h(x)));
  return m;
}
template <class H>
std::vector<double> PhaseDeg(const std::vector<double>& f, H h) {
  std::vector<double> p;
  for (double x : f) p.push_back(std::arg(h(x)) * 180.0 / std::numbers::pi);
  return p;
}

// Half-power zeta of the continuous |H| (no sampling), by golden-section and bisection on
// the closed form: the reference that isolates sampling/interpolation error.
template <class H>
double ContinuousHalfPowerZeta(H h, double f_lo, double f_hi, double* f_peak = nullptr) {
  const int n = 200000;
  double best = 0, fb = f_lo;
  for (int i = 0; i <= n; ++i) {
    const double f = f_lo + (f_hi - f_lo) * i / n;
    if (std::abs(h(f)) > best) { best = std::abs(h(f)); fb = f; }
  }
  double a = fb - (f_hi - f_lo) / n, b = fb + (f_hi - f_lo) / n;
  for (int i = 0; i < 200; ++i) {
    const double c = a + (b - a) * 0.381966, d = a + (b - a) * 0.618034;
    if (std::abs(h(c)) > std::abs(h(d)))
      b = d;
    else
      a = c;
  }
  fb = 0.5 * (a + b);
  if (f_peak) *f_peak = fb;
  const double level = std::abs(h(fb)) / std::sqrt(2.0);
  auto bis = [&](double lo, double hi) {  // |h(lo)| and |h(hi)| on opposite sides of level
    const bool lo_above = std::abs(h(lo)) > level;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      ((std::abs(h(mid)) > level) == lo_above ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double f1 = bis(f_lo, fb), f2 = bis(fb, f_hi);
  return (f2 - f1) / (2 * fb);
}

// Closed form of the half-power zeta of the SDOF displacement |H| (the bias of the method):
// peak at r_p = sqrt(1 - 2 z^2), half-power at r^2 = 1 - 2 z^2 -+ 2 z sqrt(1 - z^2).
inline double SdofHalfPowerZeta(double z) {
  const double rp = std::sqrt(1 - 2 * z * z);
  const double r1 = std::sqrt(1 - 2 * z * z - 2 * z * std::sqrt(1 - z * z));
  const double r2 = std::sqrt(1 - 2 * z * z + 2 * z * std::sqrt(1 - z * z));
  return (r2 - r1) / (2 * rp);
}

}  // namespace ttfit::modal::testing
