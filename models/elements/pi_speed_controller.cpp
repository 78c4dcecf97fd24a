#include "models/elements/pi_speed_controller.hpp"

namespace ttfit::models {

PiSpeedController::PiSpeedController(std::string name, int node, int kp_index, int ki_index, int ref_index)
    : Element(std::move(name), {node}), kp_(kp_index), ki_(ki_index), ref_(ref_index) {
  UseParameter(kp_);
  UseParameter(ki_);
  if (ref_ >= 0) UseParameter(ref_);
}

void PiSpeedController::AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const {
  const double wref = ref_ >= 0 ? s.p[ref_] : s.mean_w[0];
  const double e = s.w[0] - wref;
  f[0] += -s.p[kp_] * e - s.p[ki_] * s.z[0];
  zdot[0] = e;
}

void PiSpeedController::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(1, 1);
  t.C(0, 0) = s.p[kp_];
  t.Kz(0, 0) = s.p[ki_];
  t.Zv(0, 0) = 1.0;
}

void BuildPiSpeedController(ElementBuilder& b) {
  const int node = b.Node("node");
  if (node == kGround) b.spec().Child("node").Fail("a speed controller needs a node, not ground");
  const int kp = b.Parameter("kp", Quantity::Damping, Sign::NonNegative);
  const int ki = b.Parameter("ki", Quantity::ControllerIntegral, Sign::NonNegative);
  const int ref = b.spec().Has("reference") ? b.Parameter("reference", Quantity::AngularSpeed, Sign::Any) : -1;
  b.Emit(std::make_unique<PiSpeedController>(b.name(), node, kp, ki, ref));
}

}  // namespace ttfit::models
