#include "models/waveform.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace ttfit::models {

double Waveform::Value(double t) const {
  switch (kind) {
    case Kind::Step:
      return offset + (t < start_s ? 0.0 : height);
    case Kind::Ramp:
      if (t < start_s) return offset;
      if (t >= start_s + duration_s) return offset + height;
      return offset + height * (t - start_s) / duration_s;
    case Kind::Sine:
      return offset + (t < start_s ? 0.0 : amplitude * std::sin(2 * kPi * frequency_Hz * (t - start_s) + phase_rad));
    case Kind::Table: {
      if (t <= time_s.front()) return offset + value.front();
      if (t >= time_s.back()) return offset + value.back();
      const size_t i = static_cast<size_t>(std::upper_bound(time_s.begin(), time_s.end(), t) - time_s.begin());
      const double a = (t - time_s[i - 1]) / (time_s[i] - time_s[i - 1]);
      return offset + value[i - 1] + a * (value[i] - value[i - 1]);
    }
  }
  return offset;
}

double Waveform::Integral(double t) const {
  // The part above the offset integrated from 0, for t >= 0 (a source's time starts at 0).
  double part = 0;
  switch (kind) {
    case Kind::Step:
      part = t > start_s ? height * (t - std::max(start_s, 0.0)) : 0.0;
      break;
    case Kind::Ramp: {
      auto ramp_area = [&](double x) {  // int_{-inf}^{x} of the ramp's part
        if (x <= start_s) return 0.0;
        if (x <= start_s + duration_s) return 0.5 * height * (x - start_s) * (x - start_s) / duration_s;
        return 0.5 * height * duration_s + height * (x - start_s - duration_s);
      };
      part = ramp_area(t) - ramp_area(0.0);
      break;
    }
    case Kind::Sine: {
      const double w = 2 * kPi * frequency_Hz, t0 = std::max(start_s, 0.0);
      if (t > t0) part = -amplitude / w * (std::cos(w * (t - start_s) + phase_rad) - std::cos(w * (t0 - start_s) + phase_rad));
      break;
    }
    case Kind::Table: {
      // the interpolant's area from time_0 (cumulative at the knots), the end values held outside
      auto area_to = [&](double x) {
        if (x <= time_s.front()) return value.front() * (x - time_s.front());
        if (x >= time_s.back()) return area.back() + value.back() * (x - time_s.back());
        const size_t k = static_cast<size_t>(std::upper_bound(time_s.begin(), time_s.end(), x) - time_s.begin());
        return area[k - 1] + 0.5 * (value[k - 1] + (Value(x) - offset)) * (x - time_s[k - 1]);
      };
      part = area_to(t) - area_to(0.0);
      break;
    }
  }
  return offset * t + part;
}

void Waveform::AppendCorners(std::vector<double>& out) const {
  switch (kind) {
    case Kind::Step:
    case Kind::Sine:
      out.push_back(start_s);
      break;
    case Kind::Ramp:
      out.push_back(start_s);
      out.push_back(start_s + duration_s);
      break;
    case Kind::Table:
      out.insert(out.end(), time_s.begin(), time_s.end());
      break;
  }
}

std::vector<Waveform> ParseWaveforms(const ConfigNode& list, Quantity q, bool offsets) {
  if (!list.IsSequence()) list.Fail("must be a list of {type: ramp | step | sine | table, ...}");
  std::vector<Waveform> out;
  for (const auto& item : list.Items()) {
    if (!item.IsMap()) item.Fail("must be a map {type: ramp | step | sine | table, ...}");
    const std::string type = item.String("type");
    Waveform w;
    auto time = [&](const std::string& key) { return item.Quantity(key, Quantity::Time, 0.0); };  // finite: ParseQuantity
    if (!offsets && item.Has("offset")) {
      item.Child("offset").Fail("not for a speed source: its waveforms are changes of its speed from t = 0");
    }
    w.offset = item.Quantity("offset", q, 0.0);
    if (type == "step") {
      item.CheckKeys({"type", "height", "start", "offset"});
      w.kind = Waveform::Kind::Step;
      w.height = item.Quantity("height", q);
      w.start_s = time("start");
    } else if (type == "ramp") {
      item.CheckKeys({"type", "height", "duration", "start", "offset"});
      w.kind = Waveform::Kind::Ramp;
      w.height = item.Quantity("height", q);
      w.duration_s = time("duration");
      w.start_s = time("start");
      if (!(w.duration_s > 0)) item.Child("duration").Fail("must be > 0 s (a ramp of no duration is a step)");
    } else if (type == "sine") {
      item.CheckKeys({"type", "amplitude", "frequency", "phase", "start", "offset"});
      w.kind = Waveform::Kind::Sine;
      w.amplitude = item.Quantity("amplitude", q);
      w.frequency_Hz = item.Quantity("frequency", Quantity::Frequency);
      if (!(w.frequency_Hz > 0)) item.Child("frequency").Fail("must be > 0 Hz");
      w.phase_rad = item.Quantity("phase", Quantity::Angle, 0.0);
      w.start_s = time("start");
    } else if (type == "table") {
      item.CheckKeys({"type", "time", "value", "offset"});
      w.kind = Waveform::Kind::Table;
      w.time_s = item.Child("time").QuantityList(Quantity::Time);
      w.value = item.Child("value").QuantityList(q);
      if (w.time_s.size() < 2) item.Child("time").Fail("needs at least 2 times");
      if (w.value.size() != w.time_s.size()) {
        item.Child("value").Fail(fmt::format("has {} values for {} times", w.value.size(), w.time_s.size()));
      }
      for (size_t i = 1; i < w.time_s.size(); ++i) {
        if (!(w.time_s[i] > w.time_s[i - 1])) item.Child("time").Fail(fmt::format("must rise: time {} is not after time {}", i + 1, i));
      }
      w.area.assign(w.time_s.size(), 0.0);
      for (size_t i = 1; i < w.time_s.size(); ++i) {
        w.area[i] = w.area[i - 1] + 0.5 * (w.value[i - 1] + w.value[i]) * (w.time_s[i] - w.time_s[i - 1]);
      }
    } else {
      item.Child("type").Fail(fmt::format("unknown waveform '{}' (ramp, step, sine or table)", type));
    }
    out.push_back(std::move(w));
  }
  return out;
}

double WaveformsValue(const std::vector<Waveform>& w, double t) {
  double v = 0;
  for (const auto& x : w) v += x.Value(t);
  return v;
}

double WaveformsIntegral(const std::vector<Waveform>& w, double t) {
  double v = 0;
  for (const auto& x : w) v += x.Integral(t);
  return v;
}

std::vector<double> WaveformsCorners(const std::vector<Waveform>& w) {
  std::vector<double> out;
  for (const auto& x : w) x.AppendCorners(out);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace ttfit::models
