#include "models/describing.hpp"

#include "models/error.hpp"
#include "models/units.hpp"

#include <fmt/core.h>

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace ttfit::models {

namespace {

using cd = std::complex<double>;

constexpr double kSat = 18.0;      // |x| beyond which tanh(x) = sign(x) to 4.6e-16
constexpr double kShallow = 6.0;   // slope |x'| (per rad of theta) below which a crossing's
                                   // local model would not fit in half a period: sample instead
constexpr int kMaxSamples = 1 << 18;

// e^{i n theta_j}, theta_j = 2 pi j / N, exactly (the angle reduced in integers).
cd Rotor(int n, std::int64_t j, int N) {
  const std::int64_t r = (static_cast<std::int64_t>(n) * j) % N;
  return std::polar(1.0, 2.0 * kPi * static_cast<double>(r) / N);
}

// Q(y) = 1/y - 1/sinh(y) (y > 0): (i pi / s) Q(pi h / (2 s)) is the transform
// int (tanh(s tau) - sign(tau)) e^{-i h tau} dtau.
double Q(double y) {
  if (y < 1e-3) return y / 6.0 - 7.0 * y * y * y / 360.0;
  if (y > 700.0) return 1.0 / y;
  return 1.0 / y - 1.0 / std::sinh(y);
}

// Second derivative of y / sinh(y): -(pi^2 / (2 s^3)) P(pi h / (2 s)) is the transform
// int sech^2(s tau) tau^2 e^{-i h tau} dtau.
double P(double y) {
  if (y < 0.05) {
    const double y2 = y * y;
    return -1.0 / 3.0 + 7.0 * y2 / 30.0 - 31.0 * y2 * y2 / 504.0;
  }
  if (y > 350.0) return 0.0;
  const double sh = std::sinh(y), ch = std::cosh(y);
  return (y * sh * sh - 2.0 * sh * ch + 2.0 * y) / (sh * sh * sh);
}

// tanh without cancellation near 0 and exactly +-1 beyond kSat.
inline double FastTanh(double x) {
  const double a = std::abs(x);
  if (a >= kSat) return x > 0 ? 1.0 : -1.0;
  double t;
  if (a < 0.05) {
    const double em1 = std::expm1(-2.0 * a);
    t = -em1 / (2.0 + em1);
  } else {
    const double e = std::exp(-2.0 * a);
    t = (1.0 - e) / (1.0 + e);
  }
  return x < 0 ? -t : t;
}

// From this many tones on, the trapezoidal sum is done by FFT (the speed by one inverse
// transform, the torque's harmonics by one forward transform) instead of per tone.
constexpr size_t kFftTones = 6;

// The trapezoidal sum on the next power of two >= max(samples, 2 max(n) + 2) points by FFT.
void SampledByFft(std::span<const int> n, std::span<const cd> Z, double w_s, int samples, std::span<cd> phi) {
  int n_max = 0;
  for (int k : n) n_max = std::max(n_max, k);
  int N = 64;
  while (N < samples || N < 2 * n_max + 2) N *= 2;
  thread_local Eigen::FFT<double> fft;
  thread_local std::vector<cd> bins, spectrum;
  thread_local std::vector<double> x;
  bins.assign(static_cast<size_t>(N), cd(0.0));
  for (size_t c = 0; c < n.size(); ++c) {  // v_j = sum Re(Z e^{i n theta_j}) = sum (Z e^{..} + conj) / 2
    bins[static_cast<size_t>(n[c])] += 0.5 * Z[c] / w_s;
    bins[static_cast<size_t>(N - n[c])] += 0.5 * std::conj(Z[c]) / w_s;
  }
  fft.SetFlag(Eigen::FFT<double>::Unscaled);
  fft.inv(spectrum, bins);
  x.resize(static_cast<size_t>(N));
  for (int j = 0; j < N; ++j) x[static_cast<size_t>(j)] = FastTanh(spectrum[static_cast<size_t>(j)].real());
  fft.fwd(spectrum, x);
  for (size_t c = 0; c < n.size(); ++c) phi[c] = spectrum[static_cast<size_t>(n[c])] * (2.0 / N);
}

struct Work {
  std::vector<double> x, xp, g;
  std::vector<cd> u;  // rotors, K per grid point
};

Work& ThreadWork() {
  thread_local Work w;
  return w;
}

void Check(std::span<const int> n, std::span<const cd> Z, double w_s, std::span<cd> phi) {
  if (n.size() != Z.size() || n.size() != phi.size() || n.empty()) {
    throw std::invalid_argument("TanhToneCoefficients: n, Z and phi must have the same, non-zero length");
  }
  if (!(w_s > 0) || !std::isfinite(w_s)) throw std::invalid_argument("TanhToneCoefficients: w_s must be > 0");
  for (const cd& z : Z) {
    if (!std::isfinite(z.real()) || !std::isfinite(z.imag())) {
      throw ComputationError("multi-tone describing function: a speed amplitude is not finite (the linear solve diverged?)");
    }
  }
  for (int k : n) {
    if (k <= 0) throw std::invalid_argument("TanhToneCoefficients: harmonic numbers must be > 0");
  }
}

}  // namespace

namespace {

// The trapezoidal sum for K tones (K a compile-time constant where it can be, so the tone loops
// unroll); real arithmetic throughout (std::complex products check for inf/nan).
template <int KC>
void SampledSum(std::span<const int> n, std::span<const cd> Z, double w_s, int samples, std::span<cd> phi) {
  const int K = KC > 0 ? KC : static_cast<int>(n.size());
  constexpr int kCap = KC > 0 ? KC : 1;
  std::array<double, kCap> zr_a, zi_a, ur_a, ui_a, rr_a, ri_a, pr_a, pi_a;
  std::vector<double> buf(KC > 0 ? 0 : 8 * static_cast<size_t>(K));
  double* zr = KC > 0 ? zr_a.data() : buf.data();
  double* zi = KC > 0 ? zi_a.data() : zr + K;
  double* ur = KC > 0 ? ur_a.data() : zi + K;
  double* ui = KC > 0 ? ui_a.data() : ur + K;
  double* rr = KC > 0 ? rr_a.data() : ui + K;
  double* ri = KC > 0 ? ri_a.data() : rr + K;
  double* pr = KC > 0 ? pr_a.data() : ri + K;
  double* pi = KC > 0 ? pi_a.data() : pr + K;
  for (int k = 0; k < K; ++k) {
    zr[k] = Z[static_cast<size_t>(k)].real() / w_s;
    zi[k] = Z[static_cast<size_t>(k)].imag() / w_s;
    const cd r = Rotor(n[static_cast<size_t>(k)], 1, samples);
    rr[k] = r.real();
    ri[k] = r.imag();
    pr[k] = pi[k] = 0.0;
  }
  for (int j0 = 0; j0 < samples; j0 += 256) {
    for (int k = 0; k < K; ++k) {  // exact rotors every 256 samples: no drift
      const cd u = Rotor(n[static_cast<size_t>(k)], j0, samples);
      ur[k] = u.real();
      ui[k] = u.imag();
    }
    const int j1 = std::min(samples, j0 + 256);
    for (int j = j0; j < j1; ++j) {
      double x = 0;
      for (int k = 0; k < K; ++k) x += zr[k] * ur[k] - zi[k] * ui[k];
      const double t = FastTanh(x);
      for (int k = 0; k < K; ++k) {
        pr[k] += t * ur[k];
        pi[k] -= t * ui[k];
        const double a = ur[k] * rr[k] - ui[k] * ri[k];
        ui[k] = ur[k] * ri[k] + ui[k] * rr[k];
        ur[k] = a;
      }
    }
  }
  for (int k = 0; k < K; ++k) phi[static_cast<size_t>(k)] = cd(pr[k], pi[k]) * (2.0 / samples);
}

}  // namespace

void TanhToneCoefficientsSampled(std::span<const int> n, std::span<const cd> Z, double w_s, int samples,
                                 std::span<cd> phi) {
  Check(n, Z, w_s, phi);
  if (samples < 1) throw std::invalid_argument("TanhToneCoefficientsSampled: samples must be >= 1");
  switch (n.size()) {
    case 1: return SampledSum<1>(n, Z, w_s, samples, phi);
    case 2: return SampledSum<2>(n, Z, w_s, samples, phi);
    case 3: return SampledSum<3>(n, Z, w_s, samples, phi);
    case 4: return SampledSum<4>(n, Z, w_s, samples, phi);
    default: return SampledSum<0>(n, Z, w_s, samples, phi);
  }
}

namespace {

struct Spread {  // of x(theta) = v / w_s: the highest harmonic, bounds on |x'| and on |x|
  int n_max = 0;
  double S = 0, A = 0;
};

Spread SpreadOf(std::span<const int> n, std::span<const cd> Z, double w_s) {
  Spread s;
  for (size_t k = 0; k < n.size(); ++k) {
    s.n_max = std::max(s.n_max, n[k]);
    s.S += n[k] * std::abs(Z[k]) / w_s;
    s.A += std::abs(Z[k]) / w_s;
  }
  return s;
}

// The crossing method's grid: 16 points per period of the highest tone, and enough to resolve
// the curvature of x where it grazes zero (width ~ 1.4 / (n_eff sqrt(A))) by ~10 points:
// N ~ 30 S / sqrt(A).
double CrossingGrid(const Spread& s) {
  return std::max<double>(std::max(64, 16 * s.n_max), std::ceil(40.0 * s.S / std::sqrt(s.A)));
}

}  // namespace

int TanhTrapezoidSamples(std::span<const int> n, std::span<const cd> Z, double w_s) {
  const Spread sp = SpreadOf(n, Z, w_s);
  if (sp.S == 0) return 64;
  // tanh(x(theta)) is analytic in a strip about the real axis: its nearest singularity (x =
  // +-i pi/2) lies at distance ~ asinh(pi / (2 A)) / n_eff, A = sum |x_k| and n_eff = S / A
  // (exact for one tone; pi / (2 S) for large A, where x is near linear over the turn-over).
  // The trapezoidal rule on N points then errs by ~exp(-N d): N = 24 / d gives ~4e-11.
  const double strip = std::asinh(kPi / (2.0 * sp.A)) * sp.A / sp.S;
  const double need = std::ceil(24.0 / strip);
  const double cross = CrossingGrid(sp);
  if (!(need <= 3.0 * cross || need <= 2.0 * std::max(64, 16 * sp.n_max))) return 0;
  // n_max + need: the aliases of tone n_k (harmonics N - n_k, ...) are then ~exp(-24) small
  return static_cast<int>(std::min<double>(std::max(64.0, sp.n_max + need), kMaxSamples));
}

void TanhToneCoefficients(std::span<const int> n, std::span<const cd> Z, double w_s, std::span<cd> phi) {
  Check(n, Z, w_s, phi);
  const size_t K = n.size();
  std::fill(phi.begin(), phi.end(), cd(0.0));
  double S = 0;
  for (size_t k = 0; k < K; ++k) S += n[k] * std::abs(Z[k]);
  if (S == 0) return;
  if (const int samples = TanhTrapezoidSamples(n, Z, w_s); samples > 0) {
    if (K >= kFftTones) return SampledByFft(n, Z, w_s, samples, phi);
    return TanhToneCoefficientsSampled(n, Z, w_s, samples, phi);
  }
  auto sampled = [&] { TanhToneCoefficientsSampled(n, Z, w_s, kMaxSamples, phi); };

  Work& w = ThreadWork();
  const int N = static_cast<int>(std::min<double>(CrossingGrid(SpreadOf(n, Z, w_s)), kMaxSamples));
  const double d = 2.0 * kPi / N;
  w.x.resize(static_cast<size_t>(N));
  w.xp.resize(static_cast<size_t>(N));
  w.g.resize(static_cast<size_t>(N));
  w.u.resize(static_cast<size_t>(N) * K);
  std::vector<cd> zs(K), izs(K), r(K), cur(K);
  for (size_t k = 0; k < K; ++k) {
    zs[k] = Z[k] / w_s;
    izs[k] = cd(0.0, n[k]) * zs[k];
    r[k] = Rotor(n[k], 1, N);
  }
  for (int j = 0; j < N; ++j) {
    if (j % 256 == 0) {
      for (size_t k = 0; k < K; ++k) cur[k] = Rotor(n[k], j, N);
    }
    double x = 0, xp = 0;
    cd* uj = &w.u[static_cast<size_t>(j) * K];
    for (size_t k = 0; k < K; ++k) {
      uj[k] = cur[k];
      x += (zs[k] * cur[k]).real();
      xp += (izs[k] * cur[k]).real();
      cur[k] *= r[k];
    }
    w.x[static_cast<size_t>(j)] = x;
    w.xp[static_cast<size_t>(j)] = xp;
    w.g[static_cast<size_t>(j)] = std::abs(x) < kSat ? std::tanh(x) - (x > 0 ? 1.0 : -1.0) : 0.0;
  }
  // x at theta_j + delta (exact): e_k = u_kj e^{i n_k delta}.
  auto eval = [&](int j, double delta, double* x, double* xp, double* xpp, cd* e) {
    const cd* uj = &w.u[static_cast<size_t>(j) * K];
    double a = 0, b = 0, c = 0;
    for (size_t k = 0; k < K; ++k) {
      e[k] = uj[k] * std::polar(1.0, n[k] * delta);
      const cd z = zs[k] * e[k];
      a += z.real();
      b += (izs[k] * e[k]).real();
      c -= static_cast<double>(n[k]) * n[k] * z.real();
    }
    *x = a;
    if (xp) *xp = b;
    if (xpp) *xpp = c;
  };
  // Root of x (or of x' when `derivative`) in [lo, hi] of grid cell j, bracketed Newton.
  std::vector<cd> e(K);
  auto root = [&](int j, double lo, double hi, bool derivative) {
    double flo, fhi, dummy;
    auto f = [&](double t, double* df) {
      double x, xp, xpp;
      eval(j, t, &x, &xp, &xpp, e.data());
      if (derivative) {
        *df = xpp;
        return xp;
      }
      *df = xp;
      return x;
    };
    flo = f(lo, &dummy);
    fhi = f(hi, &dummy);
    if (flo == 0) return lo;
    if (fhi == 0) return hi;
    double t = lo - flo * (hi - lo) / (fhi - flo);
    for (int it = 0; it < 60; ++it) {
      double df;
      const double ft = f(t, &df);
      if (ft == 0) break;
      if ((ft > 0) == (flo > 0)) {
        lo = t, flo = ft;
      } else {
        hi = t;
      }
      double tn = t - ft / df;
      if (!(tn > lo && tn < hi)) tn = 0.5 * (lo + hi);
      const bool done = std::abs(tn - t) <= 1e-15 * (1.0 + std::abs(t)) || hi - lo <= 1e-16;
      t = tn;
      if (done) break;
    }
    return t;
  };
  struct Crossing {
    int j;
    double delta, slope, curvature, sign;  // |x'|, x''/2 and the sign of x' at the crossing
  };
  std::vector<Crossing> crossings;
  bool shallow = false;
  auto add = [&](int j, double delta) {
    double x, xp, xpp;
    eval(j, delta, &x, &xp, &xpp, e.data());
    const double s = std::abs(xp);
    if (s < kShallow) shallow = true;
    const double sig = xp > 0 ? 1.0 : -1.0;
    const double c2 = 0.5 * xpp;
    for (size_t k = 0; k < K; ++k) {
      const cd ce = std::conj(e[k]);
      const double h = n[k], y = kPi * h / (2.0 * s);
      phi[k] += cd(0.0, -2.0 * sig / (kPi * h)) * ce;         // the step of sign(x)
      phi[k] += cd(0.0, sig / s * Q(y)) * ce;                  // tanh(s tau) - sign(tau)
      phi[k] += (-kPi / (2.0 * s * s * s)) * c2 * P(y) * ce;   // sech^2(s tau) c2 tau^2
    }
    crossings.push_back({j, delta, s, c2, sig});
  };
  for (int j = 0; j < N && !shallow; ++j) {
    const int j1 = (j + 1) % N;
    const double a = w.x[static_cast<size_t>(j)], b = w.x[static_cast<size_t>(j1)];
    const bool pa = a > 0, pb = b > 0;
    if (pa != pb) {
      add(j, root(j, 0.0, d, false));
      continue;
    }
    // A dip through zero and back inside the cell: x' changes sign towards zero.
    const double ga = w.xp[static_cast<size_t>(j)], gb = w.xp[static_cast<size_t>(j1)];
    const bool turns = pa ? (ga < 0 && gb > 0) : (ga > 0 && gb < 0);
    if (!turns) continue;
    const double tm = root(j, 0.0, d, true);
    double xm;
    eval(j, tm, &xm, nullptr, nullptr, e.data());
    if ((xm > 0) == pa) continue;
    add(j, root(j, 0.0, tm, false));
    add(j, root(j, tm, d, false));
  }
  if (shallow) return sampled();
  // The local models, subtracted from the sampled remainder over their support |s tau| < kSat.
  for (const Crossing& c : crossings) {
    const double sg = c.sign;
    const int reach = static_cast<int>(std::ceil(kSat / (c.slope * d))) + 1;
    for (int m = -reach; m <= reach + 1; ++m) {
      const double tau = m * d - c.delta;
      const double st = c.slope * tau;
      if (std::abs(st) >= kSat) continue;
      const int jj = ((c.j + m) % N + N) % N;
      const double step = tau > 0 ? 1.0 : (tau < 0 ? -1.0 : -sg);
      const double ch = std::cosh(st);
      w.g[static_cast<size_t>(jj)] -= sg * (std::tanh(st) - step) + c.curvature * tau * tau / (ch * ch);
    }
  }
  for (int j = 0; j < N; ++j) {
    const double gj = w.g[static_cast<size_t>(j)];
    if (gj == 0) continue;
    const cd* uj = &w.u[static_cast<size_t>(j) * K];
    for (size_t k = 0; k < K; ++k) phi[k] += (2.0 / N) * gj * std::conj(uj[k]);
  }
}

void TanhToneCoefficientsAndSlopes(std::span<const int> n, std::span<const cd> Z, double w_s, std::span<cd> phi,
                                   std::vector<cd>& S) {
  Check(n, Z, w_s, phi);
  int n_max = 0;
  for (int k : n) n_max = std::max(n_max, k);
  const int trapezoid = TanhTrapezoidSamples(n, Z, w_s);
  const bool sampled = trapezoid > 0 && trapezoid <= (1 << 16);
  int N = 64;
  while (N < 4 * n_max + 4 || (sampled && N < trapezoid)) N *= 2;
  if (!sampled) TanhToneCoefficients(n, Z, w_s, phi);
  thread_local Eigen::FFT<double> fft;  // real transforms on half spectra, unscaled
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  fft.SetFlag(Eigen::FFT<double>::Unscaled);
  thread_local std::vector<cd> half, spectrum;
  thread_local std::vector<double> x;
  half.assign(static_cast<size_t>(N / 2 + 1), cd(0.0));
  for (size_t c = 0; c < n.size(); ++c) half[static_cast<size_t>(n[c])] += 0.5 * Z[c] / w_s;
  x.resize(static_cast<size_t>(N));
  spectrum.resize(half.size());
  fft.inv(x.data(), half.data(), N);  // x_j = v(theta_j) / w_s
  for (double& v : x) v = FastTanh(v);
  if (sampled) {
    fft.fwd(spectrum.data(), x.data(), N);
    for (size_t c = 0; c < n.size(); ++c) phi[c] = spectrum[static_cast<size_t>(n[c])] * (2.0 / N);
  }
  for (double& v : x) v = 1.0 - v * v;  // sech^2
  fft.fwd(spectrum.data(), x.data(), N);
  S.resize(static_cast<size_t>(2 * n_max + 1));
  for (int m = 0; m <= 2 * n_max; ++m) S[static_cast<size_t>(m)] = spectrum[static_cast<size_t>(m)] * (2.0 / N);
}

int SampledLawSamples(int n_max) {
  int N = 2048;
  while (N < 64 * n_max && N < (1 << 18)) N *= 2;
  return N;
}

void SampledLawSpectrum(const SampledLaw& law, std::span<const int> n, std::span<const cd> Z, double df, int N,
                        std::vector<cd>& spectrum) {
  if (n.size() != Z.size() || !(df > 0) || N < 4) {
    throw std::invalid_argument("SampledLawSpectrum: the harmonics, speeds and grid do not fit");
  }
  for (int k : n) {
    if (k <= 0 || 2 * k >= N) {
      throw ComputationError(fmt::format("sampled describing function: harmonic {} is beyond the {} samples of the "
                                         "record's period (at most 2^18: a record's grid of more than 4096 lines)", k, N));
    }
  }
  thread_local Eigen::FFT<double> fft;  // real transforms on half spectra, unscaled
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  fft.SetFlag(Eigen::FFT<double>::Unscaled);
  thread_local std::vector<cd> half;
  thread_local std::vector<double> x, v, tau;
  const size_t H = static_cast<size_t>(N / 2 + 1);
  x.resize(static_cast<size_t>(N));
  v.resize(static_cast<size_t>(N));
  tau.assign(static_cast<size_t>(N), 0.0);
  half.assign(H, cd(0.0));
  for (size_t c = 0; c < n.size(); ++c) half[static_cast<size_t>(n[c])] += 0.5 * Z[c];
  fft.inv(v.data(), half.data(), N);  // v_j = sum Re(Z e^{i n theta_j}) = sum (Z e^{..} + conj) / 2
  half.assign(H, cd(0.0));
  const double w0 = 2.0 * kPi * df;
  for (size_t c = 0; c < n.size(); ++c) half[static_cast<size_t>(n[c])] += 0.5 * Z[c] / cd(0.0, w0 * n[c]);
  fft.inv(x.data(), half.data(), N);
  law(x, v, tau);
  spectrum.resize(H);
  fft.fwd(spectrum.data(), tau.data(), N);
}

void SampledLawCoefficients(const SampledLaw& law, std::span<const int> n, std::span<const cd> Z, double df,
                            std::span<cd> F) {
  int n_max = 0;
  for (int k : n) n_max = std::max(n_max, k);
  const int N = SampledLawSamples(n_max);
  thread_local std::vector<cd> spectrum;
  SampledLawSpectrum(law, n, Z, df, N, spectrum);
  for (size_t c = 0; c < n.size(); ++c) F[c] = spectrum[static_cast<size_t>(n[c])] * (2.0 / N);
}

}  // namespace ttfit::models
