// PI speed controller holding a node at its reference speed (the absorbing dyno):
//   tau = -Kp (w - w_ref) - Ki z,   dz/dt = w - w_ref.
// w_ref is the node's mean speed at the operating point unless `reference` is given. This
// controller makes the ~1 Hz mode of every measured TTFRF (dissertation section 3.4.5).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class PiSpeedController : public Element {
 public:
  PiSpeedController(std::string name, int node, int kp_index, int ki_index, int ref_index);
  std::string type() const override { return "pi_speed_controller"; }
  int NumStates() const override { return 1; }
  std::vector<std::string> StateNames() const override { return {"integral"}; }
  std::vector<double> StateScales() const override { return {kAngleScale_rad}; }  // the integral of a speed error: an angle
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;

 private:
  int kp_, ki_, ref_;  // ref_ = -1: the operating point's mean speed
};

void BuildPiSpeedController(ElementBuilder& b);

}  // namespace ttfit::models
