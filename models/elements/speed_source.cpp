#include "models/elements/speed_source.hpp"

#include <fmt/core.h>

#include <cmath>

namespace ttfit::models {

SpeedSource::SpeedSource(std::string name, int node, int stiffness_index, int damping_index, std::vector<Tone> tones,
                         std::vector<Waveform> waveforms)
    : Element(std::move(name), {node}), k_(stiffness_index), c_(damping_index), tones_(std::move(tones)),
      waveforms_(std::move(waveforms)), w0_(WaveformsValue(waveforms_, 0.0)) {
  UseParameter(k_);
  UseParameter(c_);
  for (const auto& t : tones_) {
    UseParameter(t.frequency);
    UseParameter(t.amplitude);
    UseParameter(t.phase);
  }
}

double SpeedSource::SpeedOffset(const double* p, double t) const {
  double v = waveforms_.empty() ? 0.0 : WaveformsValue(waveforms_, t) - w0_;
  for (const auto& k : tones_) v += p[k.amplitude] * std::sin(2.0 * kPi * p[k.frequency] * t + p[k.phase]);
  return v;
}

std::vector<double> SpeedSource::OwnFrequencies_Hz(const double* p) const {
  std::vector<double> f;
  for (const auto& k : tones_) f.push_back(p[k.frequency]);
  return f;
}

double SpeedSource::AngleOffset(const double* p, double t) const {
  double a = waveforms_.empty() ? 0.0 : WaveformsIntegral(waveforms_, t) - w0_ * t;
  for (const auto& k : tones_) {
    const double w = 2.0 * kPi * p[k.frequency];
    a -= p[k.amplitude] / w * (std::cos(w * t + p[k.phase]) - std::cos(p[k.phase]));
  }
  return a;
}

double SpeedSource::Torque(const ElementState& s) const {
  const double dw = s.mean_only ? 0.0 : SpeedOffset(s.p, s.t);
  const double da = s.mean_only ? 0.0 : AngleOffset(s.p, s.t);
  return -s.p[c_] * (s.w[0] - s.mean_w[0] - dw) - s.p[k_] * (s.phi[0] - da);
}

void SpeedSource::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const { f[0] += Torque(s); }

void SpeedSource::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(1, 0);
  t.K(0, 0) = s.p[k_];
  t.C(0, 0) = s.p[c_];
}

double SpeedSource::Signal(const std::string& name, const ElementState& s) const {
  if (name == "w_ref") return s.mean_w[0] + SpeedOffset(s.p, s.t);
  return 0.0;
}

void BuildSpeedSource(ElementBuilder& b) {
  const ConfigNode node_spec = b.spec().Child("node");
  const int node = b.Node("node");
  if (node == kGround) node_spec.Fail("a speed source needs a node, not ground");
  const auto j_index = b.parameters().Find(node_spec.Scalar() + ".inertia");
  const double J = j_index ? b.parameters()[*j_index] : 1.0;
  double fb = 2000.0;
  if (auto bw = b.spec().Optional("bandwidth")) {
    fb = bw->AsQuantity(Quantity::Frequency);
    if (!(fb > 0)) bw->Fail(fmt::format("must be > 0 (got {})", bw->Scalar()));
  }
  const double wb = 2.0 * kPi * fb;
  const int k = b.DerivedParameter("stiffness", Quantity::Stiffness, Sign::Positive, J * wb * wb, "", b.spec());
  const int c = b.DerivedParameter("damping", Quantity::Damping, Sign::Positive, 2.0 * J * wb, "", b.spec());
  std::vector<SpeedSource::Tone> tones;
  if (auto list = b.spec().Optional("tones")) {
    int i = 0;
    for (const auto& item : list->Items()) {
      item.CheckKeys({"frequency", "amplitude", "phase"});
      const std::string base = fmt::format("tones[{}]", i++);
      SpeedSource::Tone t{};
      const double f = item.Quantity("frequency", Quantity::Frequency);
      if (!(f > 0)) item.Child("frequency").Fail(fmt::format("must be > 0 (got {})", item.Child("frequency").Scalar()));
      t.frequency = b.ParameterAt(base + ".frequency", Quantity::Frequency, Sign::Positive, f,
                                  item.Child("frequency").ScalarLocation(), item);
      t.amplitude = b.ParameterAt(base + ".amplitude", Quantity::AngularSpeed, Sign::Any, item.Quantity("amplitude", Quantity::AngularSpeed),
                                  item.Child("amplitude").ScalarLocation(), item);
      t.phase = b.ParameterAt(base + ".phase", Quantity::Angle, Sign::Any, item.Quantity("phase", Quantity::Angle, 0.0),
                              item.Has("phase") ? item.Child("phase").ScalarLocation() : item.DefaultLocation("phase"), item);
      tones.push_back(t);
    }
  }
  std::vector<Waveform> waveforms;
  if (auto list = b.spec().Optional("waveforms")) waveforms = ParseWaveforms(*list, Quantity::AngularSpeed, false);
  b.Emit(std::make_unique<SpeedSource>(b.name(), node, k, c, std::move(tones), std::move(waveforms)));
}

}  // namespace ttfit::models
