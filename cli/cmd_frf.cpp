// ttfit frf MODEL.yaml: the linear TTFRF of a model (frequency_Hz, ttfrf, phase_deg).
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "cli/output.hpp"
#include "models/assembly.hpp"
#include "models/error.hpp"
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
  CheckOutputFile("--out", o.out, {".csv"});
  if (o.freqs.empty() && o.points > 1 && !(o.fmax > o.fmin)) {
    throw std::invalid_argument(fmt::format("--fmax: {} Hz must be above --fmin {} Hz", o.fmax, o.fmin));
  }
  if (o.freqs.size() > static_cast<size_t>(kMaxFrequencies)) {
    throw std::invalid_argument(fmt::format("--freqs: {} frequencies; at most {}", o.freqs.size(), kMaxFrequencies));
  }
  const models::Model m = models::LoadModel(o.model);
  models::OperatingPoint op{o.speed_rpm * models::kRpmToRadPerS, o.mean_torque, o.amplitude};
  std::vector<double> f = o.freqs.empty() ? models::LinearFrequencies(o.fmin, o.fmax, o.points) : o.freqs;
  for (double x : f) {
    if (!(x > 0)) throw std::invalid_argument(fmt::format("--freqs/--fmin: frequencies must be > 0 Hz (got {})", x));
  }
  models::Ttfrf t;
  try {
    const models::Assembly a(*m.network, m.parameters.values(), op);
    t = models::ComputeTtfrf(a, f);
  } catch (const models::ComputationError& e) {
    throw models::ComputationError(fmt::format("{}: {} (speed {} rpm, mean torque {} Nm)", o.model, e.what(), o.speed_rpm,
                                               o.mean_torque));
  }
  std::string csv = "frequency_Hz,ttfrf,phase_deg\n";
  for (size_t i = 0; i < f.size(); ++i) csv += fmt::format("{},{},{}\n", t.frequency_Hz[i], t.magnitude[i], t.phase_deg[i]);
  WriteTextAtomic(o.out, csv);
  return kExitOk;
}

const RegisterCommand reg("frf", "Linear TTFRF of a model: CSV frequency_Hz,ttfrf,phase_deg", [](CLI::App& sub) {
  auto o = std::make_shared<FrfOptions>();
  sub.add_option("model", o->model, "Model YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--fmin", o->fmin, "Lowest frequency (Hz), in (0, 1e6]")->capture_default_str()->check(Real(0, 1e6, "Hz", true));
  sub.add_option("--fmax", o->fmax, "Highest frequency (Hz), in (0, 1e6]")->capture_default_str()->check(Real(0, 1e6, "Hz", true));
  sub.add_option("--points", o->points, "Number of evenly spaced frequencies, 1..1000000")
      ->capture_default_str()
      ->check(Integer(1, kMaxFrequencies));
  sub.add_option("--freqs", o->freqs, "Explicit frequency list (Hz, each in (0, 1e6], at most 1000000), instead of --fmin/--fmax/--points")
      ->delimiter(',')
      ->check(Real(0, 1e6, "Hz", true));
  AddOperatingPointOptions(sub, o->speed_rpm, o->mean_torque);
  sub.add_option("--amplitude", o->amplitude, "Dynamic torque amplitude (Nm), for amplitude-dependent elements, in (0, 1e7]")
      ->capture_default_str()
      ->check(Real(0, 1e7, "Nm", true));
  sub.add_option("--out", o->out, "Output CSV file (default: stdout)");
  return [o] { return RunFrf(*o); };
});

}  // namespace
}  // namespace ttfit::cli
