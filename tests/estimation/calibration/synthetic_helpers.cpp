#include "tests/estimation/calibration/synthetic_helpers.hpp"

#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/units.hpp"

#include <fmt/format.h>

namespace ttfit::calibration::testing {

std::vector<double> Tones(double f0, double f1, double df) {
  std::vector<double> f;
  for (double x = f0; x <= f1 + 1e-9; x += df) f.push_back(x);
  return f;
}

data::Dataset PerfectDataset(const models::Model& m, const std::vector<double>& speeds_rpm, const std::vector<double>& f,
                             double amplitude_Nm) {
  data::Dataset ds;
  ds.hardware = "synthetic";
  for (double s : speeds_rpm) {
    data::MeasuredPoint p;
    p.id = fmt::format("{:g}rpm", s);
    p.output_speed_rpm = s;
    p.mean_torque_Nm = 0;
    p.dynamic_torque_Nm = amplitude_Nm;
    p.frequency_Hz = f;
    p.coherence.assign(f.size(), 1.0);
    ds.points.push_back(std::move(p));
  }
  return WithModelTtfrf(std::move(ds), m);
}

data::Dataset WithModelTtfrf(data::Dataset ds, const models::Model& m) {
  for (auto& pt : ds.points) {
    const models::Assembly a(*m.network, m.parameters.values(),
                             {pt.output_speed_rpm * models::kRpmToRadPerS, pt.mean_torque_Nm, pt.dynamic_torque_Nm});
    const models::Ttfrf t = models::ComputeTtfrf(a, pt.frequency_Hz);
    pt.ttfrf = t.magnitude;
    pt.phase_deg = t.phase_deg;
  }
  return ds;
}

}  // namespace ttfit::calibration::testing
