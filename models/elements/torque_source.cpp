#include "models/elements/torque_source.hpp"

#include <fmt/core.h>

#include <cmath>

namespace ttfit::models {

TorqueSource::TorqueSource(std::string name, int node, int mean_index, std::vector<Tone> tones, std::vector<Waveform> waveforms)
    : Element(std::move(name), {node}), mean_(mean_index), tones_(std::move(tones)), waveforms_(std::move(waveforms)) {
  UseParameter(mean_);
  for (const auto& t : tones_) {
    UseParameter(t.frequency);
    UseParameter(t.amplitude);
    UseParameter(t.phase);
  }
}

double TorqueSource::Torque(const ElementState& s) const {
  double tau = s.p[mean_] + WaveformsValue(waveforms_, s.mean_only ? 0.0 : s.t);
  if (s.mean_only) return tau;
  for (const auto& t : tones_) tau += s.p[t.amplitude] * std::sin(2.0 * kPi * s.p[t.frequency] * s.t + s.p[t.phase]);
  return tau;
}

void TorqueSource::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const { f[0] += Torque(s); }

double TorqueSource::CarriedTorque(const ElementState& s) const { return Torque(s); }

std::vector<double> TorqueSource::OwnFrequencies_Hz(const double* p) const {
  std::vector<double> f;
  for (const auto& t : tones_) f.push_back(p[t.frequency]);
  return f;
}

void BuildTorqueSource(ElementBuilder& b) {
  const int node = b.Node("node");
  const int mean = b.Parameter("mean", Quantity::Torque, Sign::Any, 0.0);
  std::vector<TorqueSource::Tone> tones;
  if (auto list = b.spec().Optional("tones")) {
    int k = 0;
    for (const auto& item : list->Items()) {
      item.CheckKeys({"frequency", "amplitude", "phase"});
      const std::string base = fmt::format("tones[{}]", k++);
      TorqueSource::Tone t{};
      t.frequency = b.ParameterAt(base + ".frequency", Quantity::Frequency, Sign::Positive, item.Quantity("frequency", Quantity::Frequency),
                                  item.Child("frequency").ScalarLocation(), item);
      t.amplitude = b.ParameterAt(base + ".amplitude", Quantity::Torque, Sign::Any, item.Quantity("amplitude", Quantity::Torque),
                                  item.Child("amplitude").ScalarLocation(), item);
      t.phase = b.ParameterAt(base + ".phase", Quantity::Angle, Sign::Any, item.Quantity("phase", Quantity::Angle, 0.0),
                              item.Has("phase") ? item.Child("phase").ScalarLocation() : item.DefaultLocation("phase"), item);
      if (!(b.parameters()[t.frequency] > 0)) item.Child("frequency").Fail("must be > 0");
      tones.push_back(t);
    }
  }
  std::vector<Waveform> waveforms;
  if (auto list = b.spec().Optional("waveforms")) waveforms = ParseWaveforms(*list, Quantity::Torque);
  b.Emit(std::make_unique<TorqueSource>(b.name(), node, mean, std::move(tones), std::move(waveforms)));
}

}  // namespace ttfit::models
