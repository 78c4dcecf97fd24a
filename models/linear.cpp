#include "models/linear.hpp"

#include "models/describing.hpp"
#include "models/error.hpp"

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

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

namespace {

// The describing-function linearisation of an assembly. At each frequency the amplitude-
// dependent elements are linearised (Element::Linearize with the amplitude or the complex gain
// in ctx) and the network solved for the TTFRF and the describing speed of each of them
// (relative speed port 0 - port 1; for one-port elements with extra dofs, the speed of the
// first extra dof, e.g. a pendulum's psi'), per unit of the excitation's phase.
class DescribingSystem {
 public:
  // The per-frequency part of the low-rank form (see Prepare).
  struct Tone {
    double f = 0, w = 0;
    Eigen::MatrixXcd G, L_ref, sXY;
    Eigen::VectorXcd wx;
  };

  DescribingSystem(const Assembly& a, int out, int in) : a_(a), net_(a.network()), out_(out), in_(in) {
    for (size_t e = 0; e < net_.elements.size(); ++e) {
      if (net_.elements[e]->IsAmplitudeDependent()) amp_.push_back(static_cast<int>(e));
    }
    n_ = a.nq();
    nz_ = a.nz();
    m_ = static_cast<int>(amp_.size());
    ctx.resize(net_.elements.size());
    for (int e : amp_) {
      const Element& el = *net_.elements[static_cast<size_t>(e)];
      Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(n_);
      if (el.num_ports() >= 2) {
        r = a.RelativeSpeedRow(e);
      } else if (el.NumExtraDofs() > 0) {
        r = a.T().row(net_.LocalCoord(e, el.num_ports()));
      }
      rows_.push_back(r.cast<std::complex<double>>());
    }
    // The frequency-independent part of the linearisation (all elements but the amplitude-
    // dependent ones, and the node inertias) is assembled once, the sensor rows once too.
    amp_mask_.assign(net_.elements.size(), 0);
    fixed_mask_.assign(net_.elements.size(), 1);
    for (int e : amp_) amp_mask_[static_cast<size_t>(e)] = 1, fixed_mask_[static_cast<size_t>(e)] = 0;
    zero_qd_ = Eigen::VectorXd::Zero(n_);
    fixed_ = a.ComputeTangent(0.0, a.q0().data(), zero_qd_.data(), a.z0().data(), true, nullptr, &fixed_mask_, true);
    bq_ = a.InputVector().cast<std::complex<double>>();
    for (int k : {out, in}) {
      if (k < 0) continue;
      for (int e : net_.sensors[static_cast<size_t>(k)].elements) {
        if (amp_mask_[static_cast<size_t>(e)]) {
          throw ModelError(fmt::format("{}: sensor '{}' reads the amplitude-dependent element '{}': the linear TTFRF "
                                       "cannot linearise a sensor on it; measure the torque of a spring instead",
                                       net_.source_file, net_.sensors[static_cast<size_t>(k)].name,
                                       net_.elements[static_cast<size_t>(e)]->name()));
        }
      }
    }
    out_rows_ = {a.SensorRow(out)};
    if (in >= 0) out_rows_.push_back(a.SensorRow(in));
    // Low-rank form (every amplitude-dependent element without internal states, the usual
    // case): the elements enter the dynamic stiffness as D = D0 + U L U^T, with U (nq x s) the
    // rows of T of their local coordinates and L block-diagonal (K + jw C - w^2 M of each
    // element, s = sum of their local sizes). With D0 factored once per frequency, the push-
    // through identity gives the local motions U^T q = (I + G L)^-1 U^T x0 (G = U^T D0^-1 U,
    // x0 = D0^-1 b) and the sensor y = s x0 - (s D0^-1 U) L U^T q, so a fixed-point step costs
    // one s x s solve plus the elements' describing functions, not an nq x nq factorisation.
    low_rank_ = true;
    for (int e : amp_) low_rank_ = low_rank_ && net_.elements[static_cast<size_t>(e)]->NumStates() == 0;
    local_state_.resize(static_cast<size_t>(m_));
    for (int i = 0; i < m_; ++i) {
      const int e = amp_[static_cast<size_t>(i)];
      a.Gather(e, 0.0, a.q0().data(), zero_qd_.data(), a.z0().data(), local_state_[static_cast<size_t>(i)]);
    }
    if (low_rank_) {
      for (int e : amp_) {
        offset_.push_back(s_);
        s_ += net_.elements[static_cast<size_t>(e)]->num_local();
      }
      U_ = Eigen::MatrixXcd::Zero(n_, s_);
      for (int i = 0; i < m_; ++i) {
        const int e = amp_[static_cast<size_t>(i)];
        for (int l = 0; l < net_.elements[static_cast<size_t>(e)]->num_local(); ++l) {
          const int c = net_.LocalCoord(e, l);
          if (c != kGround) U_.col(offset_[static_cast<size_t>(i)] + l) = a.T().row(c).transpose().cast<std::complex<double>>();
        }
      }
    }
  }

  int m() const { return m_; }
  int element(int i) const { return amp_[static_cast<size_t>(i)]; }
  double amplitude() const { return a_.operating_point().amplitude_Nm; }
  TanhLaw Law(int i) const {
    return net_.elements[static_cast<size_t>(element(i))]->DescribingLaw(local_state_[static_cast<size_t>(i)]);
  }
  const Element& Amp(int i) const { return *net_.elements[static_cast<size_t>(element(i))]; }
  const ElementState& State(int i) const { return local_state_[static_cast<size_t>(i)]; }
  const std::string& source() const { return net_.source_file; }

  // Sets every element's frequency and clears amplitudes and gains (ctx amplitude NaN: the
  // elements' own starting guesses).
  void Reset(double w) {
    for (auto& c : ctx) {
      c.frequency_rad_s = w;
      c.rel_speed_amplitude = std::numeric_limits<double>::quiet_NaN();
      c.gain = {std::numeric_limits<double>::quiet_NaN(), 0.0};
    }
  }
  void SetAmplitude(int i, double V) { ctx[static_cast<size_t>(element(i))].rel_speed_amplitude = V; }
  void SetGain(int i, std::complex<double> g) { ctx[static_cast<size_t>(element(i))].gain = g; }

  // The amplitude-independent part at frequency f, factored once (low-rank form).
  void Prepare(double f, Tone& t) {
    t.f = f;
    t.w = 2 * kPi * f;
    Reset(t.w);
    if (!low_rank_) return;
    const double w = t.w;
    const std::complex<double> jw(0.0, w);
    D0_.noalias() = (-w * w) * fixed_.M.cast<std::complex<double>>() + jw * fixed_.C.cast<std::complex<double>>() +
                    fixed_.K.cast<std::complex<double>>();
    if (nz_ > 0) {  // z = Zq q (the states belong to amplitude-independent elements)
      Eigen::MatrixXcd S = -fixed_.Zz.cast<std::complex<double>>();
      S.diagonal().array() += jw;
      Zq_ = S.partialPivLu().solve(fixed_.Zp.cast<std::complex<double>>() + jw * fixed_.Zv.cast<std::complex<double>>());
      D0_.noalias() += fixed_.Kz.cast<std::complex<double>>() * Zq_;
    }
    // D0 also holds the elements linearised at their starting amplitudes (L_ref), so that it
    // is regular when an element carries a coordinate of its own (a pendulum's psi); the
    // fixed point then works with L - L_ref.
    FillLocal(w, t.L_ref);
    D0_.noalias() += U_ * t.L_ref * U_.transpose();
    if (!lu_.Factor(D0_)) {
      throw ComputationError(fmt::format("{}: the dynamic stiffness is singular at {:.6g} Hz", net_.source_file, f));
    }
    XY_.resize(n_, 1 + s_);
    XY_.col(0) = bq_ * amplitude();
    XY_.rightCols(s_) = U_;
    lu_.Solve(XY_);  // [x0, Y] = D0^-1 [b A, U]
    t.G.noalias() = U_.transpose() * XY_.rightCols(s_);
    t.wx.noalias() = U_.transpose() * XY_.col(0);
    t.sXY.resize(static_cast<int>(out_rows_.size()), 1 + s_);
    Eigen::RowVectorXcd sr(n_);
    for (size_t k = 0; k < out_rows_.size(); ++k) {
      const auto& row = out_rows_[k];
      sr = row.segment(0, n_).cast<std::complex<double>>() + jw * row.segment(n_, n_).cast<std::complex<double>>();
      if (nz_ > 0) sr.noalias() += row.segment(2 * n_, nz_).cast<std::complex<double>>() * Zq_;
      t.sXY.row(static_cast<int>(k)).noalias() = sr * XY_;  // [s x0, s Y]
    }
  }

  // The linear response at tone t with the elements linearised as ctx says (its frequency must
  // be t.w): returns the TTFRF value and writes the describing-speed phasors z (size m) for the
  // excitation amplitude A with phase 0 (a cosine).
  std::complex<double> Respond(const Tone& t, Eigen::VectorXcd& z) {
    z.resize(m_);
    const double w = t.w;
    const std::complex<double> jw(0.0, w);
    if (low_rank_) {
      FillLocal(w, L_);
      L_ -= t.L_ref;
      IGL_.noalias() = t.G * L_;
      IGL_.diagonal().array() += 1.0;
      wl_ = t.wx;
      if (!small_lu_.Factor(IGL_)) {
        throw ComputationError(fmt::format("{}: describing-function linearisation: singular system at {:.6g} Hz",
                                           net_.source_file, t.f));
      }
      small_lu_.Solve(wl_);
      Lw_.noalias() = L_ * wl_;
      auto sensor = [&](int k) { return t.sXY(k, 0) - (t.sXY.row(k).tail(s_) * Lw_)(0); };
      for (int i = 0; i < m_; ++i) {
        const Element& el = *net_.elements[static_cast<size_t>(element(i))];
        const int o = offset_[static_cast<size_t>(i)];
        z[i] = el.num_ports() >= 2 ? jw * (wl_[o] - wl_[o + 1]) : el.NumExtraDofs() > 0 ? jw * wl_[o + el.num_ports()] : 0.0;
      }
      return sensor(0) / (in_ >= 0 ? sensor(1) : std::complex<double>(amplitude(), 0.0));
    }
    // The general form (amplitude-dependent elements with states of their own) solves the whole
    // second-order system with the frequency-independent part assembled once (see fixed_):
    //   [-w^2 M + jw C + K + Kz (jw - Zz)^-1 (Zp + jw Zv)] q = b u,   z = (jw - Zz)^-1 (Zp + jw Zv) q
    const Assembly::Tangent dyn = a_.ComputeTangent(0.0, a_.q0().data(), zero_qd_.data(), a_.z0().data(), true, &ctx,
                                                    &amp_mask_, /*node_inertia=*/false);
    const Eigen::MatrixXd Mq = fixed_.M + dyn.M, Kq = fixed_.K + dyn.K, Cq = fixed_.C + dyn.C;
    Eigen::MatrixXcd D = (-w * w) * Mq.cast<std::complex<double>>() + jw * Cq.cast<std::complex<double>>() +
                         Kq.cast<std::complex<double>>();
    Eigen::MatrixXcd Zq;  // z = Zq q
    if (nz_ > 0) {
      Eigen::MatrixXcd S = -(fixed_.Zz + dyn.Zz).cast<std::complex<double>>();
      S.diagonal().array() += jw;
      Zq = S.partialPivLu().solve(((fixed_.Zp + dyn.Zp).cast<std::complex<double>>() +
                                   jw * (fixed_.Zv + dyn.Zv).cast<std::complex<double>>()));
      D += (fixed_.Kz + dyn.Kz).cast<std::complex<double>>() * Zq;
    }
    const Eigen::VectorXcd q = D.partialPivLu().solve(bq_) * amplitude();
    const Eigen::VectorXcd v = jw * q;
    auto sensor = [&](int k) {
      const auto& row = out_rows_[static_cast<size_t>(k)];
      std::complex<double> y = (row.segment(0, n_).cast<std::complex<double>>() * q)(0) +
                               (row.segment(n_, n_).cast<std::complex<double>>() * v)(0);
      if (nz_ > 0) y += (row.segment(2 * n_, nz_).cast<std::complex<double>>() * (Zq * q))(0);
      return y;
    };
    for (int i = 0; i < m_; ++i) z[i] = (rows_[static_cast<size_t>(i)] * v)(0);
    return sensor(0) / (in_ >= 0 ? sensor(1) : std::complex<double>(amplitude(), 0.0));
  }

  // The response at tone t with every amplitude-dependent element's tanh law removed (gain 0):
  // describing speeds per unit excitation (a, amplitude A, phase 0) and per unit force along
  // each element's describing coordinate (R), and the TTFRF sensors for both (s0, sf).
  struct ForceResponse {
    Eigen::VectorXcd a;
    Eigen::MatrixXcd R;
    std::complex<double> s0[2];
    Eigen::MatrixXcd sf;
    bool in_sensor = false;
  };
  bool low_rank() const { return low_rank_; }
  void Respond(const Tone& t, ForceResponse& r) {
    Reset(t.w);
    for (int i = 0; i < m_; ++i) SetGain(i, 0.0);
    const std::complex<double> jw(0.0, t.w);
    FillLocal(t.w, L_);
    L_ -= t.L_ref;
    IGL_.noalias() = t.G * L_;
    IGL_.diagonal().array() += 1.0;
    if (!small_lu_.Factor(IGL_)) {
      throw ComputationError(fmt::format("{}: harmonic balance: singular system at {:.6g} Hz", net_.source_file, t.f));
    }
    const int ns = static_cast<int>(out_rows_.size());
    r.in_sensor = in_ >= 0;
    r.a.resize(m_);
    r.R.resize(m_, m_);
    r.sf.resize(ns, m_);
    // columns: the excitation, then a unit describing force of each element
    Eigen::MatrixXcd W = Eigen::MatrixXcd::Zero(s_, m_), lm(s_, 1 + m_);
    for (int j = 0; j < m_; ++j) {
      const Element& el = *net_.elements[static_cast<size_t>(element(j))];
      const int o = offset_[static_cast<size_t>(j)];
      if (el.num_ports() >= 2) {
        W(o, j) = 1.0, W(o + 1, j) = -1.0;
      } else if (el.NumExtraDofs() > 0) {
        W(o + el.num_ports(), j) = 1.0;
      }
    }
    lm.col(0) = t.wx;
    lm.rightCols(m_) = t.G * W;
    small_lu_.Solve(lm);  // local motions: (I + G dL)^-1 [wx, G W]
    for (int c = 0; c <= m_; ++c) {
      for (int i = 0; i < m_; ++i) {
        const std::complex<double> v = jw * (W.col(i).transpose() * lm.col(c))(0);
        if (c == 0) {
          r.a[i] = v;
        } else {
          r.R(i, c - 1) = v;
        }
      }
    }
    for (int k = 0; k < ns; ++k) {
      r.s0[k] = t.sXY(k, 0) - (t.sXY.row(k).tail(s_) * (L_ * lm.col(0)))(0);
      for (int j = 0; j < m_; ++j) r.sf(k, j) = (t.sXY.row(k).tail(s_) * (W.col(j) - L_ * lm.col(1 + j)))(0);
    }
  }

  std::vector<LinearizationContext> ctx;

 private:
  // Block-diagonal K + jw C - w^2 M of the amplitude-dependent elements at the state of ctx.
  void FillLocal(double w, Eigen::MatrixXcd& out) {
    out.setZero(s_, s_);
    for (int i = 0; i < m_; ++i) {
      const int e = element(i);
      const Element& el = *net_.elements[static_cast<size_t>(e)];
      el.Linearize(local_state_[static_cast<size_t>(i)], ctx[static_cast<size_t>(e)], et_);
      const int nl = el.num_local(), o = offset_[static_cast<size_t>(i)];
      for (int r = 0; r < nl; ++r) {
        for (int c = 0; c < nl; ++c) out(o + r, o + c) = std::complex<double>(et_.K(r, c) - w * w * et_.M(r, c), w * et_.C(r, c));
      }
    }
  }

  const Assembly& a_;
  const Network& net_;
  int out_, in_;
  int n_ = 0, nz_ = 0, m_ = 0, s_ = 0;
  std::vector<int> amp_, offset_;
  std::vector<char> amp_mask_, fixed_mask_;
  std::vector<Eigen::RowVectorXcd> rows_;
  std::vector<Eigen::RowVectorXd> out_rows_;
  std::vector<ElementState> local_state_;
  Eigen::VectorXd zero_qd_;
  Assembly::Tangent fixed_;
  Eigen::VectorXcd bq_;
  bool low_rank_ = true;
  Eigen::MatrixXcd U_, D0_, Zq_, XY_, L_, IGL_;
  Eigen::VectorXcd wl_, Lw_;
  ElementTangent et_;
  SmallLu lu_, small_lu_;
};

constexpr double kVFloor = 1e-12;  // rad/s: below this every element is fully stuck

// Single tone: the amplitudes V_e of the amplitude-dependent elements must reproduce
// themselves, V = G(V), G = amplitudes of the linear response with the elements linearised at
// V. Solved in u = log V for h(u) = log G(e^u) - u = 0: with one element by a bracketed regula
// falsi (Illinois), which converges even where friction dominates the damping and G(V) ~ V
// (plain or geometric-mean iteration stalls there); with several by Newton with a finite-
// difference Jacobian and a backtracking line search. The start is u_warm (the previous
// tone's solution) or the amplitude produced by the elements' own starting guesses. Returns
// the TTFRF value; z receives the describing-speed phasors of the solution.
std::complex<double> SolveSingleTone(DescribingSystem& sys, const DescribingSystem::Tone& tone, Eigen::VectorXd& u_warm,
                                     Eigen::VectorXcd& z) {
  const int m = sys.m();
  const double u_floor = std::log(kVFloor);
  std::complex<double> value;
  auto evaluate = [&](Eigen::VectorXd& logG) {
    value = sys.Respond(tone, z);
    logG.resize(m);
    for (int i = 0; i < m; ++i) logG[i] = std::log(std::max(std::abs(z[i]), kVFloor));
  };
  auto residual = [&](const Eigen::VectorXd& u, Eigen::VectorXd& h) {
    for (int i = 0; i < m; ++i) sys.SetAmplitude(i, std::exp(u[i]));
    evaluate(h);
    h -= u;
  };
  sys.Reset(tone.w);
  Eigen::VectorXd u, h;
  if (u_warm.size() == m) {
    u = u_warm;  // the previous tone's amplitudes (tones are usually close together)
  } else {
    evaluate(u);  // amplitudes from the starting guesses
  }
  bool converged = false;
  constexpr double kTol = 1e-10;  // |log V_new - log V| (relative amplitude change)
  double root = 0;
  if (m == 1) {
    Eigen::VectorXd uu(1), hh(1);
    auto H = [&](double x) {
      uu[0] = x;
      residual(uu, hh);
      return hh[0];
    };
    double x0 = u[0], h0 = H(x0);
    root = x0;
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
                                       sys.source(), tone.f));
  }
  return value;
}

// The common grid of a record's tones: f_k = n_k df with whole n_k (Euclid's algorithm on the
// frequencies, to 1e-9 relative). Throws ModelError when the tones share no grid of at most
// 1e5 lines (n_max), i.e. the record is not periodic within reach.
std::vector<int> HarmonicNumbers(const std::vector<double>& f, const std::string& source) {
  double fmax = 0;
  for (double x : f) fmax = std::max(fmax, x);
  const double tol = 1e-9 * fmax;
  double g = f[0];
  for (size_t k = 1; k < f.size(); ++k) {
    double a = std::max(g, f[k]), b = std::min(g, f[k]);
    while (b > tol) {
      const double r = std::fmod(a, b);
      a = b;
      b = (r > b - tol) ? 0.0 : r;
    }
    g = a;
  }
  std::vector<int> n;
  if (!(g > 0) || fmax / g > 1e5) {
    throw ModelError(fmt::format("{}: the tones {} Hz of a record share no common frequency grid (df >= {:g} Hz): "
                                 "a multi-tone record must be periodic", source, fmt::join(f, ", "), fmax / 1e5));
  }
  // Refine df from the largest tone, then check every tone sits on the grid.
  const double nm = std::round(fmax / g);
  g = fmax / nm;
  for (double x : f) {
    const double r = std::round(x / g);
    if (std::abs(r * g - x) > 1e-7 * std::max(1.0, x)) {
      throw ModelError(fmt::format("{}: tone {:g} Hz is not on the record's common grid of {:g} Hz", source, x, g));
    }
    if (std::find(n.begin(), n.end(), static_cast<int>(r)) != n.end()) {
      throw ModelError(fmt::format("{}: tone {:g} Hz appears twice in the record of {} Hz", source, x, fmt::join(f, ", ")));
    }
    n.push_back(static_cast<int>(r));
  }
  return n;
}

// A bound on the describing angle's excursion, sum |Z_c| / w_c, for speeds Z_c at harmonics n_c
// of the grid df.
double AngleBound(std::span<const int> n, std::span<const std::complex<double>> Z, double df) {
  double X = 0;
  for (size_t q = 0; q < n.size(); ++q) X += std::abs(Z[q]) / (2 * kPi * df * n[q]);
  return X;
}

// The law a multi-tone record linearises an amplitude-dependent element by: its tanh law
// (friction, a pendulum's friction), or the torque of its describing angle and speed sampled
// over the record's period (Element::HasSampledLaw: a lash).
struct RecordLaw {
  TanhLaw tanh;
  SampledLaw sampled;  // empty for a tanh law
  const Element* element = nullptr;  // with a sampled law: the element and its operating point
  const ElementState* state = nullptr;
  bool Active() const { return static_cast<bool>(sampled) || tanh.torque > 0; }
  // The element's describing forces F_c (N m) at harmonics n of the grid df for its describing
  // speeds Z_c. A sampled law that stays linear within the angles' bound sum |Z_c| / w_c
  // (Element::SampledLawIsLinear) is applied as the stiffness and damping it then is.
  void Forces(std::span<const int> n, std::span<const std::complex<double>> Z, double df,
              std::span<std::complex<double>> F) const {
    if (sampled) {
      double k = 0, c = 0;
      if (element->SampledLawIsLinear(*state, AngleBound(n, Z, df), k, c)) {
        for (size_t q = 0; q < n.size(); ++q) F[q] = (k / std::complex<double>(0.0, 2 * kPi * df * n[q]) + c) * Z[q];
        return;
      }
      SampledLawCoefficients(sampled, n, Z, df, F);
      return;
    }
    TanhToneCoefficients(n, Z, tanh.slip_speed, F);
    for (auto& f : F) f *= tanh.torque;
  }
};

std::vector<RecordLaw> Laws(const DescribingSystem& sys) {
  std::vector<RecordLaw> law;
  for (int i = 0; i < sys.m(); ++i) {
    RecordLaw L{sys.Law(i), {}};
    const Element& el = sys.Amp(i);
    if (!el.HasTanhLaw() && el.HasSampledLaw()) {
      const ElementState* st = &sys.State(i);
      L.element = &el;
      L.state = st;
      L.sampled = [&el, st](std::span<const double> x, std::span<const double> v, std::span<double> tau) {
        el.SampledTorque(*st, x, v, tau);
      };
    }
    law.push_back(std::move(L));
  }
  return law;
}

// A multi-tone record: the describing speeds z_ik of element i at tone k (phasors, for the
// tones' own excitation phases) must reproduce themselves when every element is linearised at
// each tone by its multiple-input describing function (models/describing.hpp) over the
// record's common period: G_ik = F_i Phi_ik(z_i.) / z_ik. Solved by Newton in
// u = (log |z|, arg z) with a finite-difference Jacobian, Broyden updates and a backtracking
// line search, from the tones' single-tone solutions. Writes the TTFRF value of every tone.
// The general form (elements with states of their own), and the fallback where the low-rank
// form's Newton on the force form (BalanceComponents, analytic Jacobian) does not converge.
void SolveRecord(DescribingSystem& sys, std::vector<DescribingSystem::Tone>& tones, const std::vector<int>& harmonic,
                 const std::vector<std::complex<double>>& excitation, const std::vector<Eigen::VectorXcd>& start,
                 std::vector<std::complex<double>>& value, Eigen::MatrixXcd& z_out) {
  const int m = sys.m(), K = static_cast<int>(tones.size());
  const int nu = 2 * m * K;
  const std::vector<RecordLaw> law = Laws(sys);
  const double df = tones[0].f / harmonic[0];
  value.assign(static_cast<size_t>(K), 0.0);
  Eigen::VectorXcd zk;
  std::vector<std::complex<double>> zi(static_cast<size_t>(K)), phi(static_cast<size_t>(K));
  auto idx = [&](int i, int k) { return 2 * (i * K + k); };
  auto to_z = [&](const Eigen::VectorXd& u, int i, int k) { return std::polar(std::exp(u[idx(i, k)]), u[idx(i, k) + 1]); };
  const double u_floor = std::log(kVFloor);
  // G(z) in u coordinates: the residual h = u(G(z(u))) - u (arguments wrapped to (-pi, pi]).
  auto residual = [&](const Eigen::VectorXd& u, Eigen::VectorXd& h) {
    std::vector<std::vector<std::complex<double>>> gain(static_cast<size_t>(m));
    for (int i = 0; i < m; ++i) {
      const RecordLaw& L = law[static_cast<size_t>(i)];
      double total = 0;
      for (int k = 0; k < K; ++k) zi[static_cast<size_t>(k)] = to_z(u, i, k), total += std::abs(zi[static_cast<size_t>(k)]);
      auto& g = gain[static_cast<size_t>(i)];
      g.assign(static_cast<size_t>(K), std::complex<double>(0.0));
      if (!L.Active()) continue;
      L.Forces(harmonic, zi, df, phi);
      // The forces are accurate to ~1e-7 (tanh) or ~1e-5 (sampled) of their largest entry: a
      // tone weaker than 1e-4 (tanh) or 1e-2 (sampled) of the record takes its small-signal gain
      // from a probe of that size, so that its gain is good to ~1e-3
      const double floor = L.sampled ? 1e-2 * total : 1e-4 * (total + L.tanh.slip_speed);
      for (int k = 0; k < K; ++k) {
        const std::complex<double> zz = zi[static_cast<size_t>(k)];
        if (std::abs(zz) > floor || !(floor > 0)) {
          g[static_cast<size_t>(k)] = zz == 0.0 ? std::complex<double>(0.0) : phi[static_cast<size_t>(k)] / zz;
        } else {  // a tone too weak to resolve: its small-signal gain
          auto probe = zi;
          probe[static_cast<size_t>(k)] = floor * (zz == 0.0 ? 1.0 : zz / std::abs(zz));
          std::vector<std::complex<double>> pp(static_cast<size_t>(K));
          L.Forces(harmonic, probe, df, pp);
          g[static_cast<size_t>(k)] = pp[static_cast<size_t>(k)] / probe[static_cast<size_t>(k)];
        }
      }
    }
    h.resize(nu);
    for (int k = 0; k < K; ++k) {
      sys.Reset(tones[static_cast<size_t>(k)].w);
      for (int i = 0; i < m; ++i) sys.SetGain(i, gain[static_cast<size_t>(i)][static_cast<size_t>(k)]);
      value[static_cast<size_t>(k)] = sys.Respond(tones[static_cast<size_t>(k)], zk);
      for (int i = 0; i < m; ++i) {
        const std::complex<double> zn = zk[i] * excitation[static_cast<size_t>(k)];
        const double mag = std::max(std::abs(zn), kVFloor);
        h[idx(i, k)] = std::log(mag) - u[idx(i, k)];
        h[idx(i, k) + 1] = std::remainder(std::arg(zn) - u[idx(i, k) + 1], 2 * kPi);
      }
    }
  };
  Eigen::VectorXd u(nu), h;
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k < K; ++k) {
      const std::complex<double> z0 = start[static_cast<size_t>(k)][i] * excitation[static_cast<size_t>(k)];
      u[idx(i, k)] = std::log(std::max(std::abs(z0), kVFloor));
      u[idx(i, k) + 1] = std::arg(z0);
    }
  }
  residual(u, h);
  constexpr double kTol = 1e-9;
  Eigen::MatrixXd J;
  bool fresh = false;
  auto jacobian = [&] {
    J.resize(nu, nu);
    constexpr double kStep = 1e-6;
    for (int j = 0; j < nu; ++j) {
      Eigen::VectorXd up = u, hp;
      up[j] += kStep;
      residual(up, hp);
      J.col(j) = (hp - h) / kStep;
    }
    residual(u, h);  // restores the values of u
    fresh = true;
  };
  bool converged = h.cwiseAbs().maxCoeff() <= kTol;
  for (int it = 0; it < 60 && !converged; ++it) {
    if (J.size() == 0) jacobian();
    Eigen::VectorXd du = J.colPivHouseholderQr().solve(-h);
    // A step of at most one e-fold in amplitude and one radian in phase per iteration.
    const double big = du.cwiseAbs().maxCoeff();
    if (big > 1.0) du *= 1.0 / big;
    double lambda = 1.0;
    Eigen::VectorXd un, hn;
    bool accepted = false;
    for (int k = 0; k < 20; ++k) {
      un = u + lambda * du;
      for (int i = 0; i < m * K; ++i) un[2 * i] = std::max(un[2 * i], u_floor);
      residual(un, hn);
      if (hn.norm() < (1.0 - 1e-4 * lambda) * h.norm()) {
        accepted = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!accepted) {
      if (fresh) break;  // no descent even along a fresh Jacobian's step
      jacobian();
      continue;
    }
    // Broyden's update of the Jacobian along the step taken.
    const Eigen::VectorXd s = un - u, y = hn - h;
    const double ss = s.squaredNorm();
    if (ss > 0) J += (y - J * s) * s.transpose() / ss;
    fresh = false;
    u = un;
    h = hn;
    converged = h.cwiseAbs().maxCoeff() <= kTol;
  }
  residual(u, h);  // the values at the final u
  if (!converged && !(h.cwiseAbs().maxCoeff() <= 1e-6)) {  // NaN counts as not converged
    std::vector<double> f;
    for (const auto& t : tones) f.push_back(t.f);
    throw ComputationError(fmt::format("{}: multi-tone describing-function linearisation did not converge for the record "
                                       "of {} Hz (residual {:.2g})",
                                       sys.source(), fmt::join(f, ", "), h.cwiseAbs().maxCoeff()));
  }
  z_out.resize(m, K);
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k < K; ++k) z_out(i, k) = to_z(u, i, k);
  }
}

// A component of a record's balance (low-rank form): a tone, or a harmonic or intermodulation
// line on the record's grid, with the network's response to the excitation and to the
// elements' describing forces at its frequency.
struct Component {
  int n;                            // harmonic number on the record's grid
  DescribingSystem::Tone tone;
  DescribingSystem::ForceResponse fr;
  std::complex<double> P;           // excitation phasor, 0 off the tones
};

// The balance of a record's components in the force form
//   z_ic = a_ic P_c - sum_j R_c(i, j) F_j Phi_jc(z_j.)
// (Phi: the tanh law's Fourier coefficients over the record's common period, F_j its torque;
// for a sampled law F_j Phi_jc is its torque's coefficient), solved by Newton with the Jacobian
// from the Fourier coefficients of sech^2(v / w_s) (a sampled law's by forward differences) and
// a backtracking line search, Levenberg-Marquardt steps where that search fails or cuts the step
// below 1/16, from z (m x C); writes the solution to z and F_j Phi_jc to force.
// With the tones alone this is the multiple-input describing function's fixed point; with
// extra components, harmonic balance. Returns true when the residual reached the tolerance
// (1e-10 of the speed scale), false when it stopped above it but within 1e-6 (accepted, as a
// cold solve's last resort); throws ComputationError (naming `what`) beyond that.
bool BalanceComponents(const std::vector<RecordLaw>& law, const std::vector<Component>& comps, const std::string& source,
                       const char* what, Eigen::MatrixXcd& z, Eigen::MatrixXcd& force) {
  const int m = static_cast<int>(law.size()), C = static_cast<int>(comps.size());
  std::vector<int> nn;
  for (const auto& c : comps) nn.push_back(c.n);
  const double df = comps[0].tone.f / comps[0].n;
  const double z_scale = z.size() ? z.cwiseAbs().maxCoeff() : 0.0;
  std::vector<std::complex<double>> fp(static_cast<size_t>(C));
  // Unknowns: Re and Im of z_ic, index 2 (i C + c).
  const int nu = 2 * m * C;
  force.resize(m, C);
  std::vector<std::complex<double>> zi(static_cast<size_t>(C)), phi(static_cast<size_t>(C)), S;
  // The residual e_ic = z_ic - a_ic P_c + sum_j R_c(i, j) F_j Phi_jc(z_j.) at zz and, when J is
  // given, its Jacobian: d Phi_c / d(Re, Im) z_c' from the slope coefficients S_m, both from one
  // sampling of each element's speed (TanhToneCoefficientsAndSlopes).
  auto evaluate = [&](const Eigen::MatrixXcd& zz, Eigen::VectorXd& e, Eigen::MatrixXd* J) {
    if (J) *J = Eigen::MatrixXd::Identity(nu, nu);
    for (int j = 0; j < m; ++j) {
      const RecordLaw& RL = law[static_cast<size_t>(j)];
      const TanhLaw& L = RL.tanh;
      if (!RL.Active()) {
        force.row(j).setZero();
        continue;
      }
      for (int c = 0; c < C; ++c) zi[static_cast<size_t>(c)] = zz(j, c);
      if (RL.sampled) {
        // A sampled law (a lash): its forces, and their derivatives in Re and Im of each of the
        // element's speeds by forward differences (the law has kinks, not a tanh's slope series)
        RL.Forces(nn, zi, df, phi);
        for (int c = 0; c < C; ++c) force(j, c) = phi[static_cast<size_t>(c)];
        if (!J) continue;
        double zj = 0;
        for (int c = 0; c < C; ++c) zj = std::max(zj, std::abs(zz(j, c)));
        const double step = 1e-7 * (zj + z_scale) + 1e-300;
        for (int c2 = 0; c2 < C; ++c2) {
          for (int part = 0; part < 2; ++part) {
            auto zs = zi;
            zs[static_cast<size_t>(c2)] += part ? std::complex<double>(0.0, step) : std::complex<double>(step, 0.0);
            RL.Forces(nn, zs, df, fp);
            for (int c = 0; c < C; ++c) {
              const std::complex<double> d = (fp[static_cast<size_t>(c)] - phi[static_cast<size_t>(c)]) / step;
              for (int i = 0; i < m; ++i) {
                const std::complex<double> e = comps[static_cast<size_t>(c)].fr.R(i, j) * d;
                const int row = 2 * (i * C + c), col = 2 * (j * C + c2) + part;
                (*J)(row, col) += e.real();
                (*J)(row + 1, col) += e.imag();
              }
            }
          }
        }
        continue;
      }
      if (J) {
        TanhToneCoefficientsAndSlopes(nn, zi, L.slip_speed, phi, S);
      } else {
        TanhToneCoefficients(nn, zi, L.slip_speed, phi);
      }
      for (int c = 0; c < C; ++c) force(j, c) = L.torque * phi[static_cast<size_t>(c)];
      if (!J) continue;
      auto Sm = [&](int mm) {
        const std::complex<double> v = S[static_cast<size_t>(std::abs(mm))];
        return mm >= 0 ? v : std::conj(v);
      };
      for (int c = 0; c < C; ++c) {
        for (int c2 = 0; c2 < C; ++c2) {
          const std::complex<double> sa = Sm(nn[static_cast<size_t>(c)] - nn[static_cast<size_t>(c2)]);
          const std::complex<double> sb = Sm(nn[static_cast<size_t>(c)] + nn[static_cast<size_t>(c2)]);
          const std::complex<double> dx = L.torque * (sa + sb) / (2.0 * L.slip_speed);
          const std::complex<double> dy = L.torque * std::complex<double>(0.0, 1.0) * (sa - sb) / (2.0 * L.slip_speed);
          // e_ic += R_c(i, j) F_j Phi_jc
          for (int i = 0; i < m; ++i) {
            const std::complex<double> Rij = comps[static_cast<size_t>(c)].fr.R(i, j);
            const std::complex<double> ex = Rij * dx, ey = Rij * dy;
            const int row = 2 * (i * C + c), col = 2 * (j * C + c2);
            (*J)(row, col) += ex.real();
            (*J)(row + 1, col) += ex.imag();
            (*J)(row, col + 1) += ey.real();
            (*J)(row + 1, col + 1) += ey.imag();
          }
        }
      }
    }
    e.resize(nu);
    for (int c = 0; c < C; ++c) {
      const Eigen::VectorXcd rhs = comps[static_cast<size_t>(c)].fr.a * comps[static_cast<size_t>(c)].P -
                                   comps[static_cast<size_t>(c)].fr.R * force.col(c);
      for (int i = 0; i < m; ++i) {
        const std::complex<double> r = zz(i, c) - rhs[i];
        e[2 * (i * C + c)] = r.real();
        e[2 * (i * C + c) + 1] = r.imag();
      }
    }
  };
  auto apply = [&](Eigen::MatrixXcd& zz, const Eigen::VectorXd& du, double lam) {
    for (int i = 0; i < m; ++i) {
      for (int c = 0; c < C; ++c) zz(i, c) += lam * std::complex<double>(du[2 * (i * C + c)], du[2 * (i * C + c) + 1]);
    }
  };
  Eigen::VectorXd e, en;
  Eigen::MatrixXd J;
  evaluate(z, e, &J);
  double ws_max = 0;
  for (const auto& L : law) {
    if (!L.sampled) ws_max = std::max(ws_max, L.tanh.slip_speed);
  }
  const double tol = 1e-10 * (z_scale + ws_max);
  bool converged = e.cwiseAbs().maxCoeff() <= tol;
  for (int it = 0; it < 40 && !converged; ++it) {
    const Eigen::VectorXd du = J.partialPivLu().solve(-e);
    const Eigen::MatrixXd J0 = J;  // at z: the line search's first trial replaces J by its own point's
    double lam = 1.0;
    bool accepted = false;
    Eigen::MatrixXcd zn;
    for (int k = 0; k < 30; ++k) {
      zn = z;
      apply(zn, du, lam);
      // A full step is taken with the Jacobian at its end (the next iteration's); a shortened
      // one is tried on the residual alone.
      if (k == 0) {
        evaluate(zn, en, &J);
      } else {
        evaluate(zn, en, nullptr);
      }
      if (en.norm() < (1.0 - 1e-4 * lam) * e.norm()) {
        accepted = true;
        break;
      }
      lam *= 0.5;
    }
    if (!accepted || lam < 1.0 / 16) {
      // Newton's step is of a nearly singular Jacobian (a sampled law's kinks, a fold of the
      // balance): Levenberg-Marquardt steps on |e|^2, damped until one descends further
      const Eigen::MatrixXd JtJ = J0.transpose() * J0;
      const Eigen::VectorXd g = J0.transpose() * e;
      const double scale = JtJ.diagonal().maxCoeff();
      Eigen::VectorXd en_lm;
      Eigen::MatrixXcd zn_lm;
      bool better = false;
      for (double mu = 1e-8 * scale; mu <= 1e4 * scale && !better; mu *= 10) {
        Eigen::MatrixXd A = JtJ;
        A.diagonal().array() += mu;
        const Eigen::VectorXd dl = A.ldlt().solve(-g);
        zn_lm = z;
        apply(zn_lm, dl, 1.0);
        evaluate(zn_lm, en_lm, nullptr);
        better = en_lm.norm() < (accepted ? en.norm() : (1.0 - 1e-4) * e.norm());
      }
      if (better) {  // its trial was the last evaluation: the torques are its own
        zn = zn_lm;
        en = en_lm;
        accepted = true;
        lam = 0.5;  // the Jacobian is evaluated again below
      } else if (accepted) {
        evaluate(zn, en, nullptr);  // the line search's point again: the trials above overwrote its torques
      }
    }
    if (!accepted) break;
    z = zn;
    e = en;
    converged = e.cwiseAbs().maxCoeff() <= tol;
    if (!converged && lam < 1.0) evaluate(z, e, &J);
  }
  if (!converged && !(e.cwiseAbs().maxCoeff() <= 1e-6 * (z_scale + ws_max))) {  // NaN: not converged
    std::vector<double> f;
    for (int c = 0; c < C; ++c) {
      if (comps[static_cast<size_t>(c)].P != 0.0) f.push_back(comps[static_cast<size_t>(c)].tone.f);
    }
    throw ComputationError(fmt::format("{}: {} of the record of {} Hz did not converge (residual {:.2g} rad/s)", source, what,
                                       fmt::join(f, ", "), e.cwiseAbs().maxCoeff()));
  }
  if (!converged) evaluate(z, e, nullptr);  // the elements' torque at the final z (a rejected trial moved it)
  return converged;
}

// The TTFRF values of the tones (the first K components) from the elements' describing forces.
std::vector<std::complex<double>> ToneValues(const std::vector<Component>& comps, int K, const Eigen::MatrixXcd& force,
                                             double amplitude) {
  std::vector<std::complex<double>> v(static_cast<size_t>(K));
  for (int k = 0; k < K; ++k) {
    const Component& c = comps[static_cast<size_t>(k)];
    const auto& fr = c.fr;
    const std::complex<double> yo = fr.s0[0] * c.P - (fr.sf.row(0) * force.col(k))(0);
    const std::complex<double> yi = fr.in_sensor ? fr.s0[1] * c.P - (fr.sf.row(1) * force.col(k))(0) : c.P * amplitude;
    v[static_cast<size_t>(k)] = yo / yi;
  }
  return v;
}


// Harmonic balance of a multi-tone record. The describing function keeps only the tones in
// the elements' speeds; but a slipping friction's torque is near a square wave, whose
// harmonics and intermodulation products (3 f_1, 2 f_1 + f_2, ...) drive the network too, and
// where a lightly damped mode amplifies them (a rig mode, the damper's own resonance) they
// change the slip, and so the damping the tones see. Here the elements' describing speeds
// carry, besides the tones, the strongest such components on the record's grid: those whose
// response |R_h F Phi_h| at the describing-function solution exceeds 1e-3 of the largest tone
// speed (at most 16, from the 48 largest |Phi_h| up to 3 f_max). All components are solved
// together in the force form
//   z_ic = a_ic P_c - sum_j R_c(i, j) F_j Phi_jc(z_j.)     (P_c: excitation phasor, 0 off the tones)
// by BalanceComponents from the describing-function solution. The tones' TTFRF then includes the response to the
// elements' torque at the tones, intermodulation included. Low-rank form only (elements
// without states of their own); returns false (nothing to add) when no component qualifies.
bool RefineWithHarmonics(DescribingSystem& sys, const std::vector<RecordLaw>& law, std::vector<Component> comps,
                         const Eigen::MatrixXcd& z_df, std::vector<std::complex<double>>& value,
                         MultiToneState::Record* solved) {
  const int m = sys.m(), K = static_cast<int>(comps.size());
  std::vector<int> harmonic;
  for (const auto& c : comps) harmonic.push_back(c.n);
  int n_max = 0;
  for (int n : harmonic) n_max = std::max(n_max, n);
  const double df = comps[0].tone.f / harmonic[0];
  // Screening at the describing-function solution: each element's torque spectrum by FFT (a
  // tanh law on its own grid here, a sampled law on its grid).
  int Ns = 64;
  while (Ns < 16 * n_max) Ns *= 2;
  thread_local Eigen::FFT<double> fft;  // keeps its plans (twiddles) between records
  std::vector<double> samples(static_cast<size_t>(Ns));
  std::vector<std::complex<double>> spectrum;
  // v(theta_j) = sum_c Re(z_c e^{i n_c theta_j}) on N points, by one inverse FFT.
  std::vector<std::complex<double>> bins;
  auto sample_speed = [&](const std::vector<int>& n, const Eigen::VectorXcd& z, int N, std::vector<double>& x) {
    bins.assign(static_cast<size_t>(N), 0.0);
    for (size_t c = 0; c < n.size(); ++c) {
      bins[static_cast<size_t>(n[c] % N)] += 0.5 * z[static_cast<int>(c)];
      bins[static_cast<size_t>((N - n[c] % N) % N)] += 0.5 * std::conj(z[static_cast<int>(c)]);
    }
    std::vector<std::complex<double>> out;
    fft.inv(out, bins);
    x.resize(static_cast<size_t>(N));
    for (int j = 0; j < N; ++j) x[static_cast<size_t>(j)] = out[static_cast<size_t>(j)].real() * N;
  };
  std::map<int, double> score;  // candidate harmonic -> largest |F Phi_h| over the elements
  double z_scale = 0;
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k < K; ++k) z_scale = std::max(z_scale, std::abs(z_df(i, k)));
  }
  for (int i = 0; i < m; ++i) {
    const RecordLaw& RL = law[static_cast<size_t>(i)];
    if (!RL.Active()) continue;
    double scale = RL.tanh.torque;
    if (RL.sampled) {  // the sampled law's torque spectrum on its own grid
      const Eigen::VectorXcd zr = z_df.row(i).transpose();
      const std::vector<std::complex<double>> zv(zr.data(), zr.data() + zr.size());
      double k = 0, c = 0;  // linear there: no lines of its own
      if (RL.element->SampledLawIsLinear(*RL.state, AngleBound(harmonic, zv, df), k, c)) continue;
      Ns = SampledLawSamples(n_max);
      SampledLawSpectrum(RL.sampled, harmonic, zv, df, Ns, spectrum);
      scale = 1.0;
    } else {
      Ns = 64;
      while (Ns < 16 * n_max) Ns *= 2;
      sample_speed(harmonic, z_df.row(i).transpose(), Ns, samples);
      for (double& x : samples) x = std::tanh(x / RL.tanh.slip_speed);
      fft.fwd(spectrum, samples);
    }
    for (int h = 1; h < std::min(Ns / 2, 3 * n_max + 1); ++h) {
      if (std::find(harmonic.begin(), harmonic.end(), h) != harmonic.end()) continue;
      const double mag = scale * 2.0 * std::abs(spectrum[static_cast<size_t>(h)]) / Ns;
      double& sc = score[h];
      sc = std::max(sc, mag);
    }
  }
  std::vector<std::pair<double, int>> ranked;
  for (const auto& [h, sc] : score) ranked.push_back({sc, h});
  std::sort(ranked.rbegin(), ranked.rend());
  if (ranked.size() > 48) ranked.resize(48);
  std::vector<std::pair<double, Component>> extra;
  for (const auto& [sc, h] : ranked) {
    Component c{h, {}, {}, 0.0};
    try {
      sys.Prepare(h * df, c.tone);
      sys.Respond(c.tone, c.fr);
    } catch (const ComputationError&) {
      continue;  // on an undamped pole of the network: not a component the balance can carry
    }
    double induced = 0;
    for (int i = 0; i < m; ++i) induced = std::max(induced, std::abs(c.fr.R(i, i)) * sc);
    if (induced > 1e-3 * z_scale) extra.push_back({induced, std::move(c)});
  }
  if (solved) solved->harmonics = harmonic;
  if (extra.empty()) return false;
  std::sort(extra.begin(), extra.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (extra.size() > 16) extra.resize(16);
  for (auto& e : extra) comps.push_back(std::move(e.second));
  Eigen::MatrixXcd z = Eigen::MatrixXcd::Zero(m, static_cast<int>(comps.size())), force;
  z.leftCols(K) = z_df;
  BalanceComponents(law, comps, sys.source(), "harmonic balance", z, force);
  value = ToneValues(comps, K, force, sys.amplitude());
  if (solved) {
    solved->harmonics.clear();
    for (const auto& c : comps) solved->harmonics.push_back(c.n);
    solved->z = z;
  }
  return true;
}

// A record started from the state a nearby evaluation solved (MultiToneState): the harmonic
// balance over its components from its speeds (no screening), or, where it kept no lines, the
// tones' fixed point from its describing speeds. False, with nothing written, when that state does not fit this
// record or a balance fails from it (the caller then solves the record cold).
bool WarmRecord(DescribingSystem& sys, const std::vector<RecordLaw>& law, std::vector<Component> comps,
                const MultiToneState::Record& from, std::vector<std::complex<double>>& value,
                MultiToneState::Record* solved) {
  const int m = sys.m(), K = static_cast<int>(comps.size());
  if (from.z_df.rows() != m || from.z_df.cols() != K || static_cast<int>(from.harmonics.size()) < K) return false;
  const double df = comps[0].tone.f / comps[0].n;  // the same grid, not only the same harmonic numbers
  if (!(std::abs(from.df_Hz - df) <= 1e-12 * df)) return false;
  for (int k = 0; k < K; ++k) {
    if (from.harmonics[static_cast<size_t>(k)] != comps[static_cast<size_t>(k)].n) return false;
  }
  const int C = static_cast<int>(from.harmonics.size());
  if (C > K && (from.z.rows() != m || from.z.cols() != C)) return false;
  try {
    Eigen::MatrixXcd z_df = from.z_df, force;
    std::vector<std::complex<double>> v;
    // The tones' fixed point is only the harmonic balance's start (and its screening's) in a
    // cold solve: with lines kept, the balance starts from the stored state instead, and the
    // fixed point is solved only when this evaluation's state is asked for.
    if (C == K || solved) {
      if (!BalanceComponents(law, comps, sys.source(), "multi-tone describing-function linearisation", z_df, force)) return false;
      v = ToneValues(comps, K, force, sys.amplitude());
    }
    Eigen::MatrixXcd z;
    if (C > K) {
      for (int c = K; c < C; ++c) {
        Component x{from.harmonics[static_cast<size_t>(c)], {}, {}, 0.0};
        sys.Prepare(x.n * df, x.tone);
        sys.Respond(x.tone, x.fr);
        comps.push_back(std::move(x));
      }
      z = from.z;
      if (!BalanceComponents(law, comps, sys.source(), "harmonic balance", z, force)) return false;
      v = ToneValues(comps, K, force, sys.amplitude());
    }
    value = std::move(v);
    if (solved) *solved = {from.harmonics, from.df_Hz, std::move(z_df), std::move(z)};
    return true;
  } catch (const ComputationError&) {
    return false;
  }
}
}  // namespace

std::vector<LinearizationContext> DescribingContexts(const Assembly& a, double frequency_Hz) {
  const auto& net = a.network();
  bool amp_dependent = false;
  for (const auto& el : net.elements) amp_dependent = amp_dependent || el->IsAmplitudeDependent();
  if (!amp_dependent) return {};
  const auto out = net.FindSensor(net.ttfrf_output);
  if (!out) throw ModelError(fmt::format("{}: the TTFRF output sensor '{}' is not defined", net.source_file, net.ttfrf_output));
  const int in = net.ttfrf_input.empty() ? -1 : net.FindSensor(net.ttfrf_input).value_or(-1);
  DescribingSystem sys(a, *out, in);
  DescribingSystem::Tone tone;
  sys.Prepare(frequency_Hz, tone);
  Eigen::VectorXd u_warm;
  Eigen::VectorXcd z;
  (void)SolveSingleTone(sys, tone, u_warm, z);
  return sys.ctx;
}

Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz) {
  return ComputeTtfrf(a, frequency_Hz, {});
}

Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz, std::span<const ToneRecord> records) {
  return ComputeTtfrf(a, frequency_Hz, records, nullptr, nullptr);
}

Ttfrf ComputeTtfrf(const Assembly& a, std::span<const double> frequency_Hz, std::span<const ToneRecord> records,
                   const MultiToneState* from, MultiToneState* solved) {
  if (solved) solved->records.assign(records.size(), {});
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
  bool amp_dependent = false;
  for (const auto& el : net.elements) amp_dependent = amp_dependent || el->IsAmplitudeDependent();
  if (!amp_dependent) {
    const StateSpace ss = ComputeStateSpace(a);
    const Eigen::MatrixXcd H = ComputeFrequencyResponse(ss, frequency_Hz);
    for (int i = 0; i < H.rows(); ++i) t.value.push_back(Ratio(H, i, *out, in));
    FillTtfrf(t);
    CheckFinite(t);
    return t;
  }
  DescribingSystem sys(a, *out, in);
  // Which record plays each asked-for frequency (-1: played alone).
  const size_t nf = frequency_Hz.size();
  std::vector<int> record_of(nf, -1);
  std::vector<int> tone_of(nf, -1);
  for (size_t r = 0; r < records.size(); ++r) {
    const auto& rec = records[r];
    if (rec.frequency_Hz.size() != rec.phase_rad.size()) {
      throw ModelError(fmt::format("{}: a record lists {} tones and {} phases", net.source_file, rec.frequency_Hz.size(),
                                   rec.phase_rad.size()));
    }
    for (size_t k = 0; k < rec.frequency_Hz.size(); ++k) {
      if (!(rec.frequency_Hz[k] > 0) || !std::isfinite(rec.frequency_Hz[k]) || !std::isfinite(rec.phase_rad[k])) {
        throw ModelError(fmt::format("{}: record {}: tone {} is {} Hz with phase {} rad (tones must be finite and > 0, "
                                     "phases finite)", net.source_file, r + 1, k + 1, rec.frequency_Hz[k], rec.phase_rad[k]));
      }
    }
    if (rec.frequency_Hz.size() < 2) continue;  // one tone: the single-tone form
    for (size_t i = 0; i < nf; ++i) {
      for (size_t k = 0; k < rec.frequency_Hz.size(); ++k) {
        if (std::abs(rec.frequency_Hz[k] - frequency_Hz[i]) <= 1e-6 * std::max(1.0, frequency_Hz[i])) {
          if (record_of[i] >= 0) {
            throw ModelError(fmt::format("{}: {:g} Hz is played in two records", net.source_file, frequency_Hz[i]));
          }
          record_of[i] = static_cast<int>(r);
          tone_of[i] = static_cast<int>(k);
        }
      }
    }
  }
  if (std::any_of(record_of.begin(), record_of.end(), [](int r) { return r >= 0; })) {
    for (int i = 0; i < sys.m(); ++i) {
      const Element& el = *net.elements[static_cast<size_t>(sys.element(i))];
      if (!el.HasTanhLaw() && !el.HasSampledLaw()) {
        throw ModelError(fmt::format("{}: {} '{}' has a single-tone describing function only: the linear mode cannot "
                                     "linearise a record of several tones with it (fit in mode: time, or play one tone "
                                     "per record)", net.source_file, el.type(), el.name()));
      }
    }
  }
  t.value.assign(nf, 0.0);
  DescribingSystem::Tone tone;
  Eigen::VectorXd u_warm;  // log amplitudes of the last converged tone
  Eigen::VectorXcd z;
  for (size_t i = 0; i < nf; ++i) {
    if (record_of[i] >= 0) continue;
    sys.Prepare(frequency_Hz[i], tone);
    t.value[i] = SolveSingleTone(sys, tone, u_warm, z);
  }
  std::vector<char> done(records.size(), 0);
  const std::vector<RecordLaw> law = Laws(sys);
  for (size_t i = 0; i < nf; ++i) {
    const int r = record_of[i];
    if (r < 0 || done[static_cast<size_t>(r)]) continue;
    done[static_cast<size_t>(r)] = 1;
    const ToneRecord& rec = records[static_cast<size_t>(r)];
    const size_t K = rec.frequency_Hz.size();
    const std::vector<int> harmonic = HarmonicNumbers(rec.frequency_Hz, net.source_file);
    std::vector<DescribingSystem::Tone> tones(K);
    std::vector<std::complex<double>> excitation(K);
    for (size_t k = 0; k < K; ++k) {
      sys.Prepare(rec.frequency_Hz[k], tones[k]);
      // sin(w t + phi) = Re(e^{i (w t + phi - pi/2)}): the phasor of the tone's excitation
      excitation[k] = std::polar(1.0, rec.phase_rad[k] - 0.5 * kPi);
    }
    std::vector<std::complex<double>> value(K);
    std::vector<Component> comps;  // the tones as components of the force-form balance
    if (sys.low_rank()) {
      for (size_t k = 0; k < K; ++k) {
        comps.push_back({harmonic[k], tones[k], {}, excitation[k]});
        sys.Respond(comps.back().tone, comps.back().fr);
      }
    }
    MultiToneState::Record* out = solved ? &solved->records[static_cast<size_t>(r)] : nullptr;
    const bool warm_started = sys.low_rank() && from && static_cast<size_t>(r) < from->records.size() &&
                              WarmRecord(sys, law, comps, from->records[static_cast<size_t>(r)], value, out);
    if (!warm_started) {
      std::vector<Eigen::VectorXcd> start(K);
      Eigen::VectorXd warm;
      for (size_t k = 0; k < K; ++k) SolveSingleTone(sys, tones[k], warm, start[k]);
      Eigen::MatrixXcd z_df;
      bool balanced = false;
      if (sys.low_rank()) {
        z_df.resize(sys.m(), static_cast<int>(K));
        for (size_t k = 0; k < K; ++k) {
          for (int e = 0; e < sys.m(); ++e) z_df(e, static_cast<int>(k)) = start[k][e] * excitation[k];
        }
        Eigen::MatrixXcd force;
        // short of the tolerance, or failed: the log-polar solve below is slower but more forgiving
        try {
          balanced = BalanceComponents(law, comps, net.source_file, "multi-tone describing-function linearisation", z_df,
                                       force);
        } catch (const ComputationError&) {
        }
        if (balanced) value = ToneValues(comps, static_cast<int>(K), force, sys.amplitude());
      }
      if (!balanced) SolveRecord(sys, tones, harmonic, excitation, start, value, z_df);
      if (out) {
        out->z_df = z_df;
        out->df_Hz = rec.frequency_Hz[0] / harmonic[0];
      }
      if (sys.low_rank()) RefineWithHarmonics(sys, law, std::move(comps), z_df, value, out);
    }
    for (size_t j = 0; j < nf; ++j) {
      if (record_of[j] == r) t.value[j] = value[static_cast<size_t>(tone_of[j])];
    }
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
