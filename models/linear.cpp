#include "models/linear.hpp"

#include "models/error.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ttfit::models {

StateSpace ComputeStateSpace(const Assembly& a, const std::vector<LinearizationContext>* ctx) {
  const int n = a.nq(), ns = a.nz();
  const Eigen::VectorXd zeroqd = Eigen::VectorXd::Zero(n);
  const Assembly::Tangent tan = a.ComputeTangent(0.0, a.q0().data(), zeroqd.data(), a.z0().data(), true, ctx);
  Eigen::LLT<Eigen::MatrixXd> llt(tan.M);
  if (llt.info() != Eigen::Success) {
    throw ComputationError(fmt::format("{}: the mass matrix is not positive definite (a coordinate without inertia?)",
                                       a.network().source_file));
  }
  StateSpace ss;
  const int nx = 2 * n + ns;
  ss.A.setZero(nx, nx);
  ss.A.block(0, n, n, n).setIdentity();
  ss.A.block(n, 0, n, n) = -llt.solve(tan.K);
  ss.A.block(n, n, n, n) = -llt.solve(tan.C);
  if (ns) {
    ss.A.block(n, 2 * n, n, ns) = -llt.solve(tan.Kz);
    ss.A.block(2 * n, 0, ns, n) = tan.Zp;
    ss.A.block(2 * n, n, ns, n) = tan.Zv;
    ss.A.block(2 * n, 2 * n, ns, ns) = tan.Zz;
  }
  ss.B.setZero(nx, 1);
  ss.B.block(n, 0, n, 1) = llt.solve(a.InputVector());
  const auto& net = a.network();
  const int ny = static_cast<int>(net.sensors.size());
  ss.C.setZero(ny, nx);
  ss.D.setZero(ny, 1);
  for (int i = 0; i < ny; ++i) {
    ss.C.row(i) = a.SensorRow(i, ctx);
    ss.output_names.push_back(net.sensors[static_cast<size_t>(i)].name);
  }
  // Name the states after the independent coordinates (columns of T with a unit entry).
  std::vector<std::string> qn(static_cast<size_t>(n), "q");
  for (int j = 0; j < n; ++j) {
    for (int c = 0; c < a.num_coords(); ++c) {
      if (a.T()(c, j) == 1.0) {
        bool only = true;
        for (int k = 0; k < n; ++k) only = only && (k == j || a.T()(c, k) == 0.0);
        if (only) {
          qn[static_cast<size_t>(j)] = net.CoordName(c);
          break;
        }
      }
    }
  }
  for (int j = 0; j < n; ++j) ss.state_names.push_back(qn[static_cast<size_t>(j)] + ".phi");
  for (int j = 0; j < n; ++j) ss.state_names.push_back(qn[static_cast<size_t>(j)] + ".w");
  for (size_t e = 0; e < net.elements.size(); ++e) {
    for (const auto& s : net.elements[e]->StateNames()) ss.state_names.push_back(net.elements[e]->name() + "." + s);
  }
  return ss;
}

namespace {

// Solves (s I - H) y = b for upper Hessenberg H in O(n^2): Gaussian elimination with partial
// pivoting between adjacent rows, then back substitution.
void SolveShiftedHessenberg(const Eigen::MatrixXcd& H, std::complex<double> s, Eigen::VectorXcd& y, Eigen::MatrixXcd& W) {
  const int n = static_cast<int>(H.rows());
  W = -H;
  W.diagonal().array() += s;
  for (int k = 0; k < n - 1; ++k) {
    if (std::abs(W(k + 1, k)) > std::abs(W(k, k))) {
      W.row(k).segment(k, n - k).swap(W.row(k + 1).segment(k, n - k));
      std::swap(y[k], y[k + 1]);
    }
    if (W(k, k) == 0.0) continue;
    const std::complex<double> m = W(k + 1, k) / W(k, k);
    if (m != 0.0) {
      W.row(k + 1).segment(k + 1, n - k - 1) -= m * W.row(k).segment(k + 1, n - k - 1);
      y[k + 1] -= m * y[k];
    }
    W(k + 1, k) = 0;
  }
  for (int k = n - 1; k >= 0; --k) {
    std::complex<double> acc = y[k];
    for (int j = k + 1; j < n; ++j) acc -= W(k, j) * y[j];
    if (W(k, k) == 0.0) throw ComputationError(fmt::format("frequency response: (jw I - A) is singular at {} Hz (a frequency on an undamped pole)", s.imag() / (2 * kPi)));
    y[k] = acc / W(k, k);
  }
}

}  // namespace

Eigen::MatrixXcd ComputeFrequencyResponse(const StateSpace& ss, std::span<const double> frequency_Hz) {
  const int nx = static_cast<int>(ss.A.rows());
  const int ny = static_cast<int>(ss.C.rows());
  Eigen::MatrixXcd out(static_cast<int>(frequency_Hz.size()), ny);
  Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(ss.A);
  const Eigen::MatrixXd Q = hd.matrixQ();
  const Eigen::MatrixXcd H = Eigen::MatrixXd(hd.matrixH()).cast<std::complex<double>>();
  const Eigen::VectorXcd bt = (Q.transpose() * ss.B.col(0)).cast<std::complex<double>>();
  const Eigen::MatrixXcd Ct = (ss.C * Q).cast<std::complex<double>>();
  Eigen::VectorXcd y(nx);
  Eigen::MatrixXcd W(nx, nx);
  for (size_t i = 0; i < frequency_Hz.size(); ++i) {
    y = bt;
    SolveShiftedHessenberg(H, std::complex<double>(0.0, 2 * kPi * frequency_Hz[i]), y, W);
    out.row(static_cast<int>(i)) = (Ct * y).transpose() + ss.D.col(0).transpose().cast<std::complex<double>>();
  }
  return out;
}

Eigen::MatrixXcd ComputeFrequencyResponseDirect(const StateSpace& ss, std::span<const double> frequency_Hz) {
  const int ny = static_cast<int>(ss.C.rows());
  Eigen::MatrixXcd out(static_cast<int>(frequency_Hz.size()), ny);
  const Eigen::MatrixXcd A = ss.A.cast<std::complex<double>>();
  const Eigen::VectorXcd b = ss.B.col(0).cast<std::complex<double>>();
  const Eigen::MatrixXcd C = ss.C.cast<std::complex<double>>();
  for (size_t i = 0; i < frequency_Hz.size(); ++i) {
    Eigen::MatrixXcd M = -A;
    M.diagonal().array() += std::complex<double>(0.0, 2 * kPi * frequency_Hz[i]);
    const Eigen::VectorXcd x = M.partialPivLu().solve(b);
    out.row(static_cast<int>(i)) = (C * x).transpose() + ss.D.col(0).transpose().cast<std::complex<double>>();
  }
  return out;
}

namespace {

// In-place LU with partial pivoting for the small dense complex systems of the describing-
// function fixed point (a few unknowns, solved thousands of times per fit): the pivot is chosen
// by |re| + |im| (no hypot), and factor and solves reuse the caller's storage.
class SmallLu {
 public:
  // Factors A in place; false when A is singular.
  bool Factor(Eigen::MatrixXcd& A) {
    a_ = &A;
    const int n = static_cast<int>(A.rows());
    perm_.resize(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      int p = k;
      double best = -1;
      for (int i = k; i < n; ++i) {
        const double v = std::abs(A(i, k).real()) + std::abs(A(i, k).imag());
        if (v > best) best = v, p = i;
      }
      perm_[static_cast<size_t>(k)] = p;
      if (!(best > 0)) return false;
      if (p != k) A.row(p).swap(A.row(k));
      const std::complex<double> inv = 1.0 / A(k, k);
      for (int i = k + 1; i < n; ++i) {
        const std::complex<double> l = A(i, k) * inv;
        A(i, k) = l;
        for (int j = k + 1; j < n; ++j) A(i, j) -= l * A(k, j);
      }
    }
    return true;
  }
  // B <- A^-1 B (column by column), A as factored last.
  template <class Mat>
  void Solve(Mat& B) const {
    const Eigen::MatrixXcd& A = *a_;
    const int n = static_cast<int>(A.rows());
    for (int c = 0; c < B.cols(); ++c) {
      for (int k = 0; k < n; ++k) {
        const int p = perm_[static_cast<size_t>(k)];
        if (p != k) std::swap(B(k, c), B(p, c));
      }
      for (int i = 1; i < n; ++i) {
        for (int j = 0; j < i; ++j) B(i, c) -= A(i, j) * B(j, c);
      }
      for (int i = n - 1; i >= 0; --i) {
        for (int j = i + 1; j < n; ++j) B(i, c) -= A(i, j) * B(j, c);
        B(i, c) /= A(i, i);
      }
    }
  }

 private:
  const Eigen::MatrixXcd* a_ = nullptr;
  std::vector<int> perm_;
};

std::complex<double> Ratio(const Eigen::MatrixXcd& H, int row, int out, int in) {
  const std::complex<double> den = in >= 0 ? H(row, in) : std::complex<double>(1.0, 0.0);
  return H(row, out) / den;
}

void FillTtfrf(Ttfrf& t) {
  for (const auto& v : t.value) {
    t.magnitude.push_back(std::abs(v));
    t.phase_deg.push_back(std::arg(v) * 180.0 / kPi);
  }
}

}  // namespace

namespace {

// A TTFRF value that is not finite (a frequency on an undamped pole) is a failed computation.
void CheckFinite(const Ttfrf& t) {
  for (size_t i = 0; i < t.magnitude.size(); ++i) {
    if (!std::isfinite(t.magnitude[i]) || !std::isfinite(t.phase_deg[i])) {
      throw ComputationError(fmt::format("TTFRF at {} Hz is not finite ({}): the frequency is on an undamped pole?",
                                         t.frequency_Hz[i], t.magnitude[i]));
    }
  }
}

}  // namespace

Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz) {
  const auto& net = a.network();
  auto out = net.FindSensor(net.ttfrf_output);
  if (!out) {
    throw ModelError(fmt::format("{}: the TTFRF output sensor '{}' is not defined (define sensors: {}: {{torque_of: ...}} "
                                 "or ttfrf: {{output: ...}})", net.source_file, net.ttfrf_output, net.ttfrf_output));
  }
  if (net.excitation_node < 0) throw ModelError(fmt::format("{}: the model has no 'excitation' node", net.source_file));
  const int in = net.ttfrf_input.empty() ? -1 : net.FindSensor(net.ttfrf_input).value_or(-1);
  Ttfrf t;
  t.frequency_Hz.assign(frequency_Hz.begin(), frequency_Hz.end());
  std::vector<int> amp_dependent;
  for (size_t e = 0; e < net.elements.size(); ++e) {
    if (net.elements[e]->IsAmplitudeDependent()) amp_dependent.push_back(static_cast<int>(e));
  }
  if (amp_dependent.empty()) {
    const StateSpace ss = ComputeStateSpace(a);
    const Eigen::MatrixXcd H = ComputeFrequencyResponse(ss, frequency_Hz);
    for (int i = 0; i < H.rows(); ++i) t.value.push_back(Ratio(H, i, *out, in));
    FillTtfrf(t);
    CheckFinite(t);
    return t;
  }
  // Describing-function linearisation. At each frequency the amplitudes V_e of the
  // amplitude-dependent elements (relative speed port 0 - port 1; for one-port elements with
  // extra dofs, the speed of the first extra dof, e.g. a pendulum's psi') must reproduce
  // themselves: V = G(V), G = amplitudes of the linear response with the elements
  // linearised at V. Solved in u = log V for h(u) = log G(e^u) - u = 0: with one element by a
  // bracketed regula falsi (Illinois), which converges even where friction dominates the
  // damping and G(V) ~ V (plain or geometric-mean iteration stalls there); with several by
  // Newton with a finite-difference Jacobian and a backtracking line search. The start is the
  // amplitude produced by the elements' own starting guesses (ctx amplitude NaN).
  const int n = a.nq();
  const int m = static_cast<int>(amp_dependent.size());
  std::vector<Eigen::RowVectorXcd> rows;
  for (int e : amp_dependent) {
    const Element& el = *net.elements[static_cast<size_t>(e)];
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(n);
    if (el.num_ports() >= 2) {
      r = a.RelativeSpeedRow(e);
    } else if (el.NumExtraDofs() > 0) {
      r = a.T().row(net.LocalCoord(e, el.num_ports()));
    }
    rows.push_back(r.cast<std::complex<double>>());
  }
  constexpr double kVFloor = 1e-12;  // rad/s: below this every element is fully stuck
  const double u_floor = std::log(kVFloor);
  std::vector<LinearizationContext> ctx(net.elements.size());
  // The frequency-independent part of the linearisation (all elements but the amplitude-
  // dependent ones, and the node inertias) is assembled once; the sensor rows once too, unless
  // a sensor reads an amplitude-dependent element (then per evaluation, via the full path).
  const int nz = a.nz();
  std::vector<char> amp_mask(net.elements.size(), 0), fixed_mask(net.elements.size(), 1);
  for (int e : amp_dependent) amp_mask[static_cast<size_t>(e)] = 1, fixed_mask[static_cast<size_t>(e)] = 0;
  const Eigen::VectorXd zero_qd = Eigen::VectorXd::Zero(n);
  const Assembly::Tangent fixed =
      a.ComputeTangent(0.0, a.q0().data(), zero_qd.data(), a.z0().data(), true, nullptr, &fixed_mask, true);
  const Eigen::VectorXcd bq = a.InputVector().cast<std::complex<double>>();
  for (int k : {*out, in}) {
    if (k < 0) continue;
    for (int e : net.sensors[static_cast<size_t>(k)].elements) {
      if (amp_mask[static_cast<size_t>(e)]) {
        throw ModelError(fmt::format("{}: sensor '{}' reads the amplitude-dependent element '{}': the linear TTFRF "
                                     "cannot linearise a sensor on it; measure the torque of a spring instead",
                                     net.source_file, net.sensors[static_cast<size_t>(k)].name,
                                     net.elements[static_cast<size_t>(e)]->name()));
      }
    }
  }
  std::vector<Eigen::RowVectorXd> out_rows = {a.SensorRow(*out)};
  if (in >= 0) out_rows.push_back(a.SensorRow(in));
  // Low-rank form (every amplitude-dependent element without internal states, the usual
  // case): the elements enter the dynamic stiffness as D = D0 + U L(V) U^T, with U (nq x s) the
  // rows of T of their local coordinates and L block-diagonal (K + jw C - w^2 M of each element,
  // s = sum of their local sizes). With D0 factored once per frequency, the push-through
  // identity gives the local motions U^T q = (I + G L)^-1 U^T x0 (G = U^T D0^-1 U,
  // x0 = D0^-1 b) and the sensor y = s x0 - (s D0^-1 U) L U^T q, so a fixed-point step costs one
  // s x s solve plus the elements' describing functions, not an nq x nq factorisation.
  bool low_rank = true;
  for (int e : amp_dependent) low_rank = low_rank && net.elements[static_cast<size_t>(e)]->NumStates() == 0;
  std::vector<int> local_offset;
  std::vector<ElementState> local_state(static_cast<size_t>(m));
  int s_dim = 0;
  Eigen::MatrixXcd U;
  if (low_rank) {
    for (int e : amp_dependent) {
      local_offset.push_back(s_dim);
      s_dim += net.elements[static_cast<size_t>(e)]->num_local();
    }
    U = Eigen::MatrixXcd::Zero(n, s_dim);
    for (int i = 0; i < m; ++i) {
      const int e = amp_dependent[static_cast<size_t>(i)];
      for (int l = 0; l < net.elements[static_cast<size_t>(e)]->num_local(); ++l) {
        const int c = net.LocalCoord(e, l);
        if (c != kGround) U.col(local_offset[static_cast<size_t>(i)] + l) = a.T().row(c).transpose().cast<std::complex<double>>();
      }
      a.Gather(e, 0.0, a.q0().data(), zero_qd.data(), a.z0().data(), local_state[static_cast<size_t>(i)]);
    }
  }
  ElementTangent et;
  // work space of the low-rank form, reused at every frequency
  Eigen::MatrixXcd D0(n, n), Zq, XY(n, 1 + s_dim), G(s_dim, s_dim), L(s_dim, s_dim), L_ref(s_dim, s_dim),
      IGL(s_dim, s_dim);
  Eigen::MatrixXcd sXY(static_cast<int>(out_rows.size()), 1 + s_dim);
  Eigen::RowVectorXcd sr(n);
  Eigen::VectorXcd wx(s_dim), wl(s_dim), Lw(s_dim);
  SmallLu lu, small_lu;
  Eigen::VectorXd u_warm;  // log amplitudes of the last converged tone
  for (double f : frequency_Hz) {
    const double w = 2 * kPi * f;
    for (auto& c : ctx) {
      c.frequency_rad_s = w;
      c.rel_speed_amplitude = std::numeric_limits<double>::quiet_NaN();
    }
    std::complex<double> value;
    const std::complex<double> jw(0.0, w);
    // Block-diagonal K + jw C - w^2 M of the amplitude-dependent elements at the amplitudes in ctx.
    auto FillLocal = [&](Eigen::MatrixXcd& out) {
      out.setZero(s_dim, s_dim);
      for (int i = 0; i < m; ++i) {
        const int e = amp_dependent[static_cast<size_t>(i)];
        const Element& el = *net.elements[static_cast<size_t>(e)];
        el.Linearize(local_state[static_cast<size_t>(i)], ctx[static_cast<size_t>(e)], et);
        const int nl = el.num_local(), o = local_offset[static_cast<size_t>(i)];
        for (int r = 0; r < nl; ++r) {
          for (int c = 0; c < nl; ++c) out(o + r, o + c) = std::complex<double>(et.K(r, c) - w * w * et.M(r, c), w * et.C(r, c));
        }
      }
    };
    // Low-rank form: the amplitude-independent part at this frequency, factored once.
    if (low_rank) {
      D0.noalias() = (-w * w) * fixed.M.cast<std::complex<double>>() + jw * fixed.C.cast<std::complex<double>>() +
                     fixed.K.cast<std::complex<double>>();
      if (nz > 0) {  // z = Zq q (the states belong to amplitude-independent elements)
        Eigen::MatrixXcd S = -fixed.Zz.cast<std::complex<double>>();
        S.diagonal().array() += jw;
        Zq = S.partialPivLu().solve(fixed.Zp.cast<std::complex<double>>() + jw * fixed.Zv.cast<std::complex<double>>());
        D0.noalias() += fixed.Kz.cast<std::complex<double>>() * Zq;
      }
      // D0 also holds the elements linearised at their starting amplitudes (L_ref), so that it
      // is regular when an element carries a coordinate of its own (a pendulum's psi); the
      // fixed point then works with L(V) - L_ref.
      FillLocal(L_ref);
      D0.noalias() += U * L_ref * U.transpose();
      if (!lu.Factor(D0)) {
        throw ComputationError(fmt::format("{}: the dynamic stiffness is singular at {:.6g} Hz", net.source_file, f));
      }
      XY.col(0) = bq * a.operating_point().amplitude_Nm;
      XY.rightCols(s_dim) = U;
      lu.Solve(XY);  // [x0, Y] = D0^-1 [b A, U]
      G.noalias() = U.transpose() * XY.rightCols(s_dim);
      wx.noalias() = U.transpose() * XY.col(0);
      for (size_t k = 0; k < out_rows.size(); ++k) {
        const auto& row = out_rows[k];
        sr = row.segment(0, n).cast<std::complex<double>>() + jw * row.segment(n, n).cast<std::complex<double>>();
        if (nz > 0) sr.noalias() += row.segment(2 * n, nz).cast<std::complex<double>>() * Zq;
        sXY.row(static_cast<int>(k)).noalias() = sr * XY;  // [s x0, s Y]
      }
    }
    auto evaluate_low_rank = [&](Eigen::VectorXd& logG) {
      FillLocal(L);
      L -= L_ref;
      IGL.noalias() = G * L;
      IGL.diagonal().array() += 1.0;
      wl = wx;
      if (!small_lu.Factor(IGL)) {
        throw ComputationError(fmt::format("{}: describing-function linearisation: singular system at {:.6g} Hz",
                                           net.source_file, f));
      }
      small_lu.Solve(wl);
      Lw.noalias() = L * wl;
      auto sensor = [&](int k) {
        return sXY(k, 0) - (sXY.row(k).tail(s_dim) * Lw)(0);
      };
      value = sensor(0) / (in >= 0 ? sensor(1) : std::complex<double>(a.operating_point().amplitude_Nm, 0.0));
      logG.resize(m);
      for (int i = 0; i < m; ++i) {
        const Element& el = *net.elements[static_cast<size_t>(amp_dependent[static_cast<size_t>(i)])];
        const int o = local_offset[static_cast<size_t>(i)];
        std::complex<double> v = 0;
        if (el.num_ports() >= 2) {
          v = jw * (wl[o] - wl[o + 1]);
        } else if (el.NumExtraDofs() > 0) {
          v = jw * wl[o + el.num_ports()];
        }
        logG[i] = std::log(std::max(std::abs(v), kVFloor));
      }
    };
    // Linear response with the amplitudes in ctx; returns log of the new amplitudes. The
    // general form (amplitude-dependent elements with states of their own) solves the whole
    // second-order system with the frequency-independent part assembled once (see `fixed`):
    //   [-w^2 M + jw C + K + Kz (jw - Zz)^-1 (Zp + jw Zv)] q = b u,   z = (jw - Zz)^-1 (Zp + jw Zv) q
    auto evaluate = [&](Eigen::VectorXd& logG) {
      if (low_rank) return evaluate_low_rank(logG);
      const Assembly::Tangent dyn = a.ComputeTangent(0.0, a.q0().data(), zero_qd.data(), a.z0().data(), true, &ctx,
                                                     &amp_mask, /*node_inertia=*/false);
      const Eigen::MatrixXd Mq = fixed.M + dyn.M, Kq = fixed.K + dyn.K, Cq = fixed.C + dyn.C;
      Eigen::MatrixXcd D = (-w * w) * Mq.cast<std::complex<double>>() + jw * Cq.cast<std::complex<double>>() +
                           Kq.cast<std::complex<double>>();
      Eigen::MatrixXcd Zq;  // z = Zq q
      if (nz > 0) {
        Eigen::MatrixXcd S = -(fixed.Zz + dyn.Zz).cast<std::complex<double>>();
        S.diagonal().array() += jw;
        Zq = S.partialPivLu().solve(((fixed.Zp + dyn.Zp).cast<std::complex<double>>() +
                                     jw * (fixed.Zv + dyn.Zv).cast<std::complex<double>>()));
        D += (fixed.Kz + dyn.Kz).cast<std::complex<double>>() * Zq;
      }
      const Eigen::VectorXcd q = D.partialPivLu().solve(bq) * a.operating_point().amplitude_Nm;
      const Eigen::VectorXcd v = jw * q;
      auto sensor = [&](int k) {
        std::complex<double> y = (out_rows[static_cast<size_t>(k)].segment(0, n).cast<std::complex<double>>() * q)(0) +
                                 (out_rows[static_cast<size_t>(k)].segment(n, n).cast<std::complex<double>>() * v)(0);
        if (nz > 0) y += (out_rows[static_cast<size_t>(k)].segment(2 * n, nz).cast<std::complex<double>>() * (Zq * q))(0);
        return y;
      };
      value = sensor(0) / (in >= 0 ? sensor(1) : std::complex<double>(a.operating_point().amplitude_Nm, 0.0));
      logG.resize(m);
      for (int i = 0; i < m; ++i) logG[i] = std::log(std::max(std::abs((rows[static_cast<size_t>(i)] * v)(0)), kVFloor));
    };
    auto set_u = [&](const Eigen::VectorXd& u) {
      for (int i = 0; i < m; ++i) ctx[static_cast<size_t>(amp_dependent[static_cast<size_t>(i)])].rel_speed_amplitude = std::exp(u[i]);
    };
    auto residual = [&](const Eigen::VectorXd& u, Eigen::VectorXd& h) {
      set_u(u);
      evaluate(h);
      h -= u;
    };
    Eigen::VectorXd u, h;
    if (u_warm.size() == m) {
      u = u_warm;  // the previous tone's amplitudes (tones are usually close together)
    } else {
      evaluate(u);  // amplitudes from the starting guesses
    }
    bool converged = false;
    constexpr double kTol = 1e-10;  // |log V_new - log V| (relative amplitude change)
    if (m == 1) {
      Eigen::VectorXd uu(1), hh(1);
      auto H = [&](double x) {
        uu[0] = x;
        residual(uu, hh);
        return hh[0];
      };
      double x0 = u[0], h0 = H(x0), root = x0;
      if (std::abs(h0) <= kTol) {
        converged = true;
      } else {
        // Bracket: step in the direction of h until the sign changes. Near the root
        // h ~ -(1 - s)(x - x*) with s = dlogG/dlogV in [0, 1), so the root lies at least |h0|
        // away: the first step is 2 |h0|, then the step doubles, at most e^1 in V per step.
        double x1 = x0, h1 = h0;
        const double dir = h0 > 0 ? 1.0 : -1.0;
        double step = std::clamp(2.0 * std::abs(h0), 1e-9, 1.0);
        for (int k = 0; k < 120 && h1 * h0 > 0; ++k) {
          x0 = x1;
          h0 = h1;
          x1 = x0 + dir * step;
          step = std::min(1.0, 2.0 * step);
          if (x1 <= u_floor) {
            x1 = u_floor;
            h1 = H(x1);
            break;
          }
          h1 = H(x1);
        }
        if (h1 * h0 > 0 && x1 == u_floor) {
          converged = true;  // stuck: the amplitude stays below the floor
          root = x1;
        } else if (h1 * h0 <= 0) {
          // Illinois regula falsi on [x0, x1].
          double xa = x0, ha = h0, xb = x1, hb = h1;
          for (int it = 0; it < 200; ++it) {
            const double xc = (xa * hb - xb * ha) / (hb - ha);
            const double hc = H(xc);
            if (std::abs(hc) <= kTol || std::abs(xb - xa) <= 1e-13) {
              converged = true;
              root = xc;
              break;
            }
            if (hc * hb < 0) {
              xa = xb;
              ha = hb;
            } else {
              ha *= 0.5;
            }
            xb = xc;
            hb = hc;
          }
        }
      }
      if (converged) u_warm = Eigen::VectorXd::Constant(1, root);
    } else {
      u = u.cwiseMax(u_floor);
      residual(u, h);
      for (int it = 0; it < 60 && !converged; ++it) {
        if (h.cwiseAbs().maxCoeff() <= kTol) {
          converged = true;
          break;
        }
        Eigen::MatrixXd J(m, m);
        for (int j = 0; j < m; ++j) {
          Eigen::VectorXd up = u, hp;
          up[j] += 1e-6;
          residual(up, hp);
          J.col(j) = (hp - h) / 1e-6;
        }
        const Eigen::VectorXd du = J.colPivHouseholderQr().solve(-h);
        double lambda = 1.0;
        Eigen::VectorXd un, hn;
        for (int k = 0; k < 30; ++k) {
          un = (u + lambda * du).cwiseMax(u_floor);
          residual(un, hn);
          if (hn.norm() < (1.0 - 1e-4 * lambda) * h.norm()) break;
          lambda *= 0.5;
        }
        u = un;
        h = hn;
      }
      if (!converged && h.cwiseAbs().maxCoeff() <= kTol) converged = true;
      if (converged) u_warm = u;
    }
    if (!converged) {
      throw ComputationError(fmt::format("{}: describing-function linearisation did not converge at {:.6g} Hz",
                                         net.source_file, f));
    }
    t.value.push_back(value);
  }
  FillTtfrf(t);
  CheckFinite(t);
  return t;
}

std::vector<Mode> ComputeModes(const StateSpace& ss) {
  for (int c = 0; c < ss.A.cols(); ++c) {
    for (int r = 0; r < ss.A.rows(); ++r) {
      if (!std::isfinite(ss.A(r, c))) {
        throw ComputationError(fmt::format("modes: the linearised state matrix A({}, {}) is {}", r, c, ss.A(r, c)));
      }
    }
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(ss.A, true);
  if (es.info() != Eigen::Success) throw ComputationError("modes: the eigenvalue computation failed");
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  double scale = 0;
  for (int i = 0; i < lam.size(); ++i) scale = std::max(scale, std::abs(lam[i]));
  const int n = static_cast<int>((ss.A.rows() - 0) / 2);
  std::vector<Mode> modes;
  // A rigid-body motion is a (defective) double zero eigenvalue, angle and speed, which
  // rounding splits into two tiny ones: count near-zero eigenvalues and report one rigid mode
  // per pair (a lone zero, e.g. the absolute angle under a speed controller, is one too).
  int zeros = 0;
  for (int i = 0; i < lam.size(); ++i) zeros += std::abs(lam[i]) <= 1e-6 * std::max(1.0, scale);
  int rigid_reported = 0;
  for (int i = 0; i < lam.size(); ++i) {
    const auto l = lam[i];
    if (std::abs(l) <= 1e-6 * std::max(1.0, scale)) {
      if (rigid_reported >= (zeros + 1) / 2) continue;
      ++rigid_reported;
    } else if (l.imag() < 0) {
      continue;  // report each complex pair once
    }
    Mode m;
    m.eigenvalue = l;
    const double mag = std::abs(l);
    m.fn_Hz = mag / (2 * kPi);
    if (mag <= 1e-6 * std::max(1.0, scale)) {  // a defective double zero splits by ~sqrt(eps)
      m.kind = "rigid";
      m.fn_Hz = 0;
      m.zeta = 0;
    } else if (l.imag() <= 1e-12 * mag) {
      m.kind = "real";
      m.zeta = -l.real() / mag >= 0 ? 1.0 : -1.0;
    } else {
      m.kind = "oscillatory";
      m.zeta = -l.real() / mag;
    }
    int best = 0;
    for (int j = 0; j < std::min<int>(n, static_cast<int>(ss.state_names.size())); ++j) {
      if (std::abs(V(j, i)) > std::abs(V(best, i))) best = j;
    }
    if (!ss.state_names.empty()) {
      std::string d = ss.state_names[static_cast<size_t>(best)];
      if (d.size() > 4 && d.substr(d.size() - 4) == ".phi") d.resize(d.size() - 4);
      m.dominant = d;
    }
    modes.push_back(m);
  }
  std::sort(modes.begin(), modes.end(), [](const Mode& a, const Mode& b) { return a.fn_Hz < b.fn_Hz; });
  return modes;
}

std::vector<double> LinearFrequencies(double fmin_Hz, double fmax_Hz, int points) {
  if (points < 1) throw std::invalid_argument("points must be >= 1");
  if (!(fmax_Hz >= fmin_Hz)) throw std::invalid_argument("fmax must be >= fmin");
  std::vector<double> f(static_cast<size_t>(points));
  for (int i = 0; i < points; ++i) f[static_cast<size_t>(i)] = points == 1 ? fmin_Hz : fmin_Hz + (fmax_Hz - fmin_Hz) * i / (points - 1);
  return f;
}

}  // namespace ttfit::models
