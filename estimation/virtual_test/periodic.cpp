#include "estimation/virtual_test/periodic.hpp"

#include "estimation/virtual_test/virtual_test.hpp"

#include "models/assembly.hpp"
#include "models/error.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/FFT>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <deque>
#include <limits>
#include <numeric>

namespace ttfit::estimation {

std::optional<RecordPeriod> CommonPeriod(std::span<const double> tones_Hz, double df_Hz, std::string* why) {
  const auto fail = [why](std::string s) -> std::optional<RecordPeriod> {
    if (why) *why = std::move(s);
    return std::nullopt;
  };
  if (!(df_Hz > 0)) return fail("no df");
  long g = 0;
  for (const double f : tones_Hz) {
    const double kd = f / df_Hz;
    const long k = std::lround(kd);
    if (k <= 0 || std::abs(kd - static_cast<double>(k)) > 1e-9 * std::max(1.0, kd)) {
      return fail(fmt::format("tone {:g} Hz is not a whole multiple of df = {:g} Hz", f, df_Hz));
    }
    g = std::gcd(g, k);
  }
  if (g == 0) return fail("the record has no tones");
  RecordPeriod p;
  p.period_s = 1.0 / (static_cast<double>(g) * df_Hz);
  return p;
}

std::vector<double> SamplePeriodic(const std::vector<double>& values, double period_s, double fs_Hz, std::size_t n,
                                   std::size_t block_samples) {
  const std::size_t m = values.size();
  std::vector<double> out(n);
  if (m == 0) return out;
  const double per_sample = period_s * fs_Hz;
  if (std::abs(per_sample - static_cast<double>(m)) <= 1e-9 * per_sample) {
    for (std::size_t k = 0; k < n; ++k) out[k] = values[k % m];
    return out;
  }
  // Fourier coefficients a_h = (1/m) sum_j y_j exp(-2 pi i h j / m), h < m / 2 (the Nyquist
  // term of an even grid is dropped: its phase is not defined between grid points).
  // One transform object per thread: it keeps its plans (twiddles) per size, which cost more
  // than the transforms themselves when rebuilt for every record (the block's 1/df size).
  // Real signals: half spectra (bins 0 .. size/2) both ways.
  thread_local Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<std::complex<double>> c;
  fft.fwd(c, values);
  const std::size_t h_max = (m - 1) / 2;
  const double g_real = block_samples > 0 ? static_cast<double>(block_samples) / per_sample : 0.0;
  const std::size_t g = static_cast<std::size_t>(std::llround(g_real));
  if (g >= 1 && std::abs(g_real - static_cast<double>(g)) <= 1e-9 * g_real && h_max * g < (block_samples + 1) / 2) {
    // The signal also repeats over the block of block_samples samples (g periods): there its
    // spectrum holds bin h g = a_h, and one inverse FFT gives the block's samples exactly.
    std::vector<std::complex<double>> spec(block_samples / 2 + 1);
    std::vector<double> block(block_samples);
    const double scale = static_cast<double>(block_samples) / static_cast<double>(m);
    spec[0] = c[0] * scale;
    for (std::size_t h = 1; h <= h_max; ++h) spec[h * g] = c[h] * scale;
    fft.inv(block.data(), spec.data(), static_cast<Eigen::Index>(block_samples));
    for (std::size_t k = 0; k < n; ++k) out[k] = block[k % block_samples];
    return out;
  }
  // No whole block: the series evaluated at each sample time (harmonics under 1e-11 of the
  // largest coefficient dropped).
  double c_max = 0;
  for (std::size_t h = 0; h <= h_max; ++h) c_max = std::max(c_max, std::abs(c[h]));
  std::vector<std::size_t> kept;
  for (std::size_t h = 1; h <= h_max; ++h) {
    if (std::abs(c[h]) > 1e-11 * c_max) kept.push_back(h);
  }
  const double mean = c[0].real() / static_cast<double>(m);
  std::fill(out.begin(), out.end(), mean);
  constexpr double kTwoPi = 6.283185307179586476925;
  constexpr std::size_t kExact = 256;  // the rotation is recomputed exactly every kExact samples
  for (const std::size_t h : kept) {
    const std::complex<double> a = 2.0 * c[h] / static_cast<double>(m);
    const double step = kTwoPi * static_cast<double>(h) / per_sample;  // phase advance per sample
    const std::complex<double> rot = std::polar(1.0, step);
    std::complex<double> z;
    for (std::size_t k = 0; k < n; ++k) {
      if (k % kExact == 0) {
        const double cycles = static_cast<double>(h) * static_cast<double>(k) / per_sample;
        z = std::polar(1.0, kTwoPi * (cycles - std::floor(cycles)));
      }
      out[k] += (a * z).real();
      z *= rot;
    }
  }
  return out;
}

Eigen::VectorXd ErrorWeights(const Eigen::VectorXd& x, const std::vector<double>& atol, double rtol) {
  const Eigen::Map<const Eigen::VectorXd> at(atol.data(), static_cast<Eigen::Index>(atol.size()));
  return (rtol * x.array().abs() + at.array()).inverse().matrix();
}

double PeriodicityDefect(const Eigen::VectorXd& x, const Eigen::VectorXd& x_next, const Eigen::VectorXd& w,
                         const Eigen::MatrixXd& neutral, Eigen::VectorXd* f_out) {
  Eigen::VectorXd f = x_next - x;
  if (neutral.cols() > 0 && neutral.rows() == f.size()) {
    const Eigen::MatrixXd wn = w.asDiagonal() * neutral;
    const Eigen::VectorXd c = wn.colPivHouseholderQr().solve(w.cwiseProduct(f));
    f -= neutral * c;
  }
  const double d = (w.array() * f.array().abs()).maxCoeff();
  if (f_out) *f_out = std::move(f);
  return d;
}

PeriodicResult FindPeriodicState(RecordSimulator& sim, const std::function<double(double)>& u,
                                 const RecordPeriod& period, double fs_Hz, const std::vector<std::string>& signals,
                                 std::vector<double> x_start, const std::vector<double>& atol, double rtol,
                                 const Eigen::MatrixXd& neutral, const PeriodicOptions& options) {
  using Eigen::VectorXd;
  const Eigen::Index n = static_cast<Eigen::Index>(x_start.size());
  if (static_cast<Eigen::Index>(atol.size()) != n) {
    throw std::invalid_argument(fmt::format("periodic steady state: {} tolerances for {} states", atol.size(), n));
  }
  PeriodicResult res;
  const double per_sample = period.period_s * fs_Hz;
  res.grid = static_cast<std::size_t>(std::max(1.0, std::ceil(per_sample - 1e-9 * per_sample)));
  std::vector<double> times(res.grid + 1);
  for (std::size_t j = 0; j <= res.grid; ++j) times[j] = period.period_s * static_cast<double>(j) / static_cast<double>(res.grid);

  std::vector<std::vector<double>> values;
  // An extrapolated state may be far off the orbit (a stiff fluid state): its period may cost at
  // most 100 steps per grid interval, and a failure there is a failed iterate, not an error.
  const long old_limit = sim.SetMaxSteps(static_cast<long>(std::max<std::size_t>(1000, 100 * res.grid)));
  struct RestoreLimit {
    RecordSimulator& sim;
    long limit;
    ~RestoreLimit() {
      if (limit > 0) sim.SetMaxSteps(limit);
    }
  } restore{sim, old_limit};
  std::string failure;
  const auto period_map = [&](const VectorXd& x) -> VectorXd {
    if (!x.allFinite()) {  // a mixed step of a degenerate history: a failed iterate, not an error
      ++res.periods;
      failure = "the extrapolated state is not finite";
      return VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    }
    sim.SetState(std::span<const double>(x.data(), static_cast<std::size_t>(n)), 0.0);
    models::SimulationResult r;
    try {
      r = sim.Run(times, signals, u);
    } catch (const models::ComputationError& e) {
      ++res.periods;
      failure = e.what();
      return VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    }
    res.rhs_evaluations += r.rhs_evaluations;
    ++res.periods;
    for (auto& v : r.values) v.pop_back();  // the sample at t = P starts the next period
    values = std::move(r.values);
    const std::vector<double> s = sim.State();
    return Eigen::Map<const VectorXd>(s.data(), n);
  };
  const int depth = static_cast<int>(std::min<Eigen::Index>(std::max(1, options.depth), n));
  VectorXd x = Eigen::Map<const VectorXd>(x_start.data(), n);
  VectorXd f_prev, g_prev, best_x, best_f, best_g;
  std::deque<VectorXd> dF, dG;
  double best = std::numeric_limits<double>::infinity();
  int since_best = 0, failures = 0;
  // Again from the best iterate with a plain period step and an empty history.
  const auto restart = [&] {
    dF.clear(), dG.clear();
    f_prev = best_f, g_prev = best_g;
    x = best_g;
  };
  res.reason = fmt::format("no periodic state within {} periods", options.max_periods);
  while (res.periods < options.max_periods) {
    const VectorXd g = period_map(x);
    const VectorXd w = ErrorWeights(x, atol, rtol);
    VectorXd f;
    const double defect = PeriodicityDefect(x, g, w, neutral, &f);
    if (!std::isfinite(defect)) {
      // The mixed step went somewhere the integrator cannot follow: again from the best
      // iterate with a plain period step, once; a second failure ends the search.
      if (best_x.size() != n || ++failures > 1) {
        res.reason = failure.empty() ? "the period map left the finite range"
                                     : "the period map failed at an extrapolated state: " + failure;
        break;
      }
      restart();
      continue;
    }
    if (defect < best) {
      best = defect;
      best_x = x, best_f = f, best_g = g;
      res.values = values;
      since_best = 0;
    } else if (++since_best >= 2 && best <= options.noise_tolerance && sim.LastRunAdaptive()) {
      res.converged = true;  // the integrator's noise floor
      res.reason.clear();
      break;
    } else if (since_best >= options.stall_periods && res.periods > depth + 2) {
      res.reason = fmt::format("the periodicity defect stalled at {:.3g} (tolerance {:g}) after {} periods", best,
                               options.tolerance, res.periods);
      break;
    }
    if (defect <= options.tolerance) {
      res.converged = true;
      res.reason.clear();
      break;
    }
    if (defect > 1e3 * best) {
      // The mixed step made things worse (a nonlinearity the history does not describe): start
      // the history again from the best iterate with a plain period step.
      restart();
      continue;
    }
    if (f_prev.size() == n) {
      dF.push_back(f - f_prev);
      dG.push_back(g - g_prev);
      if (static_cast<int>(dF.size()) > depth) dF.pop_front(), dG.pop_front();
    }
    f_prev = f, g_prev = g;
    if (dF.empty()) {
      x = g;
      continue;
    }
    const Eigen::Index m = static_cast<Eigen::Index>(dF.size());
    Eigen::MatrixXd A(n, m);
    for (Eigen::Index j = 0; j < m; ++j) A.col(j) = w.cwiseProduct(dF[static_cast<std::size_t>(j)]);
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(A);
    cod.setThreshold(1e-13);
    const VectorXd gamma = cod.solve(w.cwiseProduct(f));
    x = g;
    for (Eigen::Index j = 0; j < m; ++j) x -= gamma[j] * dG[static_cast<std::size_t>(j)];
  }
  res.defect = best;
  if (best_x.size() == n) res.x0.assign(best_x.data(), best_x.data() + n);
  return res;
}

Eigen::MatrixXd NeutralDirections(const models::Assembly& a) {
  const int nq = a.nq(), nz = a.nz();
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(nq);
  const models::Assembly::Tangent t = a.ComputeTangent(0.0, a.q0().data(), v.data(), a.z0().data(), false);
  Eigen::MatrixXd S(nq + nz, nq);
  S.topRows(nq) = t.K;
  if (nz > 0) S.bottomRows(nz) = t.Zp;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(S, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double tol = 1e-12 * std::max(1.0, sv.size() > 0 ? sv[0] : 0.0);
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv[i] > tol ? 1 : 0;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(2 * nq + nz, nq - rank);
  out.topRows(nq) = svd.matrixV().rightCols(nq - rank);
  return out;
}

}  // namespace ttfit::estimation
