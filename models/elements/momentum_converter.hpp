// Hydrodynamic torque converter with the clutch open, dynamic momentum model (Hrovat and Tobler
// 1985, "Bond graph modeling and computer simulation of automotive torque converters", Journal
// of the Franklin Institute 319, 93-114; docs/elements.md "momentum_converter"). Two ports,
// pump and turbine; the stator is held to ground by its one-way clutch. One state: the toroidal
// flow rate Q (m^3/s). Each member i (pump p, turbine t, stator s) turns the flow through its
// blades and releases it at its exit radius R_i and exit blade angle alpha_i; the fluid's angular
// momentum flux per unit volume leaving member i is
//   h_i = R_i^2 w_i + R_i (Q / A) tan(alpha_i)                  (A: the torus flow area)
// Each member's inlet is fed by the member upstream (stator -> pump -> turbine -> stator), so
//   tau_p = rho Q (h_p - h_s)   absorbed by the pump
//   tau_t = rho Q (h_p - h_t)   delivered to the turbine
//   tau_s = rho Q (h_s - h_t)   the stator's reaction, held to ground (= tau_t - tau_p)
// and the torus (power) equation, per unit volume of flow:
//   rho (L_f / A) dQ/dt = rho [w_p (h_p - h_s) - w_t (h_p - h_t) + w_s (h_s - h_t)] - p_loss
//   p_loss = rho/2 (C_p dv_p^2 + C_t dv_t^2 + C_s dv_s^2) + rho/2 C_f (Q / A)^2
// with dv_i the shock at member i's inlet: the fluid's tangential velocity arriving from the
// member upstream (at that member's exit radius) less that of member i's blade there (its speed
// at that radius plus (Q / A) tan of its inlet blade angle).
// The one-way clutch: the stator stands (w_s = 0) while it reacts torque in the direction the
// clutch holds (tau_s >= 0); when the reaction would reverse it freewheels, which is modelled as
// the stator torque clipped at zero: the stator then passes the flow's angular momentum on
// unchanged (h_s = h_t, tau_t = tau_p) and turns at the speed that makes this so,
// w_s = (h_t - R_s (Q / A) tan(alpha_s)) / R_s^2 (a massless stator).
// Simplification: the paper's fluid-inertia couplings rho S_i dw_i/dt in the torus equation and
// rho S_i dQ/dt in the member equations are left out (an element can add mass between node
// accelerations but not between a state's rate and them); the fluid the pump and turbine carry
// round is a constant added inertia on their nodes (`pump_fluid_inertia`,
// `turbine_fluid_inertia`, default 0). Forward flow (Q >= 0) only: with Q < 0 the inlets and
// exits swap, which is not modelled; a steady state at Q < 0 (which a negative mean torque
// gives) is refused when it is linearised (Linearize throws ComputationError). The
// shock coefficients have no default: with C_p = C_s = 1 (and C_t = 1 unless alpha_p = 0) and
// zero inlet angles dQ/dt has no slope in Q at Q = 0, where the steady-state solve starts
// (docs/elements.md).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class MomentumConverter : public Element {
 public:
  enum Member { kPump = 0, kTurbine = 1, kStator = 2 };
  // Parameter indices.
  struct Indices {
    int radius[3] = {-1, -1, -1};       // exit radius R_i (m)
    int angle[3] = {-1, -1, -1};        // exit blade angle alpha_i (rad)
    int inlet_angle[3] = {-1, -1, -1};  // inlet blade angle (rad)
    int shock[3] = {-1, -1, -1};        // shock loss coefficient C_i at the inlet
    int area = -1, path_length = -1, density = -1, friction = -1;
    int fluid_inertia[2] = {-1, -1};    // added inertia on the pump and the turbine (kg m^2)
  };

  MomentumConverter(std::string name, int pump, int turbine, const Indices& idx);
  std::string type() const override { return "momentum_converter"; }
  int NumStates() const override { return 1; }
  std::vector<std::string> StateNames() const override { return {"flow_rate"}; }
  std::vector<double> StateScales() const override { return {1e-3}; }  // m^3/s: 1 l/s of a ~0.1 m^3/s toroidal flow
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  // The tangent and the mass at the operating point; throws ComputationError when the steady
  // flow there runs backwards (Q < 0). ComputeTangent itself does not check: the steady-state
  // solve and the time integrator may pass through Q < 0 on their way.
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  bool HasMass() const override { return true; }
  void AddMass(const ElementState& s, LocalMatrix& M) const override;
  bool SharesMeanSpeed() const override { return false; }
  std::vector<std::string> SignalNames() const override {
    return {"speed_ratio", "flow_rate", "pump_torque", "turbine_torque", "stator_torque", "stator_speed"};
  }
  double Signal(const std::string& name, const ElementState& s) const override;

  // Everything the model gives at pump speed wp, turbine speed wt (rad/s) and flow rate q_flow
  // (m^3/s); a value with its gradient d/d(w_p, w_t, Q).
  struct Value {
    double v = 0;
    double d[3] = {0, 0, 0};
  };
  struct Evaluation {
    Value pump, turbine, stator;  // tau_p (absorbed), tau_t (delivered), tau_s (reaction held, >= 0)
    Value flow_rate_dot;          // dQ/dt (m^3/s^2)
    // the terms, for checks: exit angular momentum fluxes h_p, h_t, h_s (m^2/s), the Euler
    // pressure rise, the shock losses at the pump, turbine and stator inlets and the friction
    // loss (Pa)
    double flux[3] = {0, 0, 0};
    double euler_pressure = 0, shock_loss[3] = {0, 0, 0}, friction_loss = 0;
    double stator_speed = 0;  // 0 while held, the freewheeling speed otherwise
    bool stator_held = true;
  };
  Evaluation Evaluate(const double* p, double wp, double wt, double q_flow) const;

  const Indices& indices() const { return idx_; }

 private:
  Indices idx_;
};

void BuildMomentumConverter(ElementBuilder& b);

}  // namespace ttfit::models
