// Time waveforms a source adds to its mean and tones (Modelica.Blocks.Sources semantics): a
// ramp, a step, a sine that starts at a time, and a table of (time, value) points with linear
// interpolation (the end values held outside it). Each is offset + its own part, the part zero
// before its start time. A source's value is the sum of its waveforms. The integral from 0 to t
// is exact for every kind (a speed source turns speed into its reference angle with it).
#pragma once

#include "models/config_node.hpp"
#include "models/units.hpp"

#include <string>
#include <vector>

namespace ttfit::models {

struct Waveform {
  enum class Kind { Ramp, Step, Sine, Table };
  Kind kind = Kind::Step;
  double offset = 0;
  double start_s = 0;
  double height = 0;       // ramp, step: the value reached above the offset
  double duration_s = 0;   // ramp: from start to start + duration (0: a step)
  double amplitude = 0, frequency_Hz = 0, phase_rad = 0;  // sine
  std::vector<double> time_s, value;                       // table (ascending times)
  std::vector<double> area;  // table: int_{time_0}^{time_i} of the interpolant (ParseWaveforms fills it)

  double Value(double t) const;
  // int_0^t Value(tau) d tau, for t >= 0.
  double Integral(double t) const;
  // The times where the value or its slope jumps (a step's start, a ramp's two ends, a sine's
  // start, a table's knots), appended to `out`.
  void AppendCorners(std::vector<double>& out) const;
};

// The `waveforms:` list of a source: each item `{type: ramp | step | sine | table, ...}` with its
// values in quantity q (a torque source's Nm, a speed source's rpm or rad/s) and times in s:
//   ramp:  height, duration, start (0 s), offset (0)
//   step:  height, start (0 s), offset (0)
//   sine:  amplitude, frequency, phase (0 deg), start (0 s), offset (0)
//   table: time: [..] (ascending, at least 2), value: [..] (as many), offset (0)
// Errors name the item and the key (ModelError through ConfigNode::Fail). With offsets false
// (a speed source, whose waveforms are changes from its start) an `offset` key is refused.
// The simulator stops and restarts the integration at every corner (Element::EventTimes), so a
// step is taken exactly and a table pulse shorter than the integrator's step is not passed over.
std::vector<Waveform> ParseWaveforms(const ConfigNode& list, Quantity q, bool offsets = true);

double WaveformsValue(const std::vector<Waveform>& w, double t);
double WaveformsIntegral(const std::vector<Waveform>& w, double t);
// Every waveform's corners, sorted, without repeats.
std::vector<double> WaveformsCorners(const std::vector<Waveform>& w);

}  // namespace ttfit::models
