#include "models/linear.hpp"

#include "models/error.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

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
    ss.C.row(i) = a.SensorRow(i, tan);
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
    if (W(k, k) == 0.0) throw ComputationError("frequency response: (jw I - A) is singular at a requested frequency");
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
  const int nx = static_cast<int>(ss.A.rows());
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
    return t;
  }
  // Describing-function linearisation: at each frequency iterate the relative-speed amplitude
  // of every amplitude-dependent element to a fixed point.
  const int n = a.nq();
  std::vector<LinearizationContext> ctx(net.elements.size());
  for (double f : frequency_Hz) {
    const double w = 2 * kPi * f;
    for (auto& c : ctx) {
      c.frequency_rad_s = w;
    }
    std::complex<double> value;
    bool converged = false;
    for (int it = 0; it < 200 && !converged; ++it) {
      const StateSpace ss = ComputeStateSpace(a, &ctx);
      Eigen::MatrixXcd M = -ss.A.cast<std::complex<double>>();
      M.diagonal().array() += std::complex<double>(0.0, w);
      const Eigen::VectorXcd x = M.partialPivLu().solve(ss.B.col(0).cast<std::complex<double>>()) * a.operating_point().amplitude_Nm;
      const Eigen::VectorXcd y = ss.C.cast<std::complex<double>>() * x;
      value = y[*out] / (in >= 0 ? y[in] : std::complex<double>(a.operating_point().amplitude_Nm, 0.0));
      converged = it > 0;
      for (int e : amp_dependent) {
        const double v = std::abs((a.RelativeSpeedRow(e).cast<std::complex<double>>() * x.segment(n, n))(0));
        double& old = ctx[static_cast<size_t>(e)].rel_speed_amplitude;
        const double next = std::isnan(old) ? v : std::sqrt(std::max(old, 1e-300) * std::max(v, 1e-300));
        if (std::isnan(old) || std::abs(next - old) > 1e-8 * std::max(std::abs(old), 1e-12)) converged = false;
        old = next;
      }
    }
    if (!converged) {
      throw ComputationError(fmt::format("{}: describing-function linearisation did not converge at {:.6g} Hz",
                                         net.source_file, f));
    }
    t.value.push_back(value);
  }
  FillTtfrf(t);
  return t;
}

std::vector<Mode> ComputeModes(const StateSpace& ss) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(ss.A, true);
  if (es.info() != Eigen::Success) throw ComputationError("modes: the eigenvalue computation failed");
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  double scale = 0;
  for (int i = 0; i < lam.size(); ++i) scale = std::max(scale, std::abs(lam[i]));
  const int n = static_cast<int>((ss.A.rows() - 0) / 2);
  std::vector<Mode> modes;
  for (int i = 0; i < lam.size(); ++i) {
    const auto l = lam[i];
    if (l.imag() < 0) continue;  // report each complex pair once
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
