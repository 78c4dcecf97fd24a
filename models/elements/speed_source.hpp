// Prescribed speed on a node (load case of Figure 3.9: input motor spun at a mean speed plus
// speed tones), realised as a stiff critically damped servo to the reference motion
//   w_ref(t) = Omega + sum_k A_k sin(2 pi f_k t + phi_k),
//   theta_ref(t) - Omega t = sum_k -A_k / (2 pi f_k) (cos(2 pi f_k t + phi_k) - cos phi_k),
//   tau = -c_s (w - w_ref) - k_s (phi - (theta_ref - Omega t)),
// plus the waveforms' change from t = 0, W(t) - W(0) (models/waveform.hpp: a run-up is a
// speed ramp; their angle by W's exact integral), with Omega the node's mean speed at the
// operating point (make the node the operating
// speed node), k_s = J (2 pi f_b)^2, c_s = 2 J (2 pi f_b) from the node's inertia J at load
// time and the servo bandwidth f_b (default 2 kHz). The servo is an ordinary stiff spring and
// damper to the moving reference, so the equations stay ODEs (no DAE) and the servo also
// absorbs the mean torque (steady state phi = T_mean / k_s).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"
#include "models/waveform.hpp"

namespace ttfit::models {

class SpeedSource : public Element {
 public:
  struct Tone {
    int frequency, amplitude, phase;  // parameter indices (Hz, rad/s, rad)
  };
  SpeedSource(std::string name, int node, int stiffness_index, int damping_index, std::vector<Tone> tones,
              std::vector<Waveform> waveforms = {});
  std::string type() const override { return "speed_source"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  double CarriedTorque(const ElementState& s) const override { return Torque(s); }
  bool SmoothForFixedStep() const override { return false; }
  std::vector<std::string> SignalNames() const override { return {"w_ref"}; }
  double Signal(const std::string& name, const ElementState& s) const override;
  std::vector<double> OwnFrequencies_Hz(const double* p) const override;
  bool HasAperiodicSignals() const override { return !waveforms_.empty(); }
  std::vector<double> EventTimes(const double*) const override { return WaveformsCorners(waveforms_); }

  // Reference speed minus mean speed and reference angle minus the mean motion at time t.
  double SpeedOffset(const double* p, double t) const;
  double AngleOffset(const double* p, double t) const;

 private:
  double Torque(const ElementState& s) const;
  int k_, c_;
  std::vector<Tone> tones_;
  std::vector<Waveform> waveforms_;
  double w0_ = 0;  // the waveforms' value at t = 0, which the reference starts from
};

void BuildSpeedSource(ElementBuilder& b);

}  // namespace ttfit::models
