// A network with parameter values at an operating point: the constraint elimination
// theta = T q, the mean motion, the steady state, and the assembled equations of motion
//   M(q) q'' = T^T f(t, T q, w_mean + T q', z) + T^T e_exc u(t),   z' = g(...)
// in perturbation coordinates q (angles relative to the mean motion). Both the linear
// analysis and the time simulation evaluate the network through this one class.
#pragma once

#include "models/element.hpp"
#include "models/network.hpp"

#include <Eigen/Dense>

#include <vector>

namespace ttfit::models {

struct OperatingPoint {
  double speed_rad_s = 0;      // mean speed of the network's speed node
  double mean_torque_Nm = 0;   // mean torque applied at the excitation node
  double amplitude_Nm = 0;     // dynamic torque amplitude per tone (for describing functions)
  bool clutch_open = false;    // a lock-up clutch (lockup_clutch) holds only when false
};

class Assembly {
 public:
  // Throws ModelError for invalid parameter values and ComputationError when the operating
  // point has no steady state.
  Assembly(const Network& net, std::vector<double> params, const OperatingPoint& op);

  // Whether an engaged stick-slip clutch is held rigid here (Constraint::HeldStickSlip): the
  // linear analysis and the steady state take it stuck.
  bool holds_clutches() const { return holds_clutches_; }
  // The same network with those clutches free to slip (the coordinates of the time simulation,
  // which switches their modes itself), at this assembly's mean motion and steady state: every
  // node's angle and speed as here, so a simulation starts with the clutches stuck, carrying
  // the torques they carry here.
  Assembly WithClutchesFree() const;

  const Network& network() const { return *net_; }
  const std::vector<double>& params() const { return params_; }
  const OperatingPoint& operating_point() const { return op_; }
  int nq() const { return static_cast<int>(T_.cols()); }
  int nz() const { return net_->num_states(); }
  int num_coords() const { return net_->num_coords(); }

  const Eigen::MatrixXd& T() const { return T_; }                 // coords x nq
  // The coordinates q whose coordinate values T q are closest to `values` (one per network
  // coordinate), and in `*misfit` how far they stay, relative: max |T q - values| / (1 + max
  // |values|), with the worst coordinate in `*worst`. A misfit above ~1e-9 means the values
  // contradict the constraints (gears, pinned nodes, held clutches).
  Eigen::VectorXd ToCoordinates(const Eigen::VectorXd& values, double* misfit, int* worst = nullptr) const;
  // Mean speed per coordinate (rad/s): the speed node at the operating speed, every node linked
  // to it alike, and the nodes behind an element that does not share a mean speed (a torque
  // converter's pump side) at the speed their torque balance gives.
  const Eigen::VectorXd& mean_speed() const { return mean_w_; }
  const Eigen::VectorXd& q0() const { return q0_; }                // steady-state perturbation
  const Eigen::VectorXd& z0() const { return z0_; }
  bool has_configuration_mass() const { return has_config_mass_; }

  // Each element that offers `signal` (Element::SignalNames), with its value at the steady state
  // (q0, no perturbation speed, z0): e.g. a torque converter's "speed_ratio".
  std::vector<std::pair<std::string, double>> SteadySignal(const std::string& signal) const;

  // Element e's local state from q, q', z (perturbation coordinates).
  void Gather(int e, double t, const double* q, const double* qd, const double* z, ElementState& s) const;

  // Generalised forces T^T f (plus the excitation torque u) and the state derivatives.
  void ComputeForces(double t, const double* q, const double* qd, const double* z, double u, Eigen::VectorXd& fq,
                     Eigen::VectorXd& zdot, bool mean_only = false) const;
  // Mass matrix in q (constant unless an element has configuration-dependent mass).
  void ComputeMass(const double* q, Eigen::MatrixXd& Mq) const;
  const Eigen::MatrixXd& constant_mass() const { return M0_; }

  // Tangent matrices in q about (q, q', z): Kq = -d fq/dq, Cq = -d fq/dq', Kzq = -d fq/dz,
  // Zq = d z'/dq, Zvq = d z'/dq', Zz = d z'/dz. Uses each element's Linearize() with ctx.
  struct Tangent {
    Eigen::MatrixXd M, K, C, Kz, Zp, Zv, Zz;
  };
  // `include` (one flag per element, may be null) restricts the sum to some elements, and
  // `node_inertia` = false leaves out the nodes' own inertias (to add partial tangents).
  Tangent ComputeTangent(double t, const double* q, const double* qd, const double* z, bool linearize,
                         const std::vector<LinearizationContext>* ctx = nullptr,
                         const std::vector<char>* include = nullptr, bool node_inertia = true) const;

  // Sensor value (SI: N m, rad/s) and its linear row over x = [q; q'; z] at the steady state.
  double SensorValue(int sensor, double t, const double* q, const double* qd, const double* z) const;
  // `ctx` (one per element, may be null) feeds amplitude-dependent sensor elements.
  Eigen::RowVectorXd SensorRow(int sensor, const std::vector<LinearizationContext>* ctx = nullptr) const;

  // Input vector of the excitation in q (T^T e_exc); zero vector if there is no excitation.
  Eigen::VectorXd InputVector() const;

  // Relative speed (port 0 - port 1) of element e in terms of q' (a row over q').
  Eigen::RowVectorXd RelativeSpeedRow(int e) const;

 private:
  void ComputeTransform();
  void ComputeNodeMass();  // node_mass_ from T_ and the node inertias
  void ComputeMeanMotion();
  void ComputeSteadyState();
  // Throws ComputationError where a held clutch would carry more torque at the steady state than
  // it holds (it would slip: no steady state at one speed on both sides).
  void CheckHeldClutches() const;

  const Network* net_;
  std::vector<double> params_;
  OperatingPoint op_;
  Eigen::MatrixXd T_;
  Eigen::VectorXd mean_w_;
  // per element, ElementState::steady_branch during the steady-state solver's passes (empty: 0)
  std::vector<int> steady_branch_;
  Eigen::MatrixXd free_speeds_;  // q-space directions of the mean speeds the steady state finds
  Eigen::VectorXd q0_, z0_;
  Eigen::MatrixXd M0_;
  Eigen::MatrixXd node_mass_;  // T^T diag(node inertias) T: the mass without configuration-dependent parts
  bool has_config_mass_ = false;
  bool clutches_free_ = false;   // HeldStickSlip constraints left out (WithClutchesFree)
  bool holds_clutches_ = false;  // one of them applied
  bool clutches_fix_all_ = false;  // left free because held they would fix every coordinate
};

}  // namespace ttfit::models
