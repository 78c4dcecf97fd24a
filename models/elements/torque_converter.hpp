// Hydrodynamic torque converter with the clutch open, capacity-factor model (dissertation
// chapter 4, eqs. 4.1-4.3; docs/model_format.md "torque_converter"). Two ports, pump and
// turbine; the stator is held to ground by its one-way clutch, so the element may put a net
// torque (the stator reaction) into the network. With SR = w_t / w_p:
//   tau_p = C(SR) w_p^2,  C = 1 / K(SR)^2           (K = w_p / sqrt(tau_p), the capacity factor)
//   tau_t = TR'(SR) tau_p, TR' = max(TR(SR), 1)      (the one-way clutch freewheels at the
//                                                    coupling point, where TR falls to 1)
// K(SR) and TR(SR) are tables over SR in [0, 1). C is interpolated through the knots' 1/K^2 and
// C(1) = 0 (no torque at equal speeds), TR through its knots, both by monotone cubic Hermite
// interpolation (C1 between the first knot and SR = 1: the linearisation on a knot is the slope
// the simulation sees), held constant outside the knots (TR above its last, C below its first:
// a kink there, and at the coupling point where TR is clipped at 1).
// Above SR = 1 (overrun: the turbine drives the pump) the converter is a fluid coupling run
// backwards: tau_p = tau_t = -C(1 / SR) w_t^2. The pump sees -tau_p, the turbine +tau_t.
// With `lag` (the fluid's time constant tau_f) both torques follow their steady values through
// first-order lags (two states): d tau / dt = (tau_static - tau) / tau_f.
// The pump and the turbine do not share a mean speed: the steady state finds the pump side's
// speed from the torque balance (models/assembly.hpp).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class TorqueConverter : public Element {
 public:
  TorqueConverter(std::string name, int pump, int turbine, ScalarOrTable capacity, ScalarOrTable torque_ratio,
                  int lag_index);
  std::string type() const override { return "torque_converter"; }
  int NumStates() const override { return lag_ >= 0 ? 2 : 0; }
  std::vector<std::string> StateNames() const override {
    return lag_ >= 0 ? std::vector<std::string>{"pump_torque", "turbine_torque"} : std::vector<std::string>{};
  }
  std::vector<double> StateScales() const override { return std::vector<double>(static_cast<size_t>(NumStates()), kTorqueScale_Nm); }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  bool SharesMeanSpeed() const override { return false; }
  std::vector<std::string> SignalNames() const override {
    return {"speed_ratio", "pump_torque", "turbine_torque", "stator_torque"};
  }
  double Signal(const std::string& name, const ElementState& s) const override;

  // Steady (unlagged) pump and turbine torques at pump speed wp and turbine speed wt (rad/s),
  // with their partial derivatives d/dwp and d/dwt.
  struct Torques {
    double pump = 0, turbine = 0;
    double pump_dwp = 0, pump_dwt = 0, turbine_dwp = 0, turbine_dwt = 0;
  };
  Torques Steady(const double* p, double wp, double wt) const;
  // Capacity C = 1/K^2 (N m s^2/rad^2) and torque ratio (after the one-way clutch) at SR in
  // [0, 1], with their slopes d/dSR.
  void Capacity(const double* p, double sr, double& c, double& dc) const;
  void TorqueRatio(const double* p, double sr, double& tr, double& dtr) const;

 private:
  ScalarOrTable capacity_;      // K (rad/s/sqrt(N m)) against SR
  std::vector<double> capacity_x_;  // its knots and SR = 1 (where C = 0)
  ScalarOrTable torque_ratio_;  // TR against SR
  int lag_;                     // -1: no fluid lag
};

void BuildTorqueConverter(ElementBuilder& b);

}  // namespace ttfit::models
