// Statistics at a fit's optimum: residuals, AIC/BIC, rms dB errors, modal rows, covariance
// from the SVD of the Jacobian (internal/statistics.hpp).
#include "estimation/calibration/internal/statistics.hpp"

#include "common/parallel_for.hpp"
#include "estimation/calibration/internal/jacobian.hpp"

#include <Eigen/SVD>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

namespace ttfit::calibration::internal {

void ComputeStatistics(const Problem& p, const std::vector<double>& u, FitResult& fr) {
  const auto& sc = p.config().solver;
  const int k = p.num_parameters();
  const int n_all = p.num_residuals();
  std::vector<double> r(static_cast<size_t>(n_all)), J(static_cast<size_t>(n_all) * k);
  // the standard errors' Jacobian (ChooseJacobian)
  const JacobianChoice jc = ChooseJacobian(p.config(), JacobianUse::kStatistics);
  ParallelFdCost cost(p, sc.threads, jc.central, jc.linear_model);
  // The model TTFRF of every point at the optimum, once (in time mode a whole virtual test per
  // point), for the residuals, the rms errors and the modal rows.
  const int np = static_cast<int>(p.points().size());
  std::vector<std::optional<models::Ttfrf>> tt(static_cast<size_t>(np));
  std::vector<models::MultiToneState> states(static_cast<size_t>(np));  // the Jacobian's columns start from them
  // a point that fails is recorded and left out; the others still run
  ParallelFor(static_cast<size_t>(np), sc.threads, [&](size_t pi) {
    try {
      tt[pi] = p.ModelTtfrf(fr.full_params_si, static_cast<int>(pi), false, nullptr, &states[pi]);
    } catch (const std::exception& e) {
      p.RecordFailure(static_cast<int>(pi), fr.full_params_si, e.what());
    }
  });
  bool ok = true;
  for (int pi = 0; pi < np; ++pi) {
    ok = ok && tt[static_cast<size_t>(pi)] && p.PointResidualsFrom(*tt[static_cast<size_t>(pi)], pi, r.data());
  }
  if (ok) p.RegularizationResiduals(u.data(), r.data());
  ok = ok && cost.Jacobian(u.data(), r.data(), J.data(), &states);
  fr.n = p.num_data_residuals();
  fr.k = k;
  for (int i = 0; i < fr.n; ++i) fr.rss += r[static_cast<size_t>(i)] * r[static_cast<size_t>(i)];
  const double msr = std::max(fr.rss / std::max(fr.n, 1), 1e-300);
  fr.aic = fr.n * std::log(msr) + 2.0 * k;
  fr.bic = fr.n * std::log(msr) + k * std::log(static_cast<double>(std::max(fr.n, 1)));
  // ---- rms dB error and modal rows
  double sum_all = 0;
  size_t cnt_all = 0;
  for (int pi = 0; pi < static_cast<int>(p.points().size()); ++pi) {
    const auto& pt = p.points()[static_cast<size_t>(pi)];
    ModalRow row;
    row.id = pt.id;
    row.speed_rpm = pt.speed_rpm;
    row.fn_test_Hz = pt.fn_test_Hz;
    row.zeta_test = pt.zeta_test;
    if (tt[static_cast<size_t>(pi)]) {
      const models::Ttfrf& t = *tt[static_cast<size_t>(pi)];
      double s = 0;
      for (size_t i = 0; i < t.magnitude.size(); ++i) {
        const double e = 20 * std::log10(t.magnitude[i]) - pt.measured_db[i];
        s += e * e;
      }
      sum_all += s;
      cnt_all += t.magnitude.size();
      fr.rms_error_db_per_point.push_back(std::sqrt(s / static_cast<double>(t.magnitude.size())));
      const PointModal m = p.ModalOf(pt, t.magnitude);
      row.fn_model_Hz = m.fn_Hz;
      row.zeta_model = m.zeta;
    } else {
      fr.rms_error_db_per_point.push_back(std::numeric_limits<double>::quiet_NaN());
    }
    if (row.fn_test_Hz && row.fn_model_Hz) row.fn_error_pct = 100 * (*row.fn_model_Hz / *row.fn_test_Hz - 1);
    if (row.zeta_test && row.zeta_model) row.zeta_error_pct = 100 * (*row.zeta_model / *row.zeta_test - 1);
    const auto& tg = p.config().targets;
    row.fn_pass = row.fn_error_pct && std::abs(*row.fn_error_pct) <= tg.fn_pct;
    row.zeta_pass = row.zeta_error_pct && std::abs(*row.zeta_error_pct) <= tg.zeta_pct;
    fr.modal.push_back(row);
  }
  fr.rms_error_db = cnt_all ? std::sqrt(sum_all / static_cast<double>(cnt_all)) : 0;
  fr.model_ttfrf = std::move(tt);  // kept for the fit's files (fit.mat)
  // ---- covariance from the SVD of J (scaled coordinates), rank deficiency kept explicit
  fr.std_error_si.assign(static_cast<size_t>(k), std::numeric_limits<double>::quiet_NaN());
  fr.correlation = Eigen::MatrixXd::Identity(k, k);
  const auto& ps = p.parameters();
  const auto lo = p.LowerScaled(), hi = p.UpperScaled();
  for (int j = 0; j < k; ++j) {
    const double span = hi[static_cast<size_t>(j)] - lo[static_cast<size_t>(j)];
    if (u[static_cast<size_t>(j)] - lo[static_cast<size_t>(j)] < 1e-6 * span) {
      fr.warnings.push_back(fmt::format("{} is at its lower bound", ps[static_cast<size_t>(j)].name));
    } else if (hi[static_cast<size_t>(j)] - u[static_cast<size_t>(j)] < 1e-6 * span) {
      fr.warnings.push_back(fmt::format("{} is at its upper bound", ps[static_cast<size_t>(j)].name));
    }
  }
  if (ok) {
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Jm(J.data(), n_all, k);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jm, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    const Eigen::MatrixXd V = svd.matrixV();
    for (int i = 0; i < sv.size(); ++i) fr.singular_values.push_back(sv[i]);
    const double smax = sv.size() ? sv[0] : 0;
    const double s2 = n_all > k ? 2 * fr.cost / (n_all - k) : 0.0;
    Eigen::MatrixXd Cu = Eigen::MatrixXd::Zero(k, k);
    std::vector<char> unidentified(static_cast<size_t>(k), 0);
    for (int i = 0; i < sv.size(); ++i) {
      const double rel = smax > 0 ? sv[i] / smax : 0;
      if (rel > 1e-10) {
        Cu += V.col(i) * V.col(i).transpose() * (s2 / (sv[i] * sv[i]));
      } else {
        for (int j = 0; j < k; ++j) {
          if (std::abs(V(j, i)) > 0.1) unidentified[static_cast<size_t>(j)] = 1;
        }
      }
      if (rel < 1e-3 || i == sv.size() - 1) {
        std::string dir;
        for (int j = 0; j < k; ++j) {
          if (std::abs(V(j, i)) > 0.2) dir += fmt::format(" {:+.2f} {}", V(j, i), ps[static_cast<size_t>(j)].name);
        }
        if (rel < 1e-3) {
          fr.warnings.push_back(fmt::format("weakly identified direction (singular value {:.2e} of the largest):{}", rel, dir));
        }
      }
    }
    for (int j = 0; j < k; ++j) {
      const double d = p.DsiDu(j, u[static_cast<size_t>(j)]);
      if (!unidentified[static_cast<size_t>(j)]) fr.std_error_si[static_cast<size_t>(j)] = std::sqrt(std::max(Cu(j, j), 0.0)) * d;
    }
    for (int a = 0; a < k; ++a) {
      for (int c = 0; c < k; ++c) {
        const double den = std::sqrt(Cu(a, a) * Cu(c, c));
        fr.correlation(a, c) = a == c ? 1.0 : (den > 0 ? Cu(a, c) / den : 0.0);
      }
    }
    for (int a = 0; a < k; ++a) {
      for (int c = a + 1; c < k; ++c) {
        if (std::abs(fr.correlation(a, c)) > 0.95) {
          fr.warnings.push_back(fmt::format("{} and {} are correlated (r = {:+.3f})", ps[static_cast<size_t>(a)].name,
                                            ps[static_cast<size_t>(c)].name, fr.correlation(a, c)));
        }
      }
    }
  } else {
    fr.warnings.push_back("the Jacobian could not be evaluated at the optimum; no uncertainty");
  }
  if (const auto f = p.first_failure(); f && !ok) {
    fr.warnings.push_back("the statistics at the optimum could not be evaluated: " + f->ToString());
  }
}

}  // namespace ttfit::calibration::internal
