// Piecewise-linear, odd-symmetric torque-deflection spring between two nodes (multi-stage
// clutch damper, Table 3.1/3.9): with d = |phi_a - phi_b|,
//   T(d) = k_0 d                                   for d <= d_1,
//        = T(d_i) + k_i (d - d_i)                  for d_i < d <= d_{i+1},  (knees d_1 < d_2 < ...)
//   beyond the end-stop angle d_stop the stop acts in parallel: + k_stop (d - d_stop),
//   tau = sign(phi_a - phi_b) T(d), applied -tau on a, +tau on b.
// With the optional stiffening law (models::Stiffening) every stage and the stop stiffen
// together: tau is multiplied by 1 + a (Omega / Omega_ref)^2 at the mean speed Omega, so the
// knees stay at their angles.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class StagedSpring : public Element {
 public:
  // stiffness: n indices (stages), knees: n - 1 indices; stop indices -1 when there is no stop.
  StagedSpring(std::string name, std::vector<int> ports, std::vector<int> stiffness, std::vector<int> knees,
               int stop_angle, int stop_stiffness, Stiffening stiffening = {});
  std::string type() const override { return "staged_spring"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  bool IsCompliant() const override { return true; }
  bool SmoothForFixedStep() const override { return false; }

  // Torque (N m) and slope dT/d delta (N m/rad) at deflection delta (rad), odd in delta, before
  // the stiffening law's factor. At a knee the slope of the stage above is returned.
  double Torque(const double* p, double delta) const;
  double Slope(const double* p, double delta) const;

 private:
  std::vector<int> k_;
  std::vector<int> knees_;
  int stop_angle_;
  int stop_k_;
  Stiffening law_;
};

void BuildStagedSpring(ElementBuilder& b);

}  // namespace ttfit::models
