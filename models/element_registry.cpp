// The element registry: one line per element type (name, summary, accepted keys, factory).
#include "models/element_builder.hpp"
#include "models/elements/cpa.hpp"
#include "models/elements/flow_inertia.hpp"
#include "models/elements/clutch.hpp"
#include "models/elements/friction.hpp"
#include "models/elements/gear.hpp"
#include "models/elements/lash.hpp"
#include "models/elements/linear_link.hpp"
#include "models/elements/momentum_converter.hpp"
#include "models/elements/pi_speed_controller.hpp"
#include "models/elements/pinned.hpp"
#include "models/elements/planetary.hpp"
#include "models/elements/speed_source.hpp"
#include "models/elements/staged_spring.hpp"
#include "models/elements/structural_damper.hpp"
#include "models/elements/torque_converter.hpp"
#include "models/elements/torque_source.hpp"

namespace ttfit::models {

const std::vector<ElementType>& ElementTypes() {
  static const std::vector<ElementType> types = {
      {"spring", "linear torsional spring", {"between", "stiffness", "stiffening"}, BuildSpring, false, ElementType::Pinning::Nodes},
      {"damper", "linear viscous damper", {"between", "damping"}, BuildDamper, false, ElementType::Pinning::Nodes},
      {"spring_damper", "spring and damper in parallel", {"between", "stiffness", "damping"}, BuildSpringDamper, false, ElementType::Pinning::Nodes},
      {"structural_damper", "c = eta k / w_ref across a stiffness", {"across", "loss_factor", "reference"}, BuildStructuralDamper, true},
      {"gear", "ideal gear constraint theta_a = ratio theta_b (relative to its support)", {"between", "ratio", "support"}, BuildGear},
      {"planetary", "planetary gear set constraint", {"sun", "ring", "carrier", "sun_teeth", "ring_teeth", "support"}, BuildPlanetary},
      {"pinned", "nodes turning as one", {"nodes"}, BuildPinned},
      {"lockup_clutch", "two nodes turning as one where the operating point's clutch is locked, free where it is open", {"between"}, BuildLockupClutch},
      {"torque_source", "mean torque plus tones, ramps, steps, sines and tables on a node", {"node", "mean", "tones", "waveforms"}, BuildTorqueSource},
      {"lash", "elasto-backlash: dead zone +-b/2, then a spring-damper that never pulls", {"between", "stiffness", "damping", "backlash"}, BuildLash, false, ElementType::Pinning::Nodes},
      {"pi_speed_controller", "PI speed controller on a node", {"node", "kp", "ki", "reference"}, BuildPiSpeedController},
      {"friction", "tanh Coulomb friction F(mean speed) tanh(dw / w_s)", {"between", "torque", "slip_speed"}, BuildFriction, false, ElementType::Pinning::Nodes},
      {"clutch", "exact stick-slip clutch: cgeo mu(slip) fn(t) sliding, stuck up to peak times that (state events)", {"between", "mu", "peak", "cgeo", "fn_max", "engagement"}, BuildClutch},
      {"one_way_clutch", "clutch with a freewheel in parallel: port 0 may overrun port 1, never lag it", {"between", "mu", "peak", "cgeo", "fn_max", "engagement"}, BuildOneWayClutch},
      {"staged_spring", "piecewise-linear multi-stage spring with end stop", {"between", "stiffness", "knees", "stop", "stiffening"}, BuildStagedSpring, false, ElementType::Pinning::Nodes},
      {"cpa", "centrifugal pendulum absorber on a host node", {"host", "mass", "pivot_radius", "arm", "order", "damping", "count", "friction", "slip_speed"}, BuildCpa, false, ElementType::Pinning::Builder},
      {"torque_converter", "hydrodynamic torque converter, open clutch: capacity factor K(SR), torque ratio TR(SR), stator on a one-way clutch", {"pump", "turbine", "capacity_factor", "torque_ratio", "lag"}, BuildTorqueConverter},
      {"momentum_converter", "hydrodynamic torque converter, open clutch: dynamic momentum model (Hrovat & Tobler 1985), toroidal flow rate as a state, stator on a one-way clutch", {"pump", "turbine", "pump_radius", "turbine_radius", "stator_radius", "pump_angle", "turbine_angle", "stator_angle", "pump_inlet_angle", "turbine_inlet_angle", "stator_inlet_angle", "pump_shock", "turbine_shock", "stator_shock", "flow_area", "path_length", "density", "friction", "pump_fluid_inertia", "turbine_fluid_inertia"}, BuildMomentumConverter},
      {"flow_inertia", "reflected inertia of a torque converter's toroidal flow on a node, falling with SR (torque_converter or momentum_converter)", {"node", "converter", "inertia", "vanishing_speed_ratio"}, BuildFlowInertia, true},
      {"speed_source", "prescribed speed (mean + tones + ramps, steps, sines, tables) by a stiff servo", {"node", "tones", "waveforms", "bandwidth"}, BuildSpeedSource},
  };
  return types;
}

const ElementType* FindElementType(const std::string& name) {
  for (const auto& t : ElementTypes()) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

}  // namespace ttfit::models
