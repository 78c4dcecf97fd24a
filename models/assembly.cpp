#include "models/assembly.hpp"

#include "models/error.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace ttfit::models {

Assembly::Assembly(const Network& net, std::vector<double> params, const OperatingPoint& op)
    : net_(&net), params_(std::move(params)), op_(op) {
  if (!std::isfinite(op.speed_rad_s) || !std::isfinite(op.mean_torque_Nm) || !std::isfinite(op.amplitude_Nm)) {
    throw ModelError(fmt::format("{}: operating point (speed {} rad/s, mean torque {} Nm, amplitude {} Nm) is not finite",
                                 net.source_file, op.speed_rad_s, op.mean_torque_Nm, op.amplitude_Nm));
  }
  for (const auto& n : net.nodes) {
    if (!(params_[static_cast<size_t>(n.inertia)] > 0)) {
      throw ModelError(fmt::format("{}: parameter '{}.inertia' must be > 0 (got {})", n.source, n.name,
                                   params_[static_cast<size_t>(n.inertia)]));
    }
  }
  for (const auto& e : net.elements) has_config_mass_ = has_config_mass_ || e->HasMass();
  if (op.clutch_open) {  // an open point opens a lockup_clutch; a stick-slip clutch follows its own engagement
    const auto lockup = std::find_if(net.constraints.begin(), net.constraints.end(),
                                     [](const auto& c) { return c->HoldsOnlyWhenLocked(); });
    const auto held = std::find_if(net.constraints.begin(), net.constraints.end(), [&](const auto& c) {
      return c->HeldStickSlip() && c->HeldStickSlip()->Engaged(params_.data(), 0.0);
    });
    if (lockup == net.constraints.end() && held != net.constraints.end()) {
      throw ModelError(fmt::format("{}: the operating point is open (clutch: open) but no lockup_clutch opens: {} '{}' is a "
                                   "stick-slip clutch, which follows its engagement, not the point's clutch state (model the "
                                   "lock-up as a lockup_clutch, or give the open points a model with the clutch's "
                                   "engagement 0)", net.source_file, (*held)->type(), (*held)->name()));
    }
  }
  ComputeTransform();
  ComputeNodeMass();
  ComputeMeanMotion();
  // Mass at rest (configuration-dependent masses are evaluated at zero extra angles).
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(nq());
  ComputeMass(zero.data(), M0_);
  ComputeSteadyState();
  if (has_config_mass_) ComputeMass(q0_.data(), M0_);
  if (holds_clutches_) CheckHeldClutches();
}

void Assembly::CheckHeldClutches() const {
  // With the clutches free, the held steady state leaves a force fq on the free coordinates that
  // only the clutches' torques balance: fq = G^T tau, G the rows of their relative speeds (the
  // force of a torque tau carried from port 0 to port 1 is -tau on port 0, +tau on port 1). A
  // positive tau would, unheld, let port 0 overrun port 1: it is held up to the forward
  // break-away torque.
  const Assembly f = WithClutchesFree();
  const int nn = net_->num_nodes();
  std::vector<const Constraint*> held;
  for (const auto& c : net_->constraints) {
    const StickSlipLaw* law = c->HeldStickSlip();
    if (law && law->Engaged(params_.data(), 0.0)) held.push_back(c.get());
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(held.size()), f.nq());
  for (size_t k = 0; k < held.size(); ++k) {
    const auto eq = held[k]->Equations(params_.data()).at(0);
    for (size_t i = 0; i < eq.size(); ++i) {
      const int port = held[k]->ports()[i];
      if (port != kGround && port < nn) G.row(static_cast<Eigen::Index>(k)) += eq[i] * f.T_.row(port);
    }
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(f.nq());
  Eigen::VectorXd fq, zd;
  f.ComputeForces(0.0, f.q0_.data(), zero.data(), f.z0_.data(), op_.mean_torque_Nm, fq, zd, /*mean_only=*/true);
  const auto qr = G.transpose().colPivHouseholderQr();
  // Held clutches in a closed loop (two in parallel) split their torque in a way the rigid
  // network does not determine: their capacities are not checked here (the time simulation
  // refuses such a stuck set in one line).
  if (qr.rank() < static_cast<Eigen::Index>(held.size())) return;
  const Eigen::VectorXd tau = qr.solve(fq);
  for (size_t k = 0; k < held.size(); ++k) {
    const StickSlipLaw& law = *held[k]->HeldStickSlip();
    const double t = tau[static_cast<Eigen::Index>(k)];
    const double holds = law.BreakAwayTorque(params_.data(), 0.0, t >= 0 ? 1 : -1);
    if (std::abs(t) > holds * (1 + 1e-9)) {
      throw ComputationError(fmt::format(
          "{}: no steady state at {:.6g} rpm with {:.6g} Nm mean torque: {} '{}' would carry {:.4g} Nm and holds {:.4g} Nm "
          "(peak cgeo mu fn): it slips, and its two sides would not turn at one speed; raise its normal force or lower the "
          "torque it carries", net_->source_file, op_.speed_rad_s * 60.0 / (2 * kPi), op_.mean_torque_Nm, held[k]->type(),
          held[k]->name(), std::abs(t), holds));
    }
  }
}

Assembly Assembly::WithClutchesFree() const {
  Assembly f = *this;
  f.clutches_free_ = true;
  f.holds_clutches_ = false;
  f.ComputeTransform();
  f.ComputeNodeMass();
  // The mean speeds are per coordinate and stay those the held steady state solved (a
  // converter's pump side); only the q-space directions of the free speeds follow the new T.
  f.ComputeMeanMotion();
  f.mean_w_ = mean_w_;
  // The held steady state in the free coordinates: the same node angles (T q0), solved exactly
  // (the held coordinates are a subspace of the free ones).
  double misfit = 0;
  f.q0_ = f.ToCoordinates(T_ * q0_, &misfit);
  if (misfit > 1e-9) {
    throw ComputationError(fmt::format("{}: the steady state does not map onto the coordinates with the clutches free",
                                       net_->source_file));
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(f.nq());
  f.ComputeMass(zero.data(), f.M0_);
  if (f.has_config_mass_) f.ComputeMass(f.q0_.data(), f.M0_);
  return f;
}

Eigen::VectorXd Assembly::ToCoordinates(const Eigen::VectorXd& values, double* misfit, int* worst) const {
  const Eigen::VectorXd q = T_.colPivHouseholderQr().solve(values);
  int at = 0;
  const double err = values.size() > 0 ? (T_ * q - values).cwiseAbs().maxCoeff(&at) : 0.0;
  *misfit = err / (1.0 + (values.size() > 0 ? values.cwiseAbs().maxCoeff() : 0.0));
  if (worst) *worst = at;
  return q;
}

void Assembly::ComputeTransform() {
  const int nn = net_->num_nodes();
  const int nc = net_->num_coords();
  std::vector<std::vector<double>> rows;
  for (const auto& c : net_->constraints) {
    if (c->HoldsOnlyWhenLocked() && op_.clutch_open) continue;  // an open lock-up clutch
    if (const StickSlipLaw* law = c->HeldStickSlip()) {             // a stick-slip clutch, stuck if engaged
      if (clutches_free_ || !law->Engaged(params_.data(), 0.0)) continue;
      holds_clutches_ = true;
    }
    for (const auto& eq : c->Equations(params_.data())) {
      std::vector<double> row(static_cast<size_t>(nn), 0.0);
      for (size_t i = 0; i < eq.size(); ++i) {
        const int port = c->ports()[i];
        if (port != kGround) row[static_cast<size_t>(port)] += eq[i];
      }
      rows.push_back(row);
    }
  }
  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd A(m, nn);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < nn; ++j) A(i, j) = rows[static_cast<size_t>(i)][static_cast<size_t>(j)];
  // Reduced row echelon form with full pivoting; pivot columns become dependent coordinates.
  std::vector<int> pivot_of_row;
  std::vector<bool> is_pivot(static_cast<size_t>(nn), false);
  const double scale = A.size() ? A.cwiseAbs().maxCoeff() : 1.0;
  for (int r = 0; r < m; ++r) {
    int bi = -1, bj = -1;
    double best = 1e-12 * scale;
    for (int i = r; i < m; ++i)
      for (int j = 0; j < nn; ++j)
        if (!is_pivot[static_cast<size_t>(j)] && std::abs(A(i, j)) > best) {
          best = std::abs(A(i, j));
          bi = i;
          bj = j;
        }
    if (bi < 0) break;
    A.row(r).swap(A.row(bi));
    A.row(r) /= A(r, bj);
    for (int i = 0; i < m; ++i)
      if (i != r && A(i, bj) != 0.0) A.row(i) -= A(i, bj) * A.row(r);
    pivot_of_row.push_back(bj);
    is_pivot[static_cast<size_t>(bj)] = true;
  }
  std::vector<int> col_of(static_cast<size_t>(nc), -1);
  int nq = 0;
  for (int j = 0; j < nc; ++j) {
    if (j >= nn || !is_pivot[static_cast<size_t>(j)]) col_of[static_cast<size_t>(j)] = nq++;
  }
  if (nq == 0 && holds_clutches_) {
    // Only the held clutches fix everything (a flywheel clutched to ground): they are left free
    // here, as in the time simulation, and the steady state takes their sliding law at rest.
    clutches_free_ = true;
    clutches_fix_all_ = true;
    holds_clutches_ = false;
    ComputeTransform();
    return;
  }
  if (nq == 0) throw ModelError(fmt::format("{}: every coordinate is fixed by constraints; nothing can move", net_->source_file));
  T_.setZero(nc, nq);
  for (int j = 0; j < nc; ++j) {
    if (col_of[static_cast<size_t>(j)] >= 0) T_(j, col_of[static_cast<size_t>(j)]) = 1.0;
  }
  for (size_t r = 0; r < pivot_of_row.size(); ++r) {
    const int p = pivot_of_row[r];
    for (int j = 0; j < nn; ++j) {
      if (j != p && col_of[static_cast<size_t>(j)] >= 0) T_(p, col_of[static_cast<size_t>(j)]) = -A(static_cast<int>(r), j);
    }
  }
}

namespace {

// Orthonormal basis of the kernel of R (columns).
Eigen::MatrixXd KernelBasis(const Eigen::MatrixXd& R, int n) {
  if (R.rows() == 0) return Eigen::MatrixXd::Identity(n, n);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  const double tol = 1e-10 * std::max(1.0, sv.size() ? sv[0] : 1.0);
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i) rank += sv[i] > tol;
  return svd.matrixV().rightCols(n - rank);
}

}  // namespace

void Assembly::ComputeMeanMotion() {
  const int nc = net_->num_coords();
  mean_w_.setZero(nc);
  free_speeds_.resize(nq(), 0);
  if (op_.speed_rad_s == 0.0) return;
  // Rows that a steady spin must satisfy: linked nodes share their speed, compliant links to
  // ground and extra dofs (pendulum angles) do not turn on average. Elements that do not share
  // a mean speed (a torque converter) link nothing here; their rows (rows_decoupled) only make
  // the first guess, with every part at the speed node's speed.
  std::vector<Eigen::VectorXd> rows, rows_decoupled;
  for (const auto& e : net_->elements) {
    const auto& p = e->ports();
    for (size_t i = 1; i < p.size(); ++i) {
      Eigen::VectorXd r = Eigen::VectorXd::Zero(nc);
      if (p[i] == p[0]) continue;  // a port named twice links nothing
      if (p[0] != kGround && p[i] != kGround) {
        r[p[0]] = 1;
        r[p[i]] = -1;
      } else if (e->IsCompliant()) {
        r[p[0] != kGround ? p[0] : p[i]] = 1;
      } else {
        continue;
      }
      (e->SharesMeanSpeed() ? rows : rows_decoupled).push_back(r);
    }
  }
  for (int c = net_->num_nodes(); c < nc; ++c) {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(nc);
    r[c] = 1;
    rows.push_back(r);
  }
  auto stack = [&](bool with_decoupled) {
    const size_t m = rows.size() + (with_decoupled ? rows_decoupled.size() : 0);
    Eigen::MatrixXd R(static_cast<int>(m), nc);
    for (size_t i = 0; i < rows.size(); ++i) R.row(static_cast<int>(i)) = rows[i].transpose();
    if (with_decoupled) {
      for (size_t i = 0; i < rows_decoupled.size(); ++i)
        R.row(static_cast<int>(rows.size() + i)) = rows_decoupled[i].transpose();
    }
    return R;
  };
  const int sn = net_->speed_node;
  const Eigen::VectorXd r = T_.row(sn).transpose();
  // Mean motion in q: the kernel direction that turns the speed node at the operating speed
  // (the smallest such motion). A first guess with every decoupled part at that speed too.
  auto spin = [&](const Eigen::MatrixXd& N, Eigen::VectorXd& v) {
    const Eigen::VectorXd proj = N * (N.transpose() * r);
    const double denom = r.dot(proj);
    if (N.cols() == 0 || std::abs(denom) < 1e-12) return false;
    v = proj * (op_.speed_rad_s / denom);
    return true;
  };
  const Eigen::MatrixXd N = KernelBasis(stack(false) * T_, nq());
  Eigen::VectorXd v;
  if (!spin(N, v)) {
    throw ModelError(fmt::format("{}: node '{}' cannot turn at a mean speed: it is held to ground by a compliant link",
                                 net_->source_file, net_->nodes[static_cast<size_t>(sn)].name));
  }
  if (!rows_decoupled.empty()) {
    Eigen::VectorXd v_all;
    if (spin(KernelBasis(stack(true) * T_, nq()), v_all)) v = v_all;
    // The speeds the steady state solves for: kernel directions that leave the speed node still.
    const Eigen::VectorXd u = N.transpose() * r;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(u.transpose(), Eigen::ComputeFullV);
    free_speeds_ = N * svd.matrixV().rightCols(N.cols() - 1);
    // exact zeros where a direction leaves a node still (not 1e-17 from the rotations)
    free_speeds_ = free_speeds_.unaryExpr([](double x) { return std::abs(x) < 1e-12 ? 0.0 : x; });
  }
  mean_w_ = T_ * v;
}

void Assembly::Gather(int e, double t, const double* q, const double* qd, const double* z, ElementState& s) const {
  const Element& el = *net_->elements[static_cast<size_t>(e)];
  const int n = el.num_local();
  s.t = t;
  s.p = params_.data();
  s.phi.resize(n);
  s.w.resize(n);
  s.mean_w.resize(n);
  Eigen::Map<const Eigen::VectorXd> qv(q, nq()), qdv(qd, nq());
  for (int i = 0; i < n; ++i) {
    const int c = net_->LocalCoord(e, i);
    if (c == kGround) {
      s.phi[i] = s.w[i] = s.mean_w[i] = 0;
    } else {
      s.phi[i] = T_.row(c).dot(qv);
      s.mean_w[i] = mean_w_[c];
      s.w[i] = mean_w_[c] + T_.row(c).dot(qdv);
    }
  }
  const int ns = el.NumStates();
  s.z.resize(ns);
  for (int i = 0; i < ns; ++i) s.z[i] = z[net_->first_state(e) + i];
  s.steady_branch = steady_branch_.empty() ? 0 : steady_branch_[static_cast<size_t>(e)];
}

std::vector<std::pair<std::string, double>> Assembly::SteadySignal(const std::string& signal) const {
  std::vector<std::pair<std::string, double>> out;
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(nq());
  ElementState s;
  for (int e = 0; e < static_cast<int>(net_->elements.size()); ++e) {
    const Element& el = *net_->elements[static_cast<size_t>(e)];
    const auto names = el.SignalNames();
    if (std::find(names.begin(), names.end(), signal) == names.end()) continue;
    Gather(e, 0.0, q0_.data(), qd.data(), z0_.data(), s);
    out.emplace_back(el.name(), el.Signal(signal, s));
  }
  return out;
}

void Assembly::ComputeForces(double t, const double* q, const double* qd, const double* z, double u, Eigen::VectorXd& fq,
                             Eigen::VectorXd& zdot, bool mean_only) const {
  const int nc = net_->num_coords();
  Eigen::Map<const Eigen::VectorXd> qv(q, nq()), qdv(qd, nq());
  // Per-thread scratch: no heap allocation once the sizes are reached (time-integration RHS).
  thread_local Eigen::VectorXd phi, w, fc;
  phi.resize(nc);
  w.resize(nc);
  phi.noalias() = T_ * qv;
  w = mean_w_;
  w.noalias() += T_ * qdv;
  fc.setZero(nc);
  fq.resize(nq());
  zdot.setZero(nz());
  ElementState s;
  s.t = t;
  s.p = params_.data();
  s.mean_only = mean_only;
  LocalVector f, zd;
  for (size_t e = 0; e < net_->elements.size(); ++e) {
    const Element& el = *net_->elements[e];
    const int n = el.num_local();
    const int ns = el.NumStates();
    s.phi.resize(n);
    s.w.resize(n);
    s.mean_w.resize(n);
    for (int i = 0; i < n; ++i) {
      const int c = net_->LocalCoord(static_cast<int>(e), i);
      if (c == kGround) {
        s.phi[i] = s.w[i] = s.mean_w[i] = 0;
      } else {
        s.phi[i] = phi[c];
        s.w[i] = w[c];
        s.mean_w[i] = mean_w_[c];
      }
    }
    const int fs = net_->first_state(static_cast<int>(e));
    s.z.resize(ns);
    for (int i = 0; i < ns; ++i) s.z[i] = z[fs + i];
    s.steady_branch = steady_branch_.empty() ? 0 : steady_branch_[e];
    f.setZero(n);
    zd.setZero(ns);
    el.AddForces(s, f, zd);
    for (int i = 0; i < n; ++i) {
      const int c = net_->LocalCoord(static_cast<int>(e), i);
      if (c != kGround) fc[c] += f[i];
    }
    for (int i = 0; i < ns; ++i) zdot[fs + i] = zd[i];
  }
  if (net_->excitation_node >= 0) fc[net_->excitation_node] += u;
  fq.noalias() = T_.transpose() * fc;
}

void Assembly::ComputeNodeMass() {
  const int nc = net_->num_coords();
  Eigen::MatrixXd Mc = Eigen::MatrixXd::Zero(nc, nc);
  for (int i = 0; i < net_->num_nodes(); ++i) Mc(i, i) = params_[static_cast<size_t>(net_->nodes[static_cast<size_t>(i)].inertia)];
  node_mass_.noalias() = T_.transpose() * Mc * T_;
}

void Assembly::ComputeMass(const double* q, Eigen::MatrixXd& Mq) const {
  Mq = node_mass_;
  if (!has_config_mass_) return;
  // The configuration-dependent masses (a pendulum's, a flow's) on top of the constant node
  // inertias: each element's local mass mapped through its own rows of T (a few coordinates;
  // the simulator asks for this at every right-hand side).
  thread_local Eigen::VectorXd zero, zz;
  thread_local Eigen::MatrixXd Tl;
  zero.setZero(nq());
  zz.setZero(nz());
  for (size_t e = 0; e < net_->elements.size(); ++e) {
    const Element& el = *net_->elements[e];
    if (!el.HasMass()) continue;
    ElementState s;
    Gather(static_cast<int>(e), 0.0, q, zero.data(), zz.data(), s);
    LocalMatrix M = LocalMatrix::Zero(el.num_local(), el.num_local());
    el.AddMass(s, M);
    Tl.setZero(el.num_local(), nq());
    for (int i = 0; i < el.num_local(); ++i) {
      const int ci = net_->LocalCoord(static_cast<int>(e), i);
      if (ci != kGround) Tl.row(i) = T_.row(ci);
    }
    Mq.noalias() += Tl.transpose() * M * Tl;
  }
}

Assembly::Tangent Assembly::ComputeTangent(double t, const double* q, const double* qd, const double* z, bool linearize,
                                           const std::vector<LinearizationContext>* ctx,
                                           const std::vector<char>* include, bool node_inertia) const {
  const int nc = net_->num_coords();
  const int ns = nz();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nc, nc), C = K, M = K;
  Eigen::MatrixXd Kz = Eigen::MatrixXd::Zero(nc, ns), Zp = Eigen::MatrixXd::Zero(ns, nc), Zv = Zp;
  Eigen::MatrixXd Zz = Eigen::MatrixXd::Zero(ns, ns);
  if (node_inertia) {
    for (int i = 0; i < net_->num_nodes(); ++i) M(i, i) = params_[static_cast<size_t>(net_->nodes[static_cast<size_t>(i)].inertia)];
  }
  ElementState s;
  ElementTangent et;
  LinearizationContext none;
  for (size_t e = 0; e < net_->elements.size(); ++e) {
    if (include && !(*include)[e]) continue;
    const Element& el = *net_->elements[e];
    Gather(static_cast<int>(e), t, q, qd, z, s);
    if (linearize) {
      el.Linearize(s, ctx ? (*ctx)[e] : none, et);
    } else {
      el.ComputeTangent(s, et);
      if (el.HasMass()) el.AddMass(s, et.M);
    }
    const int n = el.num_local();
    const int fs = net_->first_state(static_cast<int>(e));
    for (int i = 0; i < n; ++i) {
      const int ci = net_->LocalCoord(static_cast<int>(e), i);
      if (ci == kGround) continue;
      for (int j = 0; j < n; ++j) {
        const int cj = net_->LocalCoord(static_cast<int>(e), j);
        if (cj == kGround) continue;
        K(ci, cj) += et.K(i, j);
        C(ci, cj) += et.C(i, j);
        M(ci, cj) += et.M(i, j);
      }
      for (int k = 0; k < el.NumStates(); ++k) {
        Kz(ci, fs + k) += et.Kz(i, k);
        Zp(fs + k, ci) += et.Zp(k, i);
        Zv(fs + k, ci) += et.Zv(k, i);
      }
    }
    for (int k = 0; k < el.NumStates(); ++k)
      for (int l = 0; l < el.NumStates(); ++l) Zz(fs + k, fs + l) += et.Zz(k, l);
  }
  Tangent out;
  out.M = T_.transpose() * M * T_;
  out.K = T_.transpose() * K * T_;
  out.C = T_.transpose() * C * T_;
  out.Kz = T_.transpose() * Kz;
  out.Zp = Zp * T_;
  out.Zv = Zv * T_;
  out.Zz = Zz;
  return out;
}

void Assembly::ComputeSteadyState() {
  const int n = nq(), ns = nz(), nf = static_cast<int>(free_speeds_.cols());
  q0_.setZero(n);
  z0_.setZero(ns);
  Eigen::VectorXd zeroqd = Eigen::VectorXd::Zero(n);
  // The free mean speeds (free_speeds_ coordinates) start with every part they turn at twice
  // the speed of the guess (a converter's pump side at SR 0.5, where its capacity has a slope).
  const Eigen::VectorXd mean_w_guess = mean_w_;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(nf);
  if (nf > 0) a = (T_ * free_speeds_).completeOrthogonalDecomposition().solve(mean_w_guess);
  Eigen::VectorXd fq(n), zd(ns);
  // The steady state balances the forces and holds still the states whose rates it can change
  // (a fluid lag's (tau - z) / tau_f; not a speed controller's integrator, whose rate is the
  // speed error): r = [fq; z'] = 0 over q0, z0 and the free mean speeds.
  auto residual = [&](const Eigen::VectorXd& speeds, Eigen::VectorXd& r) {
    mean_w_ = mean_w_guess + T_ * (free_speeds_ * speeds);
    ComputeForces(0.0, q0_.data(), zeroqd.data(), z0_.data(), op_.mean_torque_Nm, fq, zd, /*mean_only=*/true);
    r.resize(n + ns);
    r << fq, zd;
  };
  // The Jacobian over [q0; z0; free speeds]; the free speeds' columns by central differences of
  // the residual (elements read the mean speed too: friction tables, a controller's reference).
  auto jacobian = [&](Eigen::MatrixXd& J) {
    const Tangent tan = ComputeTangent(0.0, q0_.data(), zeroqd.data(), z0_.data(), /*linearize=*/false);
    J.resize(n + ns, n + ns + nf);
    J.leftCols(n + ns) << -tan.K, -tan.Kz, tan.Zp, tan.Zz;
    Eigen::VectorXd rp, rm;
    for (int j = 0; j < nf; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(a[j]));
      Eigen::VectorXd ap = a, am = a;
      ap[j] += h;
      am[j] -= h;
      residual(ap, rp);
      residual(am, rm);
      J.col(n + ns + j) = (rp - rm) / (2 * h);
    }
    mean_w_ = mean_w_guess + T_ * (free_speeds_ * a);  // back at a (the differences moved it)
    return tan;
  };
  // Row weights: forces as they are; a state row weighed by its own time constant (1/|dz'/dz|)
  // so every row reads as a torque; a state row nothing can move (an integrator) left out.
  Eigen::MatrixXd J;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n + ns);
  Eigen::VectorXd r;
  residual(a, r);
  {
    const Tangent tan = jacobian(J);
    for (int i = 0; i < ns; ++i) {
      const double d = std::abs(tan.Zz(i, i));
      w[n + i] = J.row(n + i).norm() == 0 ? 0.0 : d > 0 ? 1.0 / d : 1.0;
    }
  }
  // Force scale for the convergence test: the mean torque and the largest steady element
  // torque (e.g. bearing losses at speed).
  const double scale = std::max({1.0, std::abs(op_.mean_torque_Nm), r.head(n).cwiseAbs().maxCoeff()});
  auto converged = [&](double tol) { return w.cwiseProduct(r).cwiseAbs().maxCoeff() <= tol * scale; };
  if (converged(1e-12)) return;
  std::vector<int> gaps;  // elements with a flat part (a lash's gap), for the passes below
  for (size_t e = 0; e < net_->elements.size(); ++e) {
    if (net_->elements[e]->HasGap()) gaps.push_back(static_cast<int>(e));
  }
  // Newton from the present point with the laws steady_branch_ selects; true when converged.
  // With gaps, a step that no halving lets lower the residual ends it (stalled on a flat part:
  // the passes below take over); without, it goes on as it always has.
  bool j_current = true;  // J is the Jacobian at the present point (computed above for the weights)
  auto newton = [&]() {
    residual(a, r);
    if (converged(1e-12)) return true;
    for (int it = 0; it < 60; ++it) {
      if (!j_current) jacobian(J);
      j_current = false;
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(w.asDiagonal() * J);
      cod.setThreshold(1e-12);
      const Eigen::VectorXd dx = cod.solve(-(w.asDiagonal() * r));
      // Damped step: halve until the residual decreases (piecewise-linear elements).
      const Eigen::VectorXd q_old = q0_, z_old = z0_, a_old = a;
      const double r_old = w.cwiseProduct(r).norm();
      double step = 1.0;
      bool lowered = false;
      for (int h = 0; h < 20 && !lowered; ++h) {
        q0_ = q_old + step * dx.head(n);
        z0_ = z_old + step * dx.segment(n, ns);
        a = a_old + step * dx.tail(nf);
        residual(a, r);
        lowered = w.cwiseProduct(r).norm() < r_old;
        if (!lowered) step *= 0.5;
      }
      if (converged(1e-10)) return true;
      if (!lowered && !gaps.empty()) return false;
    }
    return false;
  };
  if (newton()) return;
  // Elements with a gap (a lash carrying a mean torque) stop Newton where their law is flat. Solve
  // with every gap closed (springs), then with each one's branch on the side its angle took
  // extended across its gap (the engaged state exactly, when it carries torque), then exactly
  // from there (a lash that carries none, held inside its gap by a parallel path, returns to it).
  if (!gaps.empty()) {
    const Eigen::VectorXd q_start = q0_, z_start = z0_, a_start = a;
    q0_.setZero(n);
    z0_.setZero(ns);
    a = Eigen::VectorXd::Zero(nf);
    if (nf > 0) a = (T_ * free_speeds_).completeOrthogonalDecomposition().solve(mean_w_guess);
    steady_branch_.assign(net_->elements.size(), 0);
    for (int e : gaps) steady_branch_[static_cast<size_t>(e)] = 2;
    bool ok = newton();
    if (ok) {
      for (int e : gaps) {
        ElementState st;
        Gather(e, 0.0, q0_.data(), zeroqd.data(), z0_.data(), st);
        const double rel = st.phi.size() >= 2 ? st.phi[0] - st.phi[1] : 0.0;
        steady_branch_[static_cast<size_t>(e)] = rel > 0 ? 1 : rel < 0 ? -1 : 0;
      }
      ok = newton();
    }
    steady_branch_.clear();
    if (ok && newton()) return;
    q0_ = q_start, z0_ = z_start, a = a_start;  // report the first attempt's residual
    residual(a, r);
  }
  std::string clutch;
  for (const auto& e : net_->elements) {
    const StickSlipLaw* law = e->AsStickSlip();
    if (law && clutch.empty() && (law->OneWay() || !law->Engaged(params_.data(), 0.0) || clutches_fix_all_)) {
      clutch = fmt::format(" ({} '{}' carries no torque in the steady state: {}; start with the torques balanced, e.g. ramp a "
                           "source up from zero)", e->type(), e->name(),
                           law->OneWay()        ? "a freewheel's torque is the simulation's constraint torque"
                           : clutches_fix_all_ ? "held, the clutches would fix every coordinate, so the steady state leaves them free"
                                               : "it is disengaged at t = 0");
    }
  }
  throw ComputationError(fmt::format(
      "{}: no steady state at {:.6g} rpm with {:.6g} Nm mean torque: the torques do not balance (residual {:.3g} Nm); "
      "a speed controller or a ground element must absorb the mean torque{}",
      net_->source_file, op_.speed_rad_s * 60.0 / (2 * kPi), op_.mean_torque_Nm,
      w.cwiseProduct(r).cwiseAbs().maxCoeff(), clutch));
}

double Assembly::SensorValue(int sensor, double t, const double* q, const double* qd, const double* z) const {
  const Sensor& sn = net_->sensors[static_cast<size_t>(sensor)];
  if (sn.kind == Sensor::Kind::Speed) {
    Eigen::Map<const Eigen::VectorXd> qdv(qd, nq());
    return mean_w_[sn.node] + T_.row(sn.node).dot(qdv);
  }
  double tau = 0;
  ElementState s;
  for (int e : sn.elements) {
    Gather(e, t, q, qd, z, s);
    tau += net_->elements[static_cast<size_t>(e)]->CarriedTorque(s);
  }
  return tau;
}

Eigen::RowVectorXd Assembly::SensorRow(int sensor, const std::vector<LinearizationContext>* ctx) const {
  const Sensor& sn = net_->sensors[static_cast<size_t>(sensor)];
  const int n = nq(), ns = nz();
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 * n + ns);
  if (sn.kind == Sensor::Kind::Speed) {
    row.segment(n, n) = T_.row(sn.node);
    return row;
  }
  Eigen::VectorXd zeroqd = Eigen::VectorXd::Zero(n);
  ElementState s;
  ElementTangent et;
  LinearizationContext none;
  for (int e : sn.elements) {
    const Element& el = *net_->elements[static_cast<size_t>(e)];
    Gather(e, 0.0, q0_.data(), zeroqd.data(), z0_.data(), s);
    el.Linearize(s, ctx ? (*ctx)[static_cast<size_t>(e)] : none, et);
    // Carried torque: force on port 1 (or minus the force on port 0 for one-port elements).
    const int k = el.num_ports() >= 2 ? 1 : 0;
    const double sign = el.num_ports() >= 2 ? 1.0 : -1.0;
    for (int i = 0; i < el.num_local(); ++i) {
      const int c = net_->LocalCoord(e, i);
      if (c == kGround) continue;
      row.segment(0, n) += -sign * et.K(k, i) * T_.row(c);
      row.segment(n, n) += -sign * et.C(k, i) * T_.row(c);
    }
    for (int j = 0; j < el.NumStates(); ++j) row[2 * n + net_->first_state(e) + j] += -sign * et.Kz(k, j);
  }
  return row;
}

Eigen::VectorXd Assembly::InputVector() const {
  if (net_->excitation_node < 0) return Eigen::VectorXd::Zero(nq());
  return T_.row(net_->excitation_node).transpose();
}

Eigen::RowVectorXd Assembly::RelativeSpeedRow(int e) const {
  const Element& el = *net_->elements[static_cast<size_t>(e)];
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nq());
  if (el.num_ports() < 2) return row;
  const int a = el.ports()[0], b = el.ports()[1];
  if (a != kGround) row += T_.row(a);
  if (b != kGround) row -= T_.row(b);
  return row;
}

}  // namespace ttfit::models
