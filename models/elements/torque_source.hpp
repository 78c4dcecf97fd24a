// Torque source on a node (eq. 5.1): T_m + sum_k T_k sin(2 pi f_k t + phi_k) + the waveforms'
// sum W(t) (models/waveform.hpp: ramps, steps, sines from a start time, tables), reacting on
// ground. The steady state (a simulation's start) takes T_m + W(0). Used by free simulations;
// the virtual test drives the model's excitation node from the test plan instead (and refuses
// a source with waveforms: its records must be periodic).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"
#include "models/waveform.hpp"

namespace ttfit::models {

class TorqueSource : public Element {
 public:
  struct Tone {
    int frequency, amplitude, phase;  // parameter indices (Hz, Nm, rad)
  };
  TorqueSource(std::string name, int node, int mean_index, std::vector<Tone> tones, std::vector<Waveform> waveforms = {});
  std::string type() const override { return "torque_source"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override { t.Resize(1, 0); }
  double CarriedTorque(const ElementState& s) const override;
  std::vector<double> OwnFrequencies_Hz(const double* p) const override;
  bool HasAperiodicSignals() const override { return !waveforms_.empty(); }
  std::vector<double> EventTimes(const double*) const override { return WaveformsCorners(waveforms_); }

 private:
  double Torque(const ElementState& s) const;
  int mean_;
  std::vector<Tone> tones_;
  std::vector<Waveform> waveforms_;
};

void BuildTorqueSource(ElementBuilder& b);

}  // namespace ttfit::models
