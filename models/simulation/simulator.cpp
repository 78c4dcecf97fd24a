// CVODE (BDF, Newton, dense direct solver, element-assembled Jacobian) or fixed-step RK4 time
// simulation of an Assembly. State x = [q; q'; z]:
//   dq/dt = q',   M(q) q'' = fq(t, q, q', z) + T^T e_exc u(t),   dz/dt = zdot(t, q, q', z)
// Jacobian (from Assembly::ComputeTangent, linearize = false; dM/dq ignored):
//   [[0, I, 0], [-M^-1 K, -M^-1 C, -M^-1 Kz], [Zp, Zv, Zz]].
#include "models/simulation/simulator.hpp"

#include "models/error.hpp"
#include "models/units.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <fmt/core.h>
#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <memory>
#include <stdexcept>
#include <type_traits>

namespace ttfit::models {
namespace {

// ---- RAII for the SUNDIALS handles ----------------------------------------------------
struct ContextDeleter {
  void operator()(std::remove_pointer_t<SUNContext>* c) const {
    SUNContext ctx = c;
    SUNContext_Free(&ctx);
  }
};
struct VectorDeleter {
  void operator()(std::remove_pointer_t<N_Vector>* v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(std::remove_pointer_t<SUNMatrix>* m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(std::remove_pointer_t<SUNLinearSolver>* s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;

std::string FlagName(long flag) {
  char* s = CVodeGetReturnFlagName(flag);
  std::string out = s ? s : fmt::format("flag {}", flag);
  std::free(s);
  return out;
}

void Check(int flag, const char* call) {
  if (flag < 0) throw ComputationError(fmt::format("CVODE: {} failed with {} ({})", call, FlagName(flag), flag));
}

template <class T>
T Checked(T p, const char* call) {
  if (!p) throw ComputationError(fmt::format("SUNDIALS: {} returned null (out of memory?)", call));
  return p;
}

// One sampled signal, resolved once per Run.
struct Probe {
  enum class Kind { Sensor, NodePhi, NodeW, CoordPhi, CoordW, RelPhi, RelW, Tau, ElementSignal, State };
  Kind kind = Kind::Sensor;
  int index = -1;     // sensor, coordinate, element or state
  double scale = 1;   // rad/s -> rpm for *_rpm
  std::string field;  // element-specific signal name
};

}  // namespace

struct Simulator::Impl {
  std::unique_ptr<Assembly> own;  // the given assembly with its held clutches free (holds_clutches)
  const Assembly* a;
  SimulationOptions opt;
  int n = 0, nz = 0, N = 0;
  // Declaration order = reverse destruction order: the context outlives everything.
  ContextPtr ctx;
  VectorPtr y, atol, ele, ewt;
  MatrixPtr J;
  SolverPtr ls;
  CvodePtr mem;
  bool initialized = false;  // CVodeInit done
  bool roots_initialized = false;  // CVodeRootInit done
  double t = 0;
  bool last_adaptive = false;  // the last Run() integrated with CVODE

  // Scratch (no allocation in the callbacks for constant mass).
  Eigen::VectorXd fq, zdot;
  Eigen::MatrixXd Minv, Mq;
  Eigen::LLT<Eigen::MatrixXd> llt;
  const std::function<double(double)>* u = nullptr;
  std::exception_ptr error;
  std::string last_message;
  std::vector<int> q_coord;  // representative coordinate of each q (its independent coordinate)

  // Hot-path tables (the RHS is Assembly::ComputeForces unrolled over these: no virtual
  // num_local()/NumStates() calls, no LocalCoord look-ups, no products with an identity T).
  struct ElementRec {
    const Element* el = nullptr;
    int n = 0, ns = 0, fs = 0;
    int coord[kMaxLocal] = {};
    bool switched = false;  // a stick-slip element: its torque comes from its mode (switches)
  };
  std::vector<ElementRec> recs;
  bool t_identity = false;
  int exc = -1;
  Eigen::VectorXd phi_c, w_c, f_c;
  ElementState es;
  LocalVector lf, lzd;
  // Stick-slip elements (StickSlipLaw): their modes, kept here and switched at state events.
  struct Switch {
    int element = -1;
    const StickSlipLaw* law = nullptr;
    int c0 = kGround, c1 = kGround;  // the ports' coordinates
    Eigen::RowVectorXd g;            // w_rel = dm + g q'
    double dm = 0;                   // mean relative speed
    int mode = 0;                    // kSlideForward / kSlideBackward / kStuck / kFree
    double lambda = 0;               // stuck: the constraint torque on port 0 (N m)
  };
  static constexpr int kStuck = 0, kSlideForward = 1, kSlideBackward = -1, kFree = 2;  // Modelica's mode codes
  std::vector<Switch> sw;
  std::vector<int> stuck;            // indices into sw of the stuck ones
  std::vector<int> switch_of;        // per element: its index into sw, or -1
  Eigen::MatrixXd Gs, MiGt, Ss;      // rows of the stuck ones, M^-1 G^T, G M^-1 G^T
  Eigen::VectorXd lam, xd_scratch;
  std::vector<double> corners;       // elements' event times, sorted
  long events = 0;                   // mode switches and corner restarts of the last Run()
  std::vector<double> event_times;   // the state events' times (roots) of the last Run()
  bool modes_valid = false;          // the modes belong to the state in y (false after a reset)
  double modes_time = NAN;           // when SelectModes last chose them
  // Fixed-step path.
  double rho = -1;  // spectral radius of the Jacobian at the steady state (< 0: not computed)
  Eigen::VectorXd k1, k2, k3, k4, xtmp;
  long fixed_rhs = 0;

  explicit Impl(const Assembly& as, const SimulationOptions& o) : a(&as), opt(o) {
    if (as.holds_clutches()) {  // the simulation switches the clutches' modes: its coordinates let them slip
      own = std::make_unique<Assembly>(as.WithClutchesFree());
      a = own.get();
    }
    n = a->nq();
    nz = a->nz();
    N = 2 * n + nz;
    if (!(opt.rtol > 0) || !(opt.rtol < 1) || !(opt.atol_angle >= 0) || !(opt.atol_speed >= 0) || !(opt.atol_state >= 0)) {
      throw std::invalid_argument(fmt::format(
          "simulation: rtol must be in (0, 1) and absolute tolerances >= 0 (0: the rule) (rtol {}, atol angle {}, speed {}, state {})",
          opt.rtol, opt.atol_angle, opt.atol_speed, opt.atol_state));
    }
    if (opt.max_steps <= 0) throw std::invalid_argument(fmt::format("simulation: max_steps must be > 0 (got {})", opt.max_steps));
    SUNContext c = nullptr;
    Check(SUNContext_Create(nullptr, &c), "SUNContext_Create");
    ctx.reset(c);
    y.reset(Checked(N_VNew_Serial(N, ctx.get()), "N_VNew_Serial"));
    atol.reset(Checked(N_VNew_Serial(N, ctx.get()), "N_VNew_Serial"));
    ele.reset(Checked(N_VNew_Serial(N, ctx.get()), "N_VNew_Serial"));
    ewt.reset(Checked(N_VNew_Serial(N, ctx.get()), "N_VNew_Serial"));
    double* at = N_VGetArrayPointer(atol.get());
    const std::vector<double> tol = StateTolerances(*a, opt);
    std::copy(tol.begin(), tol.end(), at);
    N_VConst(0.0, y.get());
    J.reset(Checked(SUNDenseMatrix(N, N, ctx.get()), "SUNDenseMatrix"));
    ls.reset(Checked(SUNLinSol_Dense(y.get(), J.get(), ctx.get()), "SUNLinSol_Dense"));
    mem.reset(Checked(CVodeCreate(CV_BDF, ctx.get()), "CVodeCreate"));
    Check(CVodeSetErrHandlerFn(mem.get(), &Impl::ErrHandler, this), "CVodeSetErrHandlerFn");

    fq.setZero(n);
    zdot.setZero(nz);
    if (!a->has_configuration_mass()) {
      llt.compute(a->constant_mass());
      if (llt.info() != Eigen::Success) throw ComputationError(fmt::format("{}: the mass matrix is not positive definite", a->network().source_file));
      Minv = llt.solve(Eigen::MatrixXd::Identity(n, n));
    }
    const Network& net = a->network();
    for (size_t e = 0; e < net.elements.size(); ++e) {
      ElementRec r;
      r.el = net.elements[e].get();
      r.n = r.el->num_local();
      r.ns = r.el->NumStates();
      r.fs = net.first_state(static_cast<int>(e));
      for (int i = 0; i < r.n; ++i) r.coord[i] = net.LocalCoord(static_cast<int>(e), i);
      r.switched = r.el->AsStickSlip() != nullptr;
      recs.push_back(r);
      for (double te : r.el->EventTimes(a->params().data())) corners.push_back(te);
    }
    std::sort(corners.begin(), corners.end());
    corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
    t_identity = a->T().rows() == n && a->T().isIdentity(0.0);
    exc = net.excitation_node;
    phi_c.setZero(a->num_coords());
    w_c.setZero(a->num_coords());
    f_c.setZero(a->num_coords());
    es.p = a->params().data();
    k1.setZero(N), k2.setZero(N), k3.setZero(N), k4.setZero(N), xtmp.setZero(N);
    // Representative coordinate of q_j: a coordinate whose row of T is the unit vector e_j.
    const Eigen::MatrixXd& T = a->T();
    q_coord.assign(static_cast<size_t>(n), -1);
    for (int c = 0; c < T.rows(); ++c) {
      for (int j = 0; j < n; ++j) {
        if (q_coord[static_cast<size_t>(j)] < 0 && T(c, j) == 1.0 && T.row(c).cwiseAbs().sum() == 1.0) q_coord[static_cast<size_t>(j)] = c;
      }
    }
    BuildSwitches();
  }

  void BuildSwitches() {
    const Network& net = a->network();
    const Eigen::MatrixXd& T = a->T();
    switch_of.assign(recs.size(), -1);
    for (size_t e = 0; e < recs.size(); ++e) {
      if (!recs[e].switched) continue;
      Switch x;
      x.element = static_cast<int>(e);
      x.law = recs[e].el->AsStickSlip();
      x.c0 = recs[e].coord[0];
      x.c1 = recs[e].coord[1];
      x.g = Eigen::RowVectorXd::Zero(n);
      if (x.c0 != kGround) x.g += T.row(x.c0), x.dm += a->mean_speed()[x.c0];
      if (x.c1 != kGround) x.g -= T.row(x.c1), x.dm -= a->mean_speed()[x.c1];
      if (x.g.cwiseAbs().maxCoeff() == 0.0) {
        throw ModelError(fmt::format("{}: {} '{}' joins nodes that already turn as one (gears or pins): it could never slip",
                                     net.source_file, recs[e].el->type(), recs[e].el->name()));
      }
      switch_of[e] = static_cast<int>(sw.size());
      sw.push_back(std::move(x));
    }
    xd_scratch.setZero(N);
  }

  static void ErrHandler(int, const char* module, const char* function, char* msg, void* data) {
    static_cast<Impl*>(data)->last_message = fmt::format("{}: {}", function ? function : "", msg ? msg : "");
  }

  // x' = f(t, x); returns false when the state or its derivative is not finite.
  bool Evaluate(double tt, const double* x, double* xd) {
    for (int i = 0; i < N; ++i)
      if (!std::isfinite(x[i])) return false;
    const double* q = x;
    const double* v = x + n;
    const double* z = x + 2 * n;
    const double uu = u ? (*u)(tt) : 0.0;
    ComputeForcesFast(tt, q, v, z, uu);
    Eigen::Map<Eigen::VectorXd> qd(xd, n), acc(xd + n, n), zd(xd + 2 * n, nz);
    qd = Eigen::Map<const Eigen::VectorXd>(v, n);
    if (a->has_configuration_mass()) {
      a->ComputeMass(q, Mq);
      llt.compute(Mq);
      if (llt.info() != Eigen::Success) return false;
      acc = fq;
      llt.solveInPlace(acc);
    } else {
      acc.noalias() = Minv * fq;
    }
    if (!stuck.empty()) {
      // The stuck elements' constraint torques: G acc = 0 with acc = M^-1 (fq + G^T lambda).
      StuckMatrices();
      lam = Ss.ldlt().solve(-(Gs * acc));
      acc.noalias() += MiGt * lam;
      for (size_t k = 0; k < stuck.size(); ++k) sw[static_cast<size_t>(stuck[k])].lambda = lam[static_cast<Eigen::Index>(k)];
    }
    zd = zdot;
    for (int i = 0; i < N; ++i) {
      // NaN from a finite state is the model's doing (a source or law returned NaN): retrying
      // with smaller steps cannot help, so it is an error. Inf may be overflow from a too-large
      // trial step: recoverable.
      if (std::isnan(xd[i])) {
        throw ComputationError(fmt::format("{}: the equations of motion gave NaN at t = {:.9g} s in the derivative of {} (x[{}]) "
                                           "from a finite state (an element, source or excitation torque returned NaN)",
                                           a->network().source_file, tt, StateName(i), i));
      }
      if (!std::isfinite(xd[i])) return false;
    }
    return true;
  }

  // Same result as Assembly::ComputeForces(t, q, v, z, u, fq, zdot) (mean_only = false).
  void ComputeForcesFast(double tt, const double* q, const double* v, const double* z, double uu) {
    const Eigen::VectorXd& mw = a->mean_speed();
    if (t_identity) {
      phi_c = Eigen::Map<const Eigen::VectorXd>(q, n);
      w_c = mw + Eigen::Map<const Eigen::VectorXd>(v, n);
    } else {
      phi_c.noalias() = a->T() * Eigen::Map<const Eigen::VectorXd>(q, n);
      w_c = mw;
      w_c.noalias() += a->T() * Eigen::Map<const Eigen::VectorXd>(v, n);
    }
    f_c.setZero();
    zdot.setZero(nz);
    es.t = tt;
    es.mean_only = false;
    for (const ElementRec& r : recs) {
      if (r.switched) continue;  // below, from its mode
      es.phi.resize(r.n);
      es.w.resize(r.n);
      es.mean_w.resize(r.n);
      for (int i = 0; i < r.n; ++i) {
        const int c = r.coord[i];
        if (c == kGround) {
          es.phi[i] = es.w[i] = es.mean_w[i] = 0;
        } else {
          es.phi[i] = phi_c[c];
          es.w[i] = w_c[c];
          es.mean_w[i] = mw[c];
        }
      }
      es.z.resize(r.ns);
      for (int i = 0; i < r.ns; ++i) es.z[i] = z[r.fs + i];
      lf.setZero(r.n);
      lzd.setZero(r.ns);
      r.el->AddForces(es, lf, lzd);
      for (int i = 0; i < r.n; ++i)
        if (r.coord[i] != kGround) f_c[r.coord[i]] += lf[i];
      for (int i = 0; i < r.ns; ++i) zdot[r.fs + i] = lzd[i];
    }
    for (const Switch& x : sw) {
      if (x.mode != kSlideForward && x.mode != kSlideBackward) continue;
      const double w = (x.c0 == kGround ? 0.0 : w_c[x.c0]) - (x.c1 == kGround ? 0.0 : w_c[x.c1]);
      const double tau = x.mode * x.law->SlidingTorque(es.p, tt, w);
      if (x.c0 != kGround) f_c[x.c0] -= tau;
      if (x.c1 != kGround) f_c[x.c1] += tau;
    }
    if (exc >= 0) f_c[exc] += uu;
    if (t_identity) {
      fq = f_c;
    } else {
      fq.noalias() = a->T().transpose() * f_c;
    }
  }

  // Gs, MiGt = M^-1 Gs^T and Ss = Gs M^-1 Gs^T of the stuck elements (the mass factored in llt
  // when it depends on the configuration, else Minv).
  void StuckMatrices() {
    const Eigen::Index m = static_cast<Eigen::Index>(stuck.size());
    Gs.resize(m, n);
    for (Eigen::Index k = 0; k < m; ++k) Gs.row(k) = sw[static_cast<size_t>(stuck[static_cast<size_t>(k)])].g;
    if (a->has_configuration_mass()) {
      MiGt = llt.solve(Gs.transpose());
    } else {
      MiGt.noalias() = Minv * Gs.transpose();
    }
    Ss.noalias() = Gs * MiGt;
  }

  double RelativeSpeed(const Switch& x, const double* v) const {
    return x.dm + x.g.dot(Eigen::Map<const Eigen::VectorXd>(v, n));
  }

  // The excess of a stuck element's constraint torque over its break-away torques (> 0: it
  // breaks away that way): forward (w_rel would grow positive) and backward; -inf where it never
  // slides that way (a freewheel backwards).
  struct Excess {
    double up = -INFINITY, down = -INFINITY;
  };
  Excess BreakAwayExcess(const Switch& w, double tt) const {
    const double up = w.law->BreakAwayTorque(es.p, tt, +1), down = w.law->BreakAwayTorque(es.p, tt, -1);
    return {std::isfinite(up) ? -w.lambda - up : -INFINITY, std::isfinite(down) ? w.lambda - down : -INFINITY};
  }

  // Three root functions per stick-slip element (kRootsPerSwitch), by its mode, each crossing
  // zero where the mode ends: sliding d: d w_rel + a margin (the slip stops); stuck: the two break-away
  // excesses, negated (the constraint torque reaches a break-away torque); and for a two-way
  // clutch in every mode its engagement margin (it engages or lets go). A root that does not
  // apply is 1.
  static constexpr int kRootsPerSwitch = 3;
  static constexpr double kSlipStopMargin = 10;  // also SelectModes' w_rel = 0 (in SpeedTolerance)
  bool Roots(double tt, const double* x, double* gout) {
    if (!Evaluate(tt, x, xd_scratch.data())) return false;
    for (size_t i = 0; i < sw.size(); ++i) {
      const Switch& w = sw[i];
      double r0 = 1, r1 = 1, r2 = 1;
      if (w.mode == kSlideForward || w.mode == kSlideBackward) {
        // the slip stops where w_rel passes zero by kSlipStopMargin speed tolerances: a slide starts at
        // w_rel = 0 exactly (SelectModes projects it there), so noise at round-off cannot stop it
        r0 = w.mode * RelativeSpeed(w, x + n) + kSlipStopMargin * SpeedTolerance(opt);
      } else if (w.mode == kStuck) {
        const Excess e = BreakAwayExcess(w, tt);
        if (std::isfinite(e.up)) r0 = -e.up;
        if (std::isfinite(e.down)) r1 = -e.down;
      }
      if (!w.law->OneWay()) r2 = w.law->EngagementMargin(es.p, tt);
      gout[kRootsPerSwitch * i] = r0;
      gout[kRootsPerSwitch * i + 1] = r1;
      gout[kRootsPerSwitch * i + 2] = r2;
    }
    return true;
  }

  static int RootFn(sunrealtype tt, N_Vector yv, sunrealtype* gout, void* data) {
    auto* im = static_cast<Impl*>(data);
    try {
      return im->Roots(tt, N_VGetArrayPointer(yv), gout) ? 0 : 1;
    } catch (...) {
      im->error = std::current_exception();
      return -1;
    }
  }

  // The modes at time tt from the state in y: at the start of a run (modes_valid false), at a
  // corner, or at a root (`stopped` flags each element whose slip just stopped, `broke` each
  // whose constraint torque just reached a break-away torque). An engaged element is taken as
  // stuck where it was stuck, where its slip just stopped, or where it is at w_rel = 0 (to
  // 10 speed tolerances) at the start of a run or as it engages; a sliding one keeps sliding (its own
  // root stops it). The speeds are projected onto those candidates' w_rel = 0 (momentum kept).
  // Of the stuck set, the element furthest beyond its break-away torques slides the way the
  // torque drives it (from w_rel = 0) and the rest are solved again.
  void SelectModes(double tt, const std::vector<char>* stopped, const std::vector<char>* broke) {
    double* x = N_VGetArrayPointer(y.get());
    const double* p = es.p;
    const double tol_w = kSlipStopMargin * SpeedTolerance(opt);
    const Network& net = a->network();
    for (size_t i = 0; i < sw.size(); ++i) {
      Switch& w = sw[i];
      const double wr = RelativeSpeed(w, x + n);
      const bool was_free = !modes_valid || w.mode == kFree;
      if (!w.law->OneWay() && !w.law->Engaged(p, tt)) {
        w.mode = kFree;
      } else if ((modes_valid && w.mode == kStuck) || (stopped && (*stopped)[i]) || (was_free && std::abs(wr) <= tol_w)) {
        w.mode = kStuck;
      } else if (w.law->OneWay() && wr < -tol_w) {  // a slide ends tol_w past zero: within it, still sliding
        throw ComputationError(fmt::format("{}: one_way_clutch '{}' has w_rel = {:.6g} rad/s < 0 at t = {:.9g} s: its freewheel "
                                           "cannot turn backwards (start port 0 at or above port 1's speed)",
                                           net.source_file, recs[static_cast<size_t>(w.element)].el->name(), wr, tt));
      } else if (was_free || std::abs(wr) > tol_w) {
        w.mode = wr > 0 ? kSlideForward : kSlideBackward;
      }  // else: a sliding element at w_rel = 0 keeps its direction (its root decides)
    }
    modes_valid = true;
    const auto collect = [&] {
      stuck.clear();
      for (size_t i = 0; i < sw.size(); ++i)
        if (sw[i].mode == kStuck) stuck.push_back(static_cast<int>(i));
      if (a->has_configuration_mass()) {
        a->ComputeMass(x, Mq);
        llt.compute(Mq);
      }
    };
    const auto refresh = [&] {
      if (!Evaluate(tt, x, xd_scratch.data())) {
        throw ComputationError(fmt::format("{}: the equations of motion are not finite at t = {:.9g} s", net.source_file, tt));
      }
    };
    // Every candidate for stuck is first brought to w_rel = 0 (momentum kept): one the loop below
    // releases then starts its slide from zero exactly, on the right side of its stop root.
    const auto project = [&] {
      StuckMatrices();
      Eigen::Map<Eigen::VectorXd> v(x + n, n);
      Eigen::VectorXd target(static_cast<Eigen::Index>(stuck.size()));
      for (size_t k = 0; k < stuck.size(); ++k) target[static_cast<Eigen::Index>(k)] = -sw[static_cast<size_t>(stuck[k])].dm;
      v -= MiGt * Ss.fullPivLu().solve(Gs * v - target);
    };
    collect();
    if (!stuck.empty()) project();
    for (size_t guard = 0; guard <= sw.size(); ++guard) {
      collect();
      if (stuck.empty()) break;
      StuckMatrices();
      if (Eigen::FullPivLU<Eigen::MatrixXd>(Ss).rank() < Ss.rows()) {
        throw ComputationError(fmt::format("{}: at t = {:.9g} s the stuck clutches hold a closed loop (their constraints are dependent): "
                                           "the torques they carry are not determined", net.source_file, tt));
      }
      refresh();  // the constraint torques of this set
      int worst = -1, dir = 0;
      double worst_excess = -INFINITY;
      for (int k : stuck) {
        const Switch& w = sw[static_cast<size_t>(k)];
        const Excess e = BreakAwayExcess(w, tt);
        // Where this element's break-away root just fired, a torque at its limit (to round-off)
        // breaks away: the root lies just past the crossing.
        const double tol = broke && (*broke)[static_cast<size_t>(k)] ? 1e-12 * (std::abs(w.lambda) + 1.0) : 0.0;
        if (!(e.up > -tol || e.down > -tol)) continue;
        const double ex = std::max(e.up, e.down) / (std::abs(w.lambda) + 1e-300);
        if (ex > worst_excess) worst = k, worst_excess = ex, dir = e.up >= e.down ? kSlideForward : kSlideBackward;
      }
      if (worst < 0) break;
      sw[static_cast<size_t>(worst)].mode = dir;
    }
    collect();
    modes_time = tt;
    if (stuck.empty()) return;
    refresh();  // the final stuck set's constraint torques (its speeds were projected above)
  }

  // Dense Jacobian of x' = f(t, x) into Jd (N x N); false if not finite / singular mass.
  bool FillJacobian(double tt, const double* x, Eigen::Ref<Eigen::MatrixXd> Jd) {
    const Assembly::Tangent tan = a->ComputeTangent(tt, x, x + n, x + 2 * n, /*linearize=*/false);
    Jd.setZero();
    Jd.block(0, n, n, n).setIdentity();
    if (a->has_configuration_mass()) {
      llt.compute(tan.M);
      if (llt.info() != Eigen::Success) return false;
      Jd.block(n, 0, n, n) = -llt.solve(tan.K);
      Jd.block(n, n, n, n) = -llt.solve(tan.C);
      if (nz) Jd.block(n, 2 * n, n, nz) = -llt.solve(tan.Kz);
    } else {
      Jd.block(n, 0, n, n).noalias() = -Minv * tan.K;
      Jd.block(n, n, n, n).noalias() = -Minv * tan.C;
      if (nz) Jd.block(n, 2 * n, n, nz).noalias() = -Minv * tan.Kz;
    }
    if (!stuck.empty()) {
      // acc = (I - M^-1 G^T S^-1 G) M^-1 f with the stuck elements' constraints.
      StuckMatrices();
      const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n) - MiGt * Ss.ldlt().solve(Gs);
      Jd.block(n, 0, n, N) = P * Jd.block(n, 0, n, N);
    }
    if (nz) {
      Jd.block(2 * n, 0, nz, n) = tan.Zp;
      Jd.block(2 * n, n, nz, n) = tan.Zv;
      Jd.block(2 * n, 2 * n, nz, nz) = tan.Zz;
    }
    return Jd.allFinite();
  }

  // Spectral radius of the Jacobian at the operating point's steady state (tanh friction stuck:
  // its stiffest). +inf when it cannot be computed.
  double SpectralRadius() {
    if (rho >= 0) return rho;
    Eigen::VectorXd x0(N);
    x0 << a->q0(), Eigen::VectorXd::Zero(n), a->z0();
    Eigen::MatrixXd Jd(N, N);
    rho = INFINITY;
    try {
      if (FillJacobian(0.0, x0.data(), Jd)) {
        Eigen::EigenSolver<Eigen::MatrixXd> es_(Jd, false);
        if (es_.info() == Eigen::Success) rho = es_.eigenvalues().cwiseAbs().maxCoeff();
      }
    } catch (const std::exception&) {
      rho = INFINITY;
    }
    return rho;
  }

  static int Rhs(sunrealtype tt, N_Vector yv, N_Vector ydot, void* data) {
    auto* im = static_cast<Impl*>(data);
    try {
      return im->Evaluate(tt, N_VGetArrayPointer(yv), N_VGetArrayPointer(ydot)) ? 0 : 1;  // +1: recoverable
    } catch (...) {
      im->error = std::current_exception();
      return -1;
    }
  }

  static int Jac(sunrealtype tt, N_Vector yv, N_Vector, SUNMatrix Jm, void* data, N_Vector, N_Vector, N_Vector) {
    auto* im = static_cast<Impl*>(data);
    try {
      Eigen::Map<Eigen::MatrixXd> Jd(SUNDenseMatrix_Data(Jm), im->N, im->N);
      return im->FillJacobian(tt, N_VGetArrayPointer(yv), Jd) ? 0 : 1;
    } catch (...) {
      im->error = std::current_exception();
      return -1;
    }
  }

  // Human-readable name and owner of state component i.
  std::string StateName(int i) const {
    const Network& net = a->network();
    if (i < 2 * n) {
      const int j = i < n ? i : i - n;
      const int c = q_coord[static_cast<size_t>(j)];
      const std::string what = i < n ? "angle" : "speed";
      if (c < 0) return fmt::format("{} of generalised coordinate q{}", what, j);
      const std::string owner = c < net.num_nodes() ? fmt::format("node '{}'", net.CoordName(c))
                                                    : fmt::format("extra dof '{}'", net.CoordName(c));
      return fmt::format("{} of {}", what, owner);
    }
    const int k = i - 2 * n;
    for (size_t e = 0; e < net.elements.size(); ++e) {
      const int f = net.first_state(static_cast<int>(e));
      const int ns = net.elements[e]->NumStates();
      if (k >= f && k < f + ns) {
        const auto names = net.elements[e]->StateNames();
        return fmt::format("state '{}' of element '{}'",
                           static_cast<size_t>(k - f) < names.size() ? names[static_cast<size_t>(k - f)] : std::string("z"),
                           net.elements[e]->name());
      }
    }
    return fmt::format("state z{}", k);
  }

  [[noreturn]] void Fail(int flag, double tout) {
    double tcur = t;
    CVodeGetCurrentTime(mem.get(), &tcur);
    int worst = -1;
    double worst_val = -1;
    const bool have_err = CVodeGetEstLocalErrors(mem.get(), ele.get()) == CV_SUCCESS &&
                          CVodeGetErrWeights(mem.get(), ewt.get()) == CV_SUCCESS;
    if (have_err) {
      const double* e = N_VGetArrayPointer(ele.get());
      const double* w = N_VGetArrayPointer(ewt.get());
      for (int i = 0; i < N; ++i) {
        const double v = std::isfinite(e[i] * w[i]) ? std::abs(e[i] * w[i]) : INFINITY;
        if (v > worst_val) {
          worst_val = v;
          worst = i;
        }
      }
    }
    std::string where;
    if (worst_val <= 0 || worst < 0) {
      // No error estimate (e.g. failure in the first step): name the largest weighted state.
      const double* x = N_VGetArrayPointer(y.get());
      const double* at = N_VGetArrayPointer(atol.get());
      worst = 0;
      worst_val = -1;
      for (int i = 0; i < N; ++i) {
        const double v = std::isfinite(x[i]) ? std::abs(x[i]) / at[i] : INFINITY;
        if (v > worst_val) {
          worst_val = v;
          worst = i;
        }
      }
      where = fmt::format("largest weighted state: {} (x[{}])", StateName(worst), worst);
    } else {
      where = fmt::format("largest weighted local error {:.3g} in {} (x[{}])", worst_val, StateName(worst), worst);
    }
    throw ComputationError(fmt::format("{}: simulation failed at t = {:.9g} s (integrating to {:.9g} s): CVODE {} ({}){}; {}",
                                       a->network().source_file, tcur, tout, FlagName(flag), flag,
                                       last_message.empty() ? "" : ": " + last_message, where));
  }

  void Start() {
    if (!initialized) {
      Check(CVodeInit(mem.get(), &Impl::Rhs, t, y.get()), "CVodeInit");
      Check(CVodeSetUserData(mem.get(), this), "CVodeSetUserData");
      Check(CVodeSetLinearSolver(mem.get(), ls.get(), J.get()), "CVodeSetLinearSolver");
      Check(CVodeSetJacFn(mem.get(), &Impl::Jac), "CVodeSetJacFn");
      Check(CVodeSVtolerances(mem.get(), opt.rtol, atol.get()), "CVodeSVtolerances");
      if (opt.max_step_s > 0) Check(CVodeSetMaxStep(mem.get(), opt.max_step_s), "CVodeSetMaxStep");
      initialized = true;
    } else {
      Check(CVodeReInit(mem.get(), t, y.get()), "CVodeReInit");
    }
  }

  // Fixed-step classical RK4 through the output times (each interval cut into equal steps
  // <= hmax). False when the state went non-finite (left in y, at time t).
  bool RunFixed(std::span<const double> times, double hmax, const std::vector<Probe>& probes, SimulationResult& res) {
    double* xp = N_VGetArrayPointer(y.get());
    Eigen::Map<Eigen::VectorXd> x(xp, N);
    long rhs = 0, steps = 0;
    const auto f = [&](double tt, const Eigen::VectorXd& xin, Eigen::VectorXd& out) {
      ++rhs;
      return Evaluate(tt, xin.data(), out.data());
    };
    Eigen::VectorXd& xv = xtmp;  // working copy of the state
    xv = x;
    Eigen::VectorXd xs(N);
    for (size_t i = 0; i < times.size(); ++i) {
      const double t0 = t, t1 = times[i];
      if (t1 > t0) {
        const long m = std::max(1L, static_cast<long>(std::ceil((t1 - t0) / hmax * (1 - 1e-12))));
        const double h = (t1 - t0) / static_cast<double>(m);
        for (long s = 0; s < m; ++s) {
          const double ts = t0 + static_cast<double>(s) * h;
          if (!f(ts, xv, k1)) return x = xv, t = ts, false;
          xs = xv + (0.5 * h) * k1;
          if (!f(ts + 0.5 * h, xs, k2)) return x = xv, t = ts, false;
          xs = xv + (0.5 * h) * k2;
          if (!f(ts + 0.5 * h, xs, k3)) return x = xv, t = ts, false;
          xs = xv + h * k3;
          if (!f(ts + h, xs, k4)) return x = xv, t = ts, false;
          xv += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
          ++steps;
          if (steps > opt.max_steps) {
            x = xv;
            t = ts + h;
            throw ComputationError(fmt::format("{}: fixed-step simulation exceeded max_steps = {} at t = {:.9g} s",
                                               a->network().source_file, opt.max_steps, t));
          }
        }
        t = t1;
      }
      x = xv;
      res.time_s.push_back(t1);
      for (size_t k = 0; k < probes.size(); ++k) res.values[k].push_back(Sample(probes[k], xp));
    }
    res.steps = steps;
    res.rhs_evaluations = rhs;
    res.jacobian_evaluations = 0;
    return true;
  }

  // Auto takes the fixed step only where the steady-state spectral radius bounds the whole run:
  // no element that stiffens away from the steady state (lash contact, staged-spring knees and
  // stops) and no configuration-dependent mass (pendulums). Speed sources prescribe motion
  // (left to BDF as well).
  bool SmoothForFixedStep() const {
    if (a->has_configuration_mass() || !sw.empty()) return false;
    return std::all_of(recs.begin(), recs.end(), [](const ElementRec& r) { return r.el->SmoothForFixedStep(); });
  }

  [[noreturn]] void FailFixed() const {
    const double* x = N_VGetArrayPointer(y.get());
    int worst = 0;
    double big = -1;
    const double* at = N_VGetArrayPointer(atol.get());
    for (int i = 0; i < N; ++i) {
      const double v = std::isfinite(x[i]) ? std::abs(x[i]) / at[i] : INFINITY;
      if (v > big) big = v, worst = i;
    }
    throw ComputationError(fmt::format("{}: fixed-step RK4 simulation went non-finite after t = {:.9g} s (largest weighted state: {}, x[{}]); "
                                       "the step is too long for the model (use the BDF integrator)",
                                       a->network().source_file, t, StateName(worst), worst));
  }

  bool CornerWithin(double lo, double hi) const {
    const auto it = std::upper_bound(corners.begin(), corners.end(), lo);
    return it != corners.end() && *it < hi;
  }

  // CVODE through the output times with state events: it stops at every corner of the elements'
  // time signals and at every root of the stick-slip elements' mode functions (Roots), selects
  // the modes there (SelectModes) and restarts (CVodeReInit: a new BDF history after the jump).
  template <class SampleFn>
  void RunWithEvents(std::span<const double> output_times, const SampleFn& sample, SimulationResult& res) {
    last_adaptive = true;
    events = 0;
    event_times.clear();
    if (!(modes_valid && modes_time == t)) SelectModes(t, nullptr, nullptr);  // Run() may have chosen them just now
    Start();
    const int nsw = static_cast<int>(sw.size());
    if (nsw > 0 && !roots_initialized) {
      Check(CVodeRootInit(mem.get(), kRootsPerSwitch * nsw, &Impl::RootFn), "CVodeRootInit");
      Check(CVodeSetNoInactiveRootWarn(mem.get()), "CVodeSetNoInactiveRootWarn");
      roots_initialized = true;
    }
    long steps_done = 0, rhs_done = 0, jac_done = 0;
    const auto accumulate = [&]() {
      long v = 0;
      CVodeGetNumSteps(mem.get(), &v), steps_done += v;
      CVodeGetNumRhsEvals(mem.get(), &v), rhs_done += v;
      CVodeGetNumJacEvals(mem.get(), &v), jac_done += v;
    };
    const auto restart = [&](const std::vector<char>* stopped, const std::vector<char>* broke) {
      accumulate();
      ++events;
      SelectModes(t, stopped, broke);
      Check(CVodeReInit(mem.get(), t, y.get()), "CVodeReInit");
    };
    std::vector<int> found(static_cast<size_t>(kRootsPerSwitch * nsw));
    std::vector<char> stopped(static_cast<size_t>(nsw)), broke(static_cast<size_t>(nsw));
    const double t_end = output_times.back();
    size_t ci = 0;
    double same_time = NAN;
    int same_count = 0;
    for (const double tout : output_times) {
      const double eps = 1e-12 * std::max(1.0, std::abs(tout));
      while (tout > t + eps) {
        while (ci < corners.size() && corners[ci] <= t + eps) ++ci;
        const bool corner = ci < corners.size() && corners[ci] < t_end - eps;
        const double stop = corner ? corners[ci] : t_end;
        const double target = std::min(tout, stop);
        Check(CVodeSetStopTime(mem.get(), stop), "CVodeSetStopTime");
        long now = 0;
        CVodeGetNumSteps(mem.get(), &now);
        if (steps_done + now >= opt.max_steps) {  // every restart starts a segment: the budget is the run's
          throw ComputationError(fmt::format("{}: simulation exceeded max_steps = {} at t = {:.9g} s ({} restarts at events)",
                                             a->network().source_file, opt.max_steps, t, events));
        }
        Check(CVodeSetMaxNumSteps(mem.get(), opt.max_steps - steps_done - now), "CVodeSetMaxNumSteps");
        double tret = t;
        const int flag = CVode(mem.get(), target, y.get(), &tret, CV_NORMAL);
        if (error) std::rethrow_exception(error);
        if (flag < 0) Fail(flag, target);
        if (flag == CV_ROOT_RETURN) {
          t = tret;
          Check(CVodeGetRootInfo(mem.get(), found.data()), "CVodeGetRootInfo");
          for (int i = 0; i < nsw; ++i) {
            const size_t k = static_cast<size_t>(kRootsPerSwitch * i);
            const bool sliding = sw[static_cast<size_t>(i)].mode == kSlideForward || sw[static_cast<size_t>(i)].mode == kSlideBackward;
            stopped[static_cast<size_t>(i)] = sliding && found[k] != 0;
            broke[static_cast<size_t>(i)] = sw[static_cast<size_t>(i)].mode == kStuck && (found[k] != 0 || found[k + 1] != 0);
          }
          event_times.push_back(t);
          if (std::abs(t - same_time) <= 1e-12 * std::max(1.0, std::abs(t))) {
            if (++same_count > 100) {
              throw ComputationError(fmt::format("{}: the clutches switch modes more than 100 times at t = {:.9g} s (chattering: "
                                                 "no consistent stuck/sliding set)", a->network().source_file, t));
            }
          } else {
            same_time = t, same_count = 0;
          }
          restart(&stopped, &broke);
          continue;
        }
        t = target;
        if (corner && target == stop) {
          restart(nullptr, nullptr);
          ++ci;
        }
      }
      sample(tout);
    }
    accumulate();
    res.steps = steps_done;
    res.rhs_evaluations = rhs_done;
    res.jacobian_evaluations = jac_done;
    res.events = events;
    res.event_times = event_times;
  }

  std::vector<Probe> Resolve(const std::vector<std::string>& signals) const;
  double Sample(const Probe& p, const double* x) const;
};

std::vector<Probe> Simulator::Impl::Resolve(const std::vector<std::string>& signals) const {
  const Network& net = a->network();
  std::vector<Probe> out;
  for (const auto& name : signals) {
    Probe p;  // a sensor unless found as something else below
    if (auto s = net.FindSensor(name)) {
      p.index = *s;
      out.push_back(p);
      continue;
    }
    const auto dot = name.find('.');
    bool ok = false;
    if (dot != std::string::npos) {
      const std::string head = name.substr(0, dot);
      std::string field = name.substr(dot + 1);
      if (field.size() > 4 && field.ends_with("_rpm")) {
        const std::string base = field.substr(0, field.size() - 4);
        if (base == "w" || base == "w_rel") {
          field = base;
          p.scale = 60.0 / (2.0 * kPi);
        }
      }
      if (auto nd = net.FindNode(head)) {
        p.index = *nd;
        if (field == "phi" && p.scale == 1.0) p.kind = Probe::Kind::NodePhi, ok = true;
        if (field == "w") p.kind = Probe::Kind::NodeW, ok = true;
      } else if (auto e = net.FindElement(head)) {
        const Element& el = *net.elements[static_cast<size_t>(*e)];
        p.index = *e;
        if (el.num_ports() >= 2 && field == "phi_rel" && p.scale == 1.0) p.kind = Probe::Kind::RelPhi, ok = true;
        if (el.num_ports() >= 2 && field == "w_rel") p.kind = Probe::Kind::RelW, ok = true;
        if (field == "tau" && p.scale == 1.0) p.kind = Probe::Kind::Tau, ok = true;
        if (!ok && p.scale == 1.0) {
          const auto extra = el.ExtraDofNames();
          for (int k = 0; k < el.NumExtraDofs() && !ok; ++k) {
            const std::string dn = static_cast<size_t>(k) < extra.size() ? extra[static_cast<size_t>(k)] : "dof";
            if (field == dn) p.kind = Probe::Kind::CoordPhi, p.index = net.first_extra(*e) + k, ok = true;
            if (field == dn + "_w") p.kind = Probe::Kind::CoordW, p.index = net.first_extra(*e) + k, ok = true;
          }
          const auto states = el.StateNames();
          for (int k = 0; k < el.NumStates() && !ok; ++k) {
            if (static_cast<size_t>(k) < states.size() && field == states[static_cast<size_t>(k)]) {
              p.kind = Probe::Kind::State, p.index = net.first_state(*e) + k, ok = true;
            }
          }
          for (const auto& sn : el.SignalNames()) {
            if (!ok && field == sn) p.kind = Probe::Kind::ElementSignal, p.field = sn, ok = true;
          }
        }
      }
    }
    if (!ok) {
      const auto avail = AvailableSignals(net);
      throw std::invalid_argument(fmt::format("{}: unknown signal '{}' (available: {})", net.source_file, name, fmt::join(avail, ", ")));
    }
    out.push_back(p);
  }
  return out;
}

double Simulator::Impl::Sample(const Probe& p, const double* x) const {
  const Network& net = a->network();
  const Eigen::MatrixXd& T = a->T();
  const Eigen::VectorXd& mw = a->mean_speed();
  Eigen::Map<const Eigen::VectorXd> q(x, n), v(x + n, n);
  auto abs_phi = [&](int c) { return c == kGround ? 0.0 : mw[c] * t + T.row(c).dot(q); };
  auto abs_w = [&](int c) { return c == kGround ? 0.0 : mw[c] + T.row(c).dot(v); };
  switch (p.kind) {
    case Probe::Kind::Sensor:
      return a->SensorValue(p.index, t, x, x + n, x + 2 * n);
    case Probe::Kind::NodePhi:
    case Probe::Kind::CoordPhi:
      return abs_phi(p.index);
    case Probe::Kind::NodeW:
    case Probe::Kind::CoordW:
      return p.scale * abs_w(p.index);
    case Probe::Kind::RelPhi: {
      const auto& ports = net.elements[static_cast<size_t>(p.index)]->ports();
      return abs_phi(ports[0]) - abs_phi(ports[1]);
    }
    case Probe::Kind::RelW: {
      const auto& ports = net.elements[static_cast<size_t>(p.index)]->ports();
      return p.scale * (abs_w(ports[0]) - abs_w(ports[1]));
    }
    case Probe::Kind::Tau:
    case Probe::Kind::ElementSignal: {
      const int si = switch_of[static_cast<size_t>(p.index)];
      if (si >= 0 && (p.kind == Probe::Kind::Tau || p.field == "mode")) {
        // A stick-slip element's torque and mode are the simulation's (lambda refreshed at t).
        const Switch& w = sw[static_cast<size_t>(si)];
        if (p.kind != Probe::Kind::Tau) return w.mode;
        if (w.mode == kStuck) return -w.lambda;
        if (w.mode == kFree) return 0.0;
        return w.mode * w.law->SlidingTorque(a->params().data(), t, RelativeSpeed(w, x + n));
      }
      ElementState s;
      a->Gather(p.index, t, x, x + n, x + 2 * n, s);
      const Element& el = *net.elements[static_cast<size_t>(p.index)];
      return p.kind == Probe::Kind::Tau ? el.CarriedTorque(s) : el.Signal(p.field, s);
    }
    case Probe::Kind::State:
      return x[2 * n + p.index];
  }
  return 0.0;
}

Simulator::Simulator(const Assembly& assembly, const SimulationOptions& options) : impl_(new Impl(assembly, options)) {
  ResetToSteadyState();
}

Simulator::~Simulator() { delete impl_; }

double Simulator::time() const { return impl_->t; }

const Assembly& Simulator::assembly() const { return *impl_->a; }

bool Simulator::LastRunAdaptive() const { return impl_->last_adaptive; }

void Simulator::SetMaxSteps(long max_steps) {
  if (max_steps <= 0) throw std::invalid_argument(fmt::format("simulation: max_steps must be > 0 (got {})", max_steps));
  impl_->opt.max_steps = max_steps;
}

long Simulator::max_steps() const { return impl_->opt.max_steps; }

std::vector<double> Simulator::State() const {
  const double* x = N_VGetArrayPointer(impl_->y.get());
  return std::vector<double>(x, x + impl_->N);
}

void Simulator::SetState(std::span<const double> x, double time_s) {
  Impl& im = *impl_;
  if (static_cast<int>(x.size()) != im.N) {
    throw std::invalid_argument(fmt::format("simulation: SetState: {} values for a state of size {}", x.size(), im.N));
  }
  if (!std::isfinite(time_s)) throw std::invalid_argument("simulation: SetState: the time must be finite");
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw std::invalid_argument(fmt::format("simulation: SetState: x[{}] ({}) is not finite", i, im.StateName(static_cast<int>(i))));
    }
  }
  std::copy(x.begin(), x.end(), N_VGetArrayPointer(im.y.get()));
  im.t = time_s;
  im.modes_valid = false;
}

void Simulator::ResetToSteadyState() {
  Impl& im = *impl_;
  double* x = N_VGetArrayPointer(im.y.get());
  for (int i = 0; i < im.n; ++i) x[i] = im.a->q0()[i], x[im.n + i] = 0.0;
  for (int i = 0; i < im.nz; ++i) x[2 * im.n + i] = im.a->z0()[i];
  im.t = 0;
  im.modes_valid = false;
}

void Simulator::ResetToInitialConditions() {
  Impl& im = *impl_;
  const Network& net = im.a->network();
  const int nc = net.num_coords();
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(nc), w = Eigen::VectorXd::Zero(nc);
  for (int i = 0; i < net.num_nodes(); ++i) {
    theta[i] = net.nodes[static_cast<size_t>(i)].initial_angle;
    w[i] = net.nodes[static_cast<size_t>(i)].initial_speed;
  }
  w -= im.a->mean_speed();
  const auto solve = [&](const Eigen::VectorXd& target, const char* what, const char* unit) {
    double misfit = 0;
    int worst = 0;
    Eigen::VectorXd sol = im.a->ToCoordinates(target, &misfit, &worst);
    if (misfit > 1e-9) {
      const double err = std::abs((im.a->T() * sol - target)[worst]);
      throw ModelError(fmt::format("{}: initial {} of node '{}' ({}) contradicts the constraints (gears, pinned): off by {:.6g} {}",
                                   net.source_file, what, net.CoordName(worst),
                                   worst < net.num_nodes() ? net.nodes[static_cast<size_t>(worst)].source : std::string("extra dof"), err,
                                   unit));
    }
    return sol;
  };
  const Eigen::VectorXd q = solve(theta, "angle", "rad"), v = solve(w, "speed", "rad/s");
  double* x = N_VGetArrayPointer(im.y.get());
  for (int i = 0; i < im.n; ++i) x[i] = q[i], x[im.n + i] = v[i];
  for (int i = 0; i < im.nz; ++i) x[2 * im.n + i] = 0.0;
  im.t = 0;
  im.modes_valid = false;
}

SimulationResult Simulator::Run(std::span<const double> output_times, const std::vector<std::string>& signals,
                                const std::function<double(double)>& u) {
  Impl& im = *impl_;
  SimulationResult res;
  res.names = signals;
  const std::vector<Probe> probes = im.Resolve(signals);
  res.values.assign(signals.size(), {});
  for (auto& v : res.values) v.reserve(output_times.size());
  res.time_s.reserve(output_times.size());
  if (output_times.empty()) return res;
  const double eps = 1e-12 * std::max(1.0, std::abs(im.t));
  for (size_t i = 0; i < output_times.size(); ++i) {
    const double ti = output_times[i];
    if (!std::isfinite(ti) || ti < im.t - eps || (i > 0 && !(ti > output_times[i - 1]))) {
      throw std::invalid_argument(fmt::format("simulation: output time [{}] = {} must be finite, increasing and >= the current time {}",
                                              i, ti, im.t));
    }
  }
  im.u = u ? &u : nullptr;
  im.error = nullptr;
  im.last_message.clear();
  struct ClearU {
    Impl& im;
    ~ClearU() { im.u = nullptr; }
  } clear_u{im};

  if (!im.sw.empty() && !im.modes_valid) im.SelectModes(im.t, nullptr, nullptr);  // sampled without integrating
  // the constraint torques at each sample, only where a stuck clutch's torque is sampled
  const bool samples_lambda = std::any_of(probes.begin(), probes.end(), [&](const Probe& p) {
    return p.kind == Probe::Kind::Tau && im.switch_of[static_cast<size_t>(p.index)] >= 0;
  });
  const auto sample = [&](double tt) {
    res.time_s.push_back(tt);
    const double* x = N_VGetArrayPointer(im.y.get());
    if (samples_lambda && !im.stuck.empty()) im.Evaluate(tt, x, im.xd_scratch.data());
    for (size_t k = 0; k < probes.size(); ++k) res.values[k].push_back(im.Sample(probes[k], x));
  };
  const double t_end = output_times.back();
  const bool integrate = t_end > im.t + eps;
  if (integrate && im.opt.integrator != Integrator::Default && im.opt.integrator != Integrator::Bdf) {
    const Integrator how = im.opt.integrator;
    const double rho = im.SpectralRadius();
    double hmax = std::isfinite(rho) && rho > 0 ? im.opt.fixed_step_stability / rho : INFINITY;
    if (im.opt.max_step_s > 0) hmax = std::min(hmax, im.opt.max_step_s);
    if (im.opt.fixed_step_max_s > 0) hmax = std::min(hmax, im.opt.fixed_step_max_s);
    // Sub-steps per output interval (the stretch before the first output excluded).
    long worst = 0;
    for (size_t i = 1; i < output_times.size(); ++i) {
      worst = std::max(worst, static_cast<long>(std::ceil((output_times[i] - output_times[i - 1]) / hmax * (1 - 1e-12))));
    }
    const bool fixed = how == Integrator::FixedRk4 ? std::isfinite(hmax)
                                                    : std::isfinite(hmax) && output_times.size() > 1 &&
                                                          worst <= im.opt.fixed_step_max_substeps && im.SmoothForFixedStep();
    if (how == Integrator::FixedRk4 && !im.sw.empty()) {
      throw ComputationError(fmt::format("{}: fixed-step RK4 cannot switch a clutch's stick-slip modes (state events): use the BDF integrator",
                                         im.a->network().source_file));
    }
    if (how == Integrator::FixedRk4 && !fixed) {
      throw ComputationError(fmt::format("{}: fixed-step RK4 needs a finite step bound (spectral radius {}, max_step_s {})",
                                         im.a->network().source_file, rho, im.opt.max_step_s));
    }
    if (fixed) {
      const double t_start = im.t;
      double* xs = N_VGetArrayPointer(im.y.get());
      const Eigen::VectorXd x_start = Eigen::Map<const Eigen::VectorXd>(xs, im.N);
      if (im.RunFixed(output_times, hmax, probes, res)) {
        im.last_adaptive = false;
        return res;
      }
      if (how == Integrator::FixedRk4) im.FailFixed();
      // Auto: the fixed step went unstable (a stiffening element); redo the run with BDF.
      Eigen::Map<Eigen::VectorXd>(xs, im.N) = x_start;
      im.t = t_start;
      res.time_s.clear();
      for (auto& v : res.values) v.clear();
    }
  }
  if (integrate && (!im.sw.empty() || im.CornerWithin(im.t + eps, t_end - eps))) {
    im.RunWithEvents(output_times, sample, res);
    return res;
  }
  if (integrate) {
    im.last_adaptive = true;
    im.Start();
    Check(CVodeSetStopTime(im.mem.get(), t_end), "CVodeSetStopTime");
  }
  long steps = 0;
  for (const double tout : output_times) {
    if (tout > im.t + eps) {
      const long remaining = im.opt.max_steps - steps;
      Check(CVodeSetMaxNumSteps(im.mem.get(), std::max(1L, remaining)), "CVodeSetMaxNumSteps");
      double tret = im.t;
      const int flag = CVode(im.mem.get(), tout, im.y.get(), &tret, CV_NORMAL);
      if (im.error) std::rethrow_exception(im.error);
      if (flag < 0) im.Fail(flag, tout);
      CVodeGetNumSteps(im.mem.get(), &steps);
      im.t = tout;
    }
    sample(tout);
  }
  if (integrate) {
    CVodeGetNumSteps(im.mem.get(), &res.steps);
    CVodeGetNumRhsEvals(im.mem.get(), &res.rhs_evaluations);
    CVodeGetNumJacEvals(im.mem.get(), &res.jacobian_evaluations);
  }
  return res;
}

double SpeedTolerance(const SimulationOptions& options) {
  return options.atol_speed > 0 ? options.atol_speed : options.rtol * kSpeedScale_rad_s;
}

std::vector<double> StateTolerances(const Assembly& assembly, const SimulationOptions& options) {
  const int n = assembly.nq();
  const double angle = options.atol_angle > 0 ? options.atol_angle : options.rtol * kAngleScale_rad;
  std::vector<double> t(static_cast<size_t>(n), angle);
  t.resize(static_cast<size_t>(2 * n), SpeedTolerance(options));
  t.resize(static_cast<size_t>(2 * n + assembly.nz()), options.atol_state);
  const Network& net = assembly.network();
  for (size_t e = 0; e < net.elements.size() && !(options.atol_state > 0); ++e) {
    const Element& el = *net.elements[e];
    const std::vector<double> scales = el.StateScales();
    if (scales.size() != static_cast<size_t>(el.NumStates())) {
      throw std::logic_error(fmt::format("element '{}': {} state scales for {} states", el.name(), scales.size(), el.NumStates()));
    }
    const size_t first = static_cast<size_t>(2 * n + net.first_state(static_cast<int>(e)));
    for (size_t j = 0; j < scales.size(); ++j) t[first + j] = options.rtol * scales[j];
  }
  return t;
}

std::vector<std::string> AvailableSignals(const Network& net) {
  std::vector<std::string> out;
  for (const auto& s : net.sensors) out.push_back(s.name);
  for (const auto& nd : net.nodes) {
    out.push_back(nd.name + ".phi");
    out.push_back(nd.name + ".w");
    out.push_back(nd.name + ".w_rpm");
  }
  for (const auto& e : net.elements) {
    if (e->num_ports() >= 2) {
      out.push_back(e->name() + ".phi_rel");
      out.push_back(e->name() + ".w_rel");
      out.push_back(e->name() + ".w_rel_rpm");
    }
    out.push_back(e->name() + ".tau");
    const auto extra = e->ExtraDofNames();
    for (int k = 0; k < e->NumExtraDofs(); ++k) {
      const std::string dn = static_cast<size_t>(k) < extra.size() ? extra[static_cast<size_t>(k)] : "dof";
      out.push_back(e->name() + "." + dn);
      out.push_back(e->name() + "." + dn + "_w");
    }
    for (const auto& s : e->StateNames()) out.push_back(e->name() + "." + s);
    for (const auto& s : e->SignalNames()) out.push_back(e->name() + "." + s);
  }
  return out;
}

}  // namespace ttfit::models
