// ttfit frf MODEL.yaml: the linear TTFRF of a model (frequency_Hz, ttfrf, phase_deg).
#include "cli/command.hpp"
#include "cli/output.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>

#include <sstream>

namespace ttfit::cli {
namespace {

struct FrfOptions {
  std::string model;
  double fmin = 0.5, fmax = 100, speed_rpm = 0, mean_torque = 0, amplitude = 1;
  int points = 200;
  std::vector<double> freqs;
  std::string out;
};

int RunFrf(const FrfOptions& o) {
  const models::Model m = models::LoadModel(o.model);
  models::OperatingPoint op{o.speed_rpm * models::kRpmToRadPerS, o.mean_torque, o.amplitude};
  const models::Assembly a(*m.network, m.parameters.values(), op);
  std::vector<double> f = o.freqs.empty() ? models::LinearFrequencies(o.fmin, o.fmax, o.points) : o.freqs;
  for (double x : f) {
    if (!(x > 0)) throw std::invalid_argument(fmt::format("--freqs/--fmin: frequencies must be > 0 Hz (got {})", x));
  }
  const models::Ttfrf t = models::ComputeTtfrf(a, f);
  std::string csv = "frequency_Hz,ttfrf,phase_deg\n";
  for (size_t i = 0; i < f.size(); ++i) csv += fmt::format("{},{},{}\n", t.frequency_Hz[i], t.magnitude[i], t.phase_deg[i]);
  WriteTextAtomic(o.out, csv);
  return kExitOk;
}

const RegisterCommand reg("frf", "Linear TTFRF of a model: CSV frequency_Hz,ttfrf,phase_deg", [](CLI::App& sub) {
  auto o = std::make_shared<FrfOptions>();
  sub.add_option("model", o->model, "Model YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--fmin", o->fmin, "Lowest frequency (Hz)")->capture_default_str();
  sub.add_option("--fmax", o->fmax, "Highest frequency (Hz)")->capture_default_str();
  sub.add_option("--points", o->points, "Number of evenly spaced frequencies")->capture_default_str();
  sub.add_option("--freqs", o->freqs, "Explicit frequency list (Hz), instead of --fmin/--fmax/--points")->delimiter(',');
  sub.add_option("--speed", o->speed_rpm, "Operating (output) speed in rpm")->capture_default_str();
  sub.add_option("--mean-torque", o->mean_torque, "Mean torque at the excitation (Nm)")->capture_default_str();
  sub.add_option("--amplitude", o->amplitude, "Dynamic torque amplitude (Nm), for amplitude-dependent elements")
      ->capture_default_str();
  sub.add_option("--out", o->out, "Output CSV file (default: stdout)");
  return [o] { return RunFrf(*o); };
});

}  // namespace
}  // namespace ttfit::cli
