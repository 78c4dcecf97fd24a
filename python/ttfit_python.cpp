// The Python module `ttfit` (docs/python.md): models, their FRFs, modes and simulations,
// datasets, the virtual test, and the fit, diagnosis and tuning workflows, over the same library
// calls the CLI makes. It holds no physics: every number comes from the C++ layers.
//
// Errors: bad input (std::invalid_argument, with the CLI's one-line message) -> ValueError; a
// failed computation (std::runtime_error and the rest) -> RuntimeError. The GIL is released
// around long work (fit, diagnose, tune, virtual_test, simulate); Ctrl-C during it stops the
// work at the next evaluation and raises KeyboardInterrupt. Progress lines go to an optional
// Python callable, called with the GIL held.
#include "common/interrupt.hpp"
#include "common/provenance.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/tune/tune.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <pybind11/complex.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace ttfit::python {
namespace {

using Array = py::array_t<double>;

Array ToArray(const std::vector<double>& v) {
  Array a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

std::vector<double> FromArray(const py::handle& h, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a) {
    PyErr_Clear();
    throw std::invalid_argument(fmt::format("{}: expected a sequence of numbers", what));
  }
  if (a.ndim() > 1) throw std::invalid_argument(fmt::format("{}: expected a one-dimensional sequence (got {} dimensions)", what, a.ndim()));
  return std::vector<double>(a.data(), a.data() + a.size());
}

// json.loads of a JSON text the library wrote: the result's fields are the file's.
py::object Json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot read the file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A long call with the GIL released, SIGINT/SIGTERM turned into a stop request, and progress
// lines forwarded to a Python callable (with the GIL held). Run() raises KeyboardInterrupt when
// a signal stopped the work, and re-raises an exception the callback threw.
class LongCall {
 public:
  explicit LongCall(py::object progress) : progress_(std::move(progress)) {}

  void Line(const std::string& line) {
    if (progress_.is_none()) return;
    py::gil_scoped_acquire gil;
    std::lock_guard<std::mutex> lock(mutex_);
    if (callback_error_) return;
    try {
      progress_(line);
    } catch (py::error_already_set& e) {
      callback_error_.emplace(std::move(e));
      callback_failed_ = true;  // the work stops at its next poll
    }
  }
  bool ShouldStop() const { return InterruptGuard::Requested() || callback_failed_.load(); }

  template <class F>
  auto Run(F&& f) {
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // a Ctrl-C while the inputs loaded
    std::optional<decltype(f())> result;
    {
      const InterruptGuard guard;
      py::gil_scoped_release release;
      result.emplace(f());
    }
    Finish();
    return std::move(*result);
  }

 private:
  void Finish() {
    if (callback_error_) throw std::move(*callback_error_);
    if (InterruptGuard::Requested()) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  }
  py::object progress_;
  std::mutex mutex_;
  std::optional<py::error_already_set> callback_error_;
  std::atomic<bool> callback_failed_{false};
};

class Observer final : public calibration::FitObserver {
 public:
  explicit Observer(LongCall& call) : call_(call) {}
  void OnProgress(const std::string& line) override { call_.Line(line); }
  bool ShouldStop() override { return call_.ShouldStop(); }

 private:
  LongCall& call_;
};

// ---- models --------------------------------------------------------------------------------

struct Model {
  models::Model model;
  std::string text, source;  // the model file's text (for write)

  static Model Load(const std::string& path) {
    Model m;
    m.model = models::LoadModel(path);
    m.text = ReadText(path);
    m.source = path;
    return m;
  }
  static Model FromYaml(const std::string& text, const std::string& name) {
    Model m;
    m.model = models::LoadModelFromString(text, name);
    m.text = text;
    m.source = name;
    return m;
  }
  const models::ParameterInfo& Info(const std::string& path) const {
    return model.parameters.info(model.parameters.Index(path));
  }
  std::string UnitOf(const std::string& path, const std::optional<std::string>& unit) const {
    if (unit) return *unit;
    const auto& info = Info(path);
    return info.user_unit.empty() ? models::SiUnit(info.quantity) : info.user_unit;
  }
  double Get(const std::string& path, const std::optional<std::string>& unit) const {
    const auto& info = Info(path);
    return models::FromSi(model.parameters.Get(path), UnitOf(path, unit), info.quantity);
  }
  void Set(const std::string& path, double value, const std::optional<std::string>& unit) {
    const auto& info = Info(path);
    const double si = value * models::UnitFactor(UnitOf(path, unit), info.quantity);
    model.parameters.Set(path, si);
  }
  models::OperatingPoint Op(double speed_rpm, double mean_torque, double amplitude, const std::string& clutch) const {
    if (clutch != "locked" && clutch != "open") throw std::invalid_argument(fmt::format("clutch: 'locked' or 'open' (got '{}')", clutch));
    if (!(amplitude > 0)) throw std::invalid_argument(fmt::format("amplitude: must be > 0 Nm (got {})", amplitude));
    return {speed_rpm * models::kRpmToRadPerS, mean_torque, amplitude, clutch == "open"};
  }
  py::dict Frf(const py::handle& freqs, double speed_rpm, double mean_torque, double amplitude, const std::string& clutch) const {
    const std::vector<double> f = FromArray(freqs, "frf: freqs");
    for (double x : f) {
      if (!(x > 0) || !std::isfinite(x)) throw std::invalid_argument(fmt::format("frf: freqs: frequencies must be finite and > 0 Hz (got {})", x));
    }
    models::Ttfrf t;
    const std::vector<double> values = model.parameters.values();  // another thread may set() meanwhile
    const auto network = model.network;
    const models::OperatingPoint op = Op(speed_rpm, mean_torque, amplitude, clutch);
    {
      py::gil_scoped_release release;
      const models::Assembly a(*network, values, op);
      t = models::ComputeTtfrf(a, f);
    }
    py::array_t<std::complex<double>> value(static_cast<py::ssize_t>(t.value.size()));
    std::copy(t.value.begin(), t.value.end(), value.mutable_data());
    py::dict d;
    d["frequency_Hz"] = ToArray(t.frequency_Hz);
    d["magnitude"] = ToArray(t.magnitude);
    d["phase_deg"] = ToArray(t.phase_deg);
    d["value"] = value;
    return d;
  }
  py::list Modes(double speed_rpm, double mean_torque, double amplitude, const std::string& clutch) const {
    const models::Assembly a(*model.network, model.parameters.values(), Op(speed_rpm, mean_torque, amplitude, clutch));
    py::list out;
    for (const auto& m : models::ComputeModes(models::ComputeStateSpace(a))) {
      py::dict d;
      d["fn_Hz"] = m.fn_Hz;
      d["zeta"] = m.zeta;
      d["kind"] = m.kind;
      d["dominant"] = m.dominant;
      d["eigenvalue"] = m.eigenvalue;
      out.append(d);
    }
    return out;
  }
  py::dict Simulate(double duration, double interval, const std::optional<std::vector<std::string>>& signals_in,
                    double rtol) const {
    if (!(duration > 0) || !std::isfinite(duration)) throw std::invalid_argument(fmt::format("simulate: duration must be > 0 s (got {})", duration));
    if (!(interval > 0) || !std::isfinite(interval)) throw std::invalid_argument(fmt::format("simulate: interval must be > 0 s (got {})", interval));
    if (duration / interval > 5e7) throw std::invalid_argument(fmt::format("simulate: {} samples; at most 5e7", duration / interval));
    if (!(rtol > 0 && rtol < 1)) throw std::invalid_argument(fmt::format("simulate: rtol must be in (0, 1) (got {})", rtol));
    std::vector<std::string> signals = signals_in.value_or(std::vector<std::string>{});
    if (signals.empty()) {
      for (const auto& s : model.network->sensors) signals.push_back(s.name);
    }
    if (signals.empty()) {
      for (const auto& n : model.network->nodes) signals.push_back(n.name + ".phi"), signals.push_back(n.name + ".w");
    }
    std::vector<double> times;
    const long n = static_cast<long>(std::floor(duration / interval * (1 + 1e-12)));
    for (long k = 0; k <= n; ++k) times.push_back(static_cast<double>(k) * interval);
    if (duration - times.back() > 1e-9 * interval) times.push_back(duration);
    LongCall call{py::none()};
    const std::vector<double> values = model.parameters.values();  // another thread may set() meanwhile
    const auto network = model.network;
    const models::SimulationResult r = call.Run([&] {
      const models::Assembly a(*network, values, models::OperatingPoint{});
      models::SimulationOptions so;
      so.rtol = rtol;
      models::Simulator sim(a, so);
      sim.ResetToInitialConditions();
      return sim.Run(times, signals, nullptr);
    });
    py::dict d;
    d["time"] = ToArray(r.time_s);
    for (size_t i = 0; i < r.names.size(); ++i) d[py::str(r.names[i])] = ToArray(r.values[i]);
    return d;
  }
  std::string Yaml() const {
    return models::WriteParameterValues(text, source, model.parameters.values());
  }
};

// ---- datasets ------------------------------------------------------------------------------

py::dict PointDict(const data::MeasuredPoint& p) {
  py::dict d;
  d["id"] = p.id;
  d["speed_rpm"] = p.output_speed_rpm;
  d["mean_torque_Nm"] = p.mean_torque_Nm;
  d["dynamic_torque_Nm"] = p.dynamic_torque_Nm;
  d["clutch"] = p.clutch;
  d["frequency_Hz"] = ToArray(p.frequency_Hz);
  d["ttfrf"] = ToArray(p.ttfrf);
  d["phase_deg"] = p.phase_deg.empty() ? py::object(py::none()) : py::object(ToArray(p.phase_deg));
  d["coherence"] = p.coherence.empty() ? py::object(py::none()) : py::object(ToArray(p.coherence));
  d["speed_frf"] = p.speed_frf.empty() ? py::object(py::none()) : py::object(ToArray(p.speed_frf));
  d["input_speed_rpm"] = p.input_speed_rpm ? py::object(py::float_(*p.input_speed_rpm)) : py::object(py::none());
  d["speed_ratio"] = p.speed_ratio ? py::object(py::float_(*p.speed_ratio)) : py::object(py::none());
  d["label"] = p.label ? py::object(py::str(*p.label)) : py::object(py::none());
  d["records"] = static_cast<int>(p.records.size());
  return d;
}

struct Dataset {
  data::Dataset ds;
  static Dataset Read(const std::string& path) { return {data::ReadDataset(path)}; }
  void Write(const std::string& path, bool uff_binary) const {
    if (uff_binary) {
      data::WriteDatasetUffBinary(ds, path);
    } else {
      data::WriteDataset(ds, path);
    }
  }
  py::list Points() const {
    py::list l;
    for (const auto& p : ds.points) l.append(PointDict(p));
    return l;
  }
  py::dict Point(const std::string& id) const {
    const auto* p = ds.FindPoint(id);
    if (!p) throw py::key_error(fmt::format("no point '{}' in the dataset", id));
    return PointDict(*p);
  }
};

Dataset VirtualTest(const Model& m, const std::string& plan_path, int threads) {
  if (threads < 0) throw std::invalid_argument(fmt::format("virtual_test: threads must be >= 0 (got {})", threads));
  const signal::TestPlan plan = signal::LoadTestPlan(plan_path);
  estimation::ValidatePlanForModel(*m.model.network, plan);
  LongCall call{py::none()};
  const models::Model copy = m.model;  // another thread may set() meanwhile
  Dataset out;
  out.ds = call.Run([&] {
    estimation::VirtualTestOptions o;
    o.threads = static_cast<unsigned>(threads);
    return estimation::RunVirtualTest(copy, plan, o).dataset;
  });
  return out;
}

// ---- workflows -----------------------------------------------------------------------------

py::object Fit(const std::string& calib_path, const std::optional<std::string>& out, py::object progress, bool quiet) {
  calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib_path);
  if (quiet) cfg.solver.progress = false;
  LongCall call(std::move(progress));
  Observer obs(call);
  calibration::FitOutcome o;
  if (!cfg.builds.empty()) {  // a joint calibration across builds
    std::vector<calibration::BuildInput> builds = calibration::LoadBuilds(cfg);
    o = call.Run([&] { return calibration::Fit(cfg, std::move(builds), {}, &obs); });
  } else {
    models::Model model = models::LoadModel(cfg.model_path);
    data::Dataset ds = data::ReadDataset(cfg.dataset_path);
    o = call.Run([&] { return calibration::Fit(cfg, std::move(model), std::move(ds), {}, &obs); });
  }
  if (out) calibration::WriteFitOutputs(*out, o);
  return Json(o.linear_result ? calibration::FitJson(*o.problem, o.result, {o.linear_problem.get(), &*o.linear_result})
                              : calibration::FitJson(*o.problem, o.result));
}

py::object Diagnose(const std::string& calib_path, int jobs, py::object progress) {
  if (jobs < 1) throw std::invalid_argument(fmt::format("diagnose: jobs must be >= 1 (got {})", jobs));
  const calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib_path);
  calibration::RequireSingleBuild(cfg, "ttfit.diagnose");
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  diagnosis::DiagnoseOptions opt;
  opt.jobs = jobs;
  LongCall call(std::move(progress));
  opt.progress = [&](const std::string& line) { call.Line(line); };
  opt.should_stop = [&] { return call.ShouldStop(); };
  const auto [stage, round] = call.Run([&] {
    diagnosis::Stage s = diagnosis::LoadStage(calib_path, ds, opt);
    diagnosis::Round r = diagnosis::DiagnoseStage(s, ds, opt);
    return std::make_pair(std::move(s), std::move(r));
  });
  return Json(diagnosis::DiagnosisJson({stage}, {round}));
}

py::object CompareCall(const std::string& first, const std::optional<std::string>& dataset, const std::optional<std::string>& model,
                       const std::optional<std::string>& out) {
  LongCall call{py::none()};
  const diagnosis::Comparison c =
      call.Run([&] { return diagnosis::CompareFiles(first, dataset.value_or(""), model.value_or("")); });
  if (out) diagnosis::WriteCompareOutputs(*out, c);
  return Json(diagnosis::CompareJson(c));
}

py::object Tune(const std::string& tune_path, const std::optional<std::string>& out, py::object progress) {
  models::Model model;
  tune::TuneConfig cfg = tune::LoadTuneConfig(tune_path, &model);
  const tune::Tuner tuner(std::move(cfg), std::move(model));
  LongCall call(std::move(progress));
  const tune::TuneResult r = call.Run([&] {
    return tune::RunTune(tuner, [&](const std::string& line) { call.Line(line); }, [&] { return call.ShouldStop(); });
  });
  if (out) tune::WriteTuneOutputs(*out, tuner, r);
  return Json(tune::TuneJson(tuner, r));
}

}  // namespace
}  // namespace ttfit::python

PYBIND11_MODULE(ttfit, m) {
  using namespace ttfit::python;
  m.doc() = "ttfit: calibrate lumped-parameter torsional drivetrain models against measured TTFRFs (docs/python.md)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::out_of_range& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<Model>(m, "Model", "A model: its network and parameter values (docs/model_format.md)")
      .def_static("load", &Model::Load, py::arg("path"), "Load a model file (YAML)")
      .def_static("from_yaml", &Model::FromYaml, py::arg("text"), py::arg("name") = "<string>",
                  "A model from YAML text; `name` names it in messages (and resolves a variant's base)")
      .def_property_readonly("name", [](const Model& x) { return x.model.network->name; })
      .def_property_readonly("parameters",
                             [](const Model& x) {
                               std::vector<std::string> v;
                               for (int i = 0; i < x.model.parameters.size(); ++i) v.push_back(x.model.parameters.info(i).path);
                               return v;
                             },
                             "Every parameter path, in the model's order")
      .def("unit", [](const Model& x, const std::string& path) { return x.UnitOf(path, std::nullopt); }, py::arg("path"),
           "The unit the model file wrote the parameter in (its SI unit when none)")
      .def("get", &Model::Get, py::arg("path"), py::arg("unit") = py::none(),
           "A parameter's value in `unit` (default: the unit the model file wrote it in)")
      .def("set", &Model::Set, py::arg("path"), py::arg("value"), py::arg("unit") = py::none(),
           "Set a parameter's value given in `unit` (default: the file's unit); sign rules are checked")
      .def("frf", &Model::Frf, py::arg("freqs"), py::arg("speed") = 0.0, py::arg("mean_torque") = 0.0, py::arg("amplitude") = 1.0,
           py::arg("clutch") = "locked",
           "The linear TTFRF at frequencies (Hz) and an operating point (speed rpm, mean torque Nm, dynamic torque "
           "amplitude Nm for the describing functions): dict of numpy arrays frequency_Hz, magnitude, phase_deg, value")
      .def("modes", &Model::Modes, py::arg("speed") = 0.0, py::arg("mean_torque") = 0.0, py::arg("amplitude") = 1.0,
           py::arg("clutch") = "locked", "The modes (fn_Hz, zeta, kind, dominant, eigenvalue) of the linearised model")
      .def("simulate", &Model::Simulate, py::arg("duration"), py::arg("interval") = 1e-3, py::arg("signals") = py::none(),
           py::arg("rtol") = ttfit::models::kFreeSimulationRtol,
           "A free time simulation (CVODE) from the model file's initial conditions: dict of numpy arrays, 'time' and "
           "one per signal (default: every sensor). Every state's absolute tolerance is rtol times its scale (1e-2 rad, "
           "1 rad/s, the element's)")
      .def("virtual_test", &VirtualTest, py::arg("plan"), py::arg("threads") = 0,
           "The model measured as the rig would with a test plan (PLAN.yaml): a Dataset")
      .def("yaml", &Model::Yaml, "The model file's text with the current values written in (comments and layout kept)")
      .def("write", [](const Model& x, const std::string& path) {
             const std::string t = x.Yaml();
             std::ofstream o(path, std::ios::binary);
             if (!o || !(o << t)) throw std::runtime_error(fmt::format("{}: cannot write", path));
           }, py::arg("path"), "Write yaml() to a file");

  py::class_<Dataset>(m, "Dataset", "A ttfit-dataset (docs/dataset_format.md)")
      .def_static("read", &Dataset::Read, py::arg("path"), "Read .h5, .csv, .uff/.unv (UFF58) or .mat (with its sidecar)")
      .def("write", &Dataset::Write, py::arg("path"), py::arg("uff_binary") = false,
           "Write .h5, .csv or .uff/.unv (UFF58 ASCII, binary with uff_binary) atomically, validated")
      .def_property_readonly("hardware", [](const Dataset& d) { return d.ds.hardware; })
      .def_property_readonly("points", &Dataset::Points, "Every point as a dict of its fields (numpy arrays)")
      .def("point", &Dataset::Point, py::arg("id"), "One point by id")
      .def("__len__", [](const Dataset& d) { return d.ds.points.size(); });
  m.def("read_dataset", &Dataset::Read, py::arg("path"), "Dataset.read");

  m.def("fit", &Fit, py::arg("calib"), py::arg("out") = py::none(), py::arg("progress") = py::none(), py::arg("quiet") = false,
        "Fit a CALIB.yaml (docs/calibration_format.md); returns fit.json as a dict; `out` also writes the fit's files "
        "(fit.json, fit.mat, parameters.csv, modal_errors.csv, fitted_model.yaml) into that folder; `progress` is called with "
        "each progress line");
  m.def("diagnose", &Diagnose, py::arg("calib"), py::arg("jobs") = 2, py::arg("progress") = py::none(),
        "One diagnosis round of a CALIB.yaml (docs/diagnosis.md); returns diagnosis.json as a dict");
  m.def("compare", &CompareCall, py::arg("path"), py::arg("dataset") = py::none(), py::arg("model") = py::none(),
        py::arg("out") = py::none(),
        "Where a model fails (docs/compare.md): compare(calib_path) the CALIB's model at its start values, compare(calib_path, "
        "model=path) that model (e.g. a fit's fitted_model.yaml) against the CALIB's data, compare(model_path, dataset=path) "
        "a model against every point and tone; returns compare.json as a dict; `out` writes compare.json and residuals.csv "
        "into that folder");
  m.def("tune", &Tune, py::arg("tune"), py::arg("out") = py::none(), py::arg("progress") = py::none(),
        "Tune the design parameters of a TUNE.yaml (docs/tune_format.md); returns tune.json as a dict; `out` also "
        "writes the tuning's files");
  m.attr("__version__") = ttfit::TtfitVersion();
}
