// Local rational 2nd-order fit around a resonance peak (see modal.hpp for the model).
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "estimation/modal/input.hpp"
#include "estimation/modal/modal.hpp"

namespace ttfit::modal {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;
using ResidualFn = std::function<VectorXd(const VectorXd&)>;

struct LmResult {
  VectorXd p;
  MatrixXd J;
  VectorXd e;
  int iterations = 0;
  bool converged = false;
};

MatrixXd NumericalJacobian(const ResidualFn& f, const VectorXd& p, const VectorXd& e0) {
  MatrixXd J(e0.size(), p.size());
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    const double h = 1e-6 * std::max(std::abs(p[j]), 1e-3);
    VectorXd pp = p, pm = p;
    pp[j] += h;
    pm[j] -= h;
    J.col(j) = (f(pp) - f(pm)) / (2 * h);
  }
  return J;
}

// Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update.
LmResult LevenbergMarquardt(const ResidualFn& f, VectorXd p, int max_iterations) {
  LmResult r;
  VectorXd e = f(p);
  double cost = e.squaredNorm();
  double lambda = 1e-3, nu = 2;
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    const MatrixXd J = NumericalJacobian(f, p, e);
    const MatrixXd A = J.transpose() * J;
    const VectorXd g = J.transpose() * e;
    if (g.lpNorm<Eigen::Infinity>() < 1e-15 * (1 + cost)) {
      r.converged = true;
      break;
    }
    bool stepped = false;
    for (int inner = 0; inner < 30; ++inner) {
      MatrixXd Ad = A;
      for (Eigen::Index j = 0; j < A.rows(); ++j) Ad(j, j) += lambda * std::max(A(j, j), 1e-12);
      const VectorXd dp = Ad.ldlt().solve(-g);
      const VectorXd pn = p + dp;
      const VectorXd en = f(pn);
      const double cn = en.allFinite() ? en.squaredNorm() : std::numeric_limits<double>::infinity();
      if (cn < cost) {
        const double rel_step = dp.norm() / (p.norm() + 1e-12);
        const double rel_cost = (cost - cn) / (cost + 1e-300);
        p = pn;
        e = en;
        cost = cn;
        lambda = std::max(lambda / 3, 1e-12);
        nu = 2;
        stepped = true;
        if (rel_step < 1e-12 || rel_cost < 1e-14) r.converged = true;
        break;
      }
      lambda *= nu;
      nu *= 2;
    }
    if (!stepped) {  // no descent possible: at a minimum to working precision
      r.converged = true;
      break;
    }
    if (r.converged) break;
  }
  r.p = p;
  r.e = e;
  r.J = NumericalJacobian(f, p, e);
  return r;
}

struct Window {
  std::size_t first = 0, last = 0;
};

// |H(r)|^2 denominators etc.
inline cd Den(double r, double zeta) { return cd(1 - r * r, 2 * zeta * r); }

}  // namespace

RationalFitResult ComputeRationalFit(const FrfView& frf, const RationalFitOptions& options) {
  constexpr std::string_view ctx = "ComputeRationalFit";
  const auto tones = detail::PrepareTones(ctx, frf, options.min_coherence, 3);
  const bool use_phase = options.use_phase && tones.has_phase();
  const std::size_t n_params = use_phase ? 6 : 5;
  const std::size_t need = std::max<std::size_t>(options.min_points, use_phase ? 4 : n_params + 1);
  if (!(options.window_zetas > 0))
    throw std::invalid_argument(
        fmt::format("{}: window_zetas = {} must be positive", ctx, options.window_zetas));

  if (options.band) {
    detail::CheckBand(ctx, *options.band, tones, use_phase ? 4 : n_params + 1);
  }
  // Start and window from the half-power estimate.
  HalfPowerOptions hp_opt;
  hp_opt.band = options.band;
  hp_opt.min_coherence = options.min_coherence;
  const HalfPowerResult hp = ComputeHalfPower(frf, hp_opt);
  if (hp.status == ModalStatus::ExtremumAtBandEdge)
    throw std::runtime_error(fmt::format("{}: no start for the fit: {}", ctx, hp.message));
  double zeta0 = 0.05;
  if (hp.zeta) {
    zeta0 = *hp.zeta;
  } else if (hp.f2_Hz) {
    zeta0 = (*hp.f2_Hz - hp.fn_Hz) / hp.fn_Hz;
  } else if (hp.f1_Hz) {
    zeta0 = (hp.fn_Hz - *hp.f1_Hz) / hp.fn_Hz;
  }
  const double fn0 = hp.fn_Hz;

  Window w;
  if (options.band) {
    std::tie(w.first, w.last) = detail::TonesInBand(*options.band, tones);
    const std::size_t count = w.last >= w.first ? w.last - w.first + 1 : 0;
    const std::size_t need_band = use_phase ? 4 : n_params + 1;
    if (count < need_band)
      throw std::invalid_argument(fmt::format(
          "{}: band [{}, {}] Hz holds {} tones, need at least {}", ctx, options.band->lo_Hz,
          options.band->hi_Hz, count, need_band));
  } else {
    const double lo = fn0 * (1 - options.window_zetas * zeta0);
    const double hi = fn0 * (1 + options.window_zetas * zeta0);
    // nearest tone to fn0, then grow
    std::size_t k = 0;
    for (std::size_t i = 0; i < tones.size(); ++i)
      if (std::abs(tones.f[i] - fn0) < std::abs(tones.f[k] - fn0)) k = i;
    w.first = w.last = k;
    while (w.first > 0 && tones.f[w.first - 1] >= lo) --w.first;
    while (w.last + 1 < tones.size() && tones.f[w.last + 1] <= hi) ++w.last;
    while (w.last - w.first + 1 < need && (w.first > 0 || w.last + 1 < tones.size())) {
      const bool can_lo = w.first > 0, can_hi = w.last + 1 < tones.size();
      if (can_lo && (!can_hi || fn0 - tones.f[w.first - 1] <= tones.f[w.last + 1] - fn0))
        --w.first;
      else
        ++w.last;
    }
    const std::size_t min_needed = use_phase ? 4 : n_params + 1;
    if (w.last - w.first + 1 < min_needed)
      throw std::invalid_argument(
          fmt::format("{}: {} tones, need at least {}", ctx, tones.size(), min_needed));
  }
  const std::size_t m = w.last - w.first + 1;
  std::vector<double> f(tones.f.begin() + w.first, tones.f.begin() + w.last + 1);
  std::vector<double> mag(tones.mag.begin() + w.first, tones.mag.begin() + w.last + 1);
  std::vector<double> wt(m, 1.0);
  if (tones.has_coherence()) {
    // var(|H|)/|H|^2 ~ (1 - g^2)/(2 g^2 n_avg): weight by g/sqrt(1 - g^2), capped
    for (std::size_t i = 0; i < m; ++i) {
      const double g2 = tones.coherence[w.first + i];
      wt[i] = std::min(std::sqrt(g2 / std::max(1 - g2, 1e-6)), 1e3);
      if (!(wt[i] > 0)) wt[i] = 1e-3;
    }
  }

  RationalFitResult res;
  res.used_phase = use_phase;
  res.n_points = m;
  res.window = {f.front(), f.back()};
  LmResult lm;
  if (use_phase) {
    std::vector<cd> H(m);
    for (std::size_t i = 0; i < m; ++i)
      H[i] = std::polar(mag[i], tones.phase_deg[w.first + i] * std::numbers::pi / 180.0);
    // sign convention: a stable pole makes the phase fall through the peak; if it rises the
    // data use the other convention, so fit conj(H)
    {
      std::size_t k = 0;
      for (std::size_t i = 0; i < m; ++i)
        if (mag[i] > mag[k]) k = i;
      const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < m ? k + 1 : k;
      const double dphi = std::arg(H[b] / H[a]);
      if (dphi > 0) {
        res.phase_conjugated = true;
        for (auto& h : H) h = std::conj(h);
      }
    }
    // Levy: H (s^2 + a1 s + a0) = b0 + b1 s,  s = j f/fn0, unknowns a1, a0, b0, b1 (complex)
    MatrixXd A(2 * m, 6);
    VectorXd rhs(2 * m);
    for (std::size_t i = 0; i < m; ++i) {
      const cd s(0, f[i] / fn0);
      const cd hs = H[i] * s, hss = H[i] * s * s;
      const cd c_a1 = hs, c_a0 = H[i];
      // a1*hs + a0*H - b0 - b1*s = -H s^2
      const cd cols[6] = {c_a1, c_a0, cd(-1, 0), cd(0, -1), -s, -s * cd(0, 1)};
      for (int j = 0; j < 6; ++j) {
        A(2 * i, j) = wt[i] * cols[j].real() / mag[i];
        A(2 * i + 1, j) = wt[i] * cols[j].imag() / mag[i];
      }
      rhs(2 * i) = -wt[i] * hss.real() / mag[i];
      rhs(2 * i + 1) = -wt[i] * hss.imag() / mag[i];
    }
    const VectorXd x = A.colPivHouseholderQr().solve(rhs);
    double fn_s = fn0, zeta_s = zeta0;
    cd c0, c1;
    if (x.allFinite() && x[1] > 0 && x[0] > 0) {
      fn_s = fn0 * std::sqrt(x[1]);
      zeta_s = x[0] / (2 * std::sqrt(x[1]));
      const cd b0(x[2], x[3]), b1(x[4], x[5]);
      c0 = b0 / x[1];
      c1 = b1 * std::sqrt(x[1]) / x[1];
    } else {
      // fall back: numerator from the half-power start by linear least squares
      MatrixXd B(2 * m, 4);
      VectorXd y(2 * m);
      for (std::size_t i = 0; i < m; ++i) {
        const double r = f[i] / fn_s;
        const cd d = Den(r, zeta_s);
        const cd g0 = 1.0 / d, g1 = cd(0, r) / d;
        const cd cols[4] = {g0, g0 * cd(0, 1), g1, g1 * cd(0, 1)};
        for (int j = 0; j < 4; ++j) {
          B(2 * i, j) = cols[j].real() / mag[i];
          B(2 * i + 1, j) = cols[j].imag() / mag[i];
        }
        y(2 * i) = H[i].real() / mag[i];
        y(2 * i + 1) = H[i].imag() / mag[i];
      }
      const VectorXd c = B.colPivHouseholderQr().solve(y);
      c0 = cd(c[0], c[1]);
      c1 = cd(c[2], c[3]);
    }
    VectorXd p0(6);
    p0 << fn_s, zeta_s, c0.real(), c0.imag(), c1.real(), c1.imag();
    const ResidualFn resid = [&](const VectorXd& p) {
      VectorXd e(2 * m);
      for (std::size_t i = 0; i < m; ++i) {
        const double r = f[i] / p[0];
        const cd model = (cd(p[2], p[3]) + cd(p[4], p[5]) * cd(0, r)) / Den(r, p[1]);
        const cd d = (model - H[i]) / mag[i] * wt[i];
        e(2 * i) = d.real();
        e(2 * i + 1) = d.imag();
      }
      return e;
    };
    lm = LevenbergMarquardt(resid, p0, options.max_iterations);
  } else {
    // q from |H|^2 D = q0 + q1 r + q2 r^2 at the start
    MatrixXd B(m, 3);
    VectorXd y(m);
    for (std::size_t i = 0; i < m; ++i) {
      const double r = f[i] / fn0;
      const double D = std::norm(Den(r, zeta0));
      B(i, 0) = 1 / D;
      B(i, 1) = r / D;
      B(i, 2) = r * r / D;
      for (int j = 0; j < 3; ++j) B(i, j) /= mag[i] * mag[i];
      y(i) = 1.0;
    }
    const VectorXd q = B.colPivHouseholderQr().solve(y);
    VectorXd p0(5);
    p0 << fn0, zeta0, q[0], q[1], q[2];
    const ResidualFn resid = [&](const VectorXd& p) {
      VectorXd e(m);
      for (std::size_t i = 0; i < m; ++i) {
        const double r = f[i] / p[0];
        const double N = p[2] + p[3] * r + p[4] * r * r;
        const double D = std::norm(Den(r, p[1]));
        e(i) = N > 0 ? wt[i] * (0.5 * std::log(N / D) - std::log(mag[i]))
                     : std::numeric_limits<double>::infinity();
      }
      return e;
    };
    lm = LevenbergMarquardt(resid, p0, options.max_iterations);
  }
  res.iterations = lm.iterations;
  res.converged = lm.converged;
  res.fn_Hz = lm.p[0];
  res.zeta = std::abs(lm.p[1]);
  const double n_res = static_cast<double>(lm.e.size());
  res.rms_residual = std::sqrt(lm.e.squaredNorm() / n_res);
  const double dof = n_res - static_cast<double>(lm.p.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  res.fn_std_error_Hz = res.zeta_std_error = nan;
  if (dof > 0) {
    const MatrixXd JtJ = lm.J.transpose() * lm.J;
    Eigen::FullPivLU<MatrixXd> lu(JtJ);
    if (lu.isInvertible() && lu.rcond() > 1e-14) {
      const MatrixXd cov = lu.inverse() * (lm.e.squaredNorm() / dof);
      res.fn_std_error_Hz = std::sqrt(std::max(cov(0, 0), 0.0));
      res.zeta_std_error = std::sqrt(std::max(cov(1, 1), 0.0));
    } else {
      res.message = fmt::format("{}: J^T J is singular at the optimum; no standard errors", ctx);
    }
  }
  if (!res.converged)
    res.message = fmt::format("{}: not converged after {} iterations", ctx, res.iterations);
  else if (!(res.fn_Hz > 0) || !std::isfinite(res.zeta)) {
    res.converged = false;
    res.message = fmt::format("{}: the fit left the physical range (fn = {} Hz, zeta = {})", ctx,
                              res.fn_Hz, res.zeta);
  }
  return res;
}

}  // namespace ttfit::modal
