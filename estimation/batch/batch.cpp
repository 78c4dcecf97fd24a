// Batch fitting (batch.hpp, docs/batch.md).
#include "estimation/batch/batch.hpp"

#include "common/atomic_file.hpp"
#include "common/output_folder.hpp"
#include "common/parallel_for.hpp"
#include "common/provenance.hpp"
#include "common/yaml_text.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "models/config_node.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>

namespace ttfit::batch {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::optional<json> ReadJson(const fs::path& p) {
  const std::string text = ReadBytes(p.string());
  if (text.empty()) return std::nullopt;
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

std::string Resolve(const fs::path& base, const std::string& p) {
  const fs::path q(p);
  return (q.is_absolute() ? q : base / q).lexically_normal().string();
}

bool PlainName(const std::string& id) {
  if (id.empty() || id.size() > 100 || id[0] == '.') return false;
  return std::all_of(id.begin(), id.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; });
}

// "one_stage_td_locked/calibrate_effects.yaml" -> "one_stage_td_locked_effects"
std::string IdOfCalib(const std::string& calib) {
  const fs::path p(calib);
  std::string stem = p.stem().string();
  std::string id = p.parent_path().filename().string();
  if (stem.rfind("calibrate", 0) == 0) stem = stem.substr(9);
  while (!stem.empty() && (stem[0] == '_' || stem[0] == '-')) stem.erase(0, 1);
  if (id.empty()) return stem.empty() ? "calibrate" : stem;
  return stem.empty() ? id : id + "_" + stem;
}

std::vector<std::string> CalibsIn(const fs::path& folder) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(folder, ec)) {
    const std::vector<fs::path> candidates = d.is_directory() ? [&] {
      std::vector<fs::path> v;
      for (const auto& f : fs::directory_iterator(d.path())) v.push_back(f.path());
      return v;
    }()
                                                                : std::vector<fs::path>{d.path()};
    for (const auto& f : candidates) {
      const std::string name = f.filename().string();
      if (name.rfind("calibrate", 0) == 0 && f.extension() == ".yaml" && fs::is_regular_file(f)) out.push_back(f.string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> DatasetsIn(const fs::path& folder) {
  std::vector<std::string> out;
  for (const auto& f : fs::directory_iterator(folder)) {
    const std::string ext = f.path().extension().string();
    if (f.is_regular_file() && (ext == ".h5" || ext == ".hdf5" || ext == ".csv" || ext == ".mat")) out.push_back(f.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

class StopObserver final : public calibration::FitObserver {
 public:
  explicit StopObserver(const BatchOptions& o) : o_(o) {}
  bool ShouldStop() override { return o_.should_stop && o_.should_stop(); }

 private:
  const BatchOptions& o_;
};

struct JobFiles {
  std::vector<std::string> inputs;  // hashed, in order
  std::string dataset;              // the one the job reads ("" when its CALIB does not load)
};

JobFiles FilesOf(const JobSpec& job) {
  JobFiles f;
  f.inputs.push_back(job.calib);
  try {
    calibration::CalibConfig c = calibration::LoadCalibConfig(job.calib);
    calibration::RequireSingleBuild(c, "ttfit batch");
    if (!job.dataset.empty()) c.dataset_path = job.dataset;
    f.dataset = c.dataset_path;
    for (const std::string& p : {c.model_path, c.dataset_path, c.plan_path, c.initial_from}) {
      if (!p.empty()) f.inputs.push_back(p);
    }
  } catch (const std::exception&) {
    if (!job.dataset.empty()) f.inputs.push_back(job.dataset);  // the job will fail and say why
  }
  return f;
}

bool TargetsMet(const calibration::FitResult& r) {
  return std::all_of(r.modal.begin(), r.modal.end(), [](const calibration::ModalRow& m) { return m.fn_pass && m.zeta_pass; });
}

// One job, start to end, into DIR/jobs/<id>/ (published whole). Never throws.
JobOutcome RunJob(const BatchConfig& config, const JobSpec& spec, const std::string& hash, const fs::path& job_dir,
                  const BatchOptions& options, int threads) {
  JobOutcome o;
  o.spec = spec;
  o.inputs_sha256 = hash;
  const auto t0 = std::chrono::steady_clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  json job = {{"format", "ttfit-batch-job"}, {"version", 1}, {"id", spec.id}, {"calib", spec.calib},
              {"dataset", spec.dataset}, {"inputs_sha256", hash}, {"ttfit_version", TtfitVersion()}};
  try {
    OutputFolder folder(job_dir.string(), "fit", true);
    const JobFiles files = FilesOf(spec);
    folder.AddInputs(files.inputs);
    try {
      calibration::CalibConfig cfg = calibration::LoadCalibConfig(spec.calib);
      calibration::RequireSingleBuild(cfg, "ttfit batch");
      if (!spec.dataset.empty()) cfg.dataset_path = spec.dataset;
      if (!config.polish) cfg.polish.enabled = false;
      cfg.solver.threads = threads;
      cfg.solver.progress = false;
      data::Dataset ds = data::ReadDataset(cfg.dataset_path);
      StopObserver stop(options);
      const calibration::FitOutcome out = calibration::Fit(cfg, models::LoadModel(cfg.model_path), ds, {}, &stop);
      if (out.summary.termination == calibration::Termination::kUserInterrupt || (options.should_stop && options.should_stop())) {
        folder.Discard();
        o.status = JobStatus::Interrupted;
        o.reason = "interrupted";
        o.seconds = seconds();
        return o;
      }
      const std::string staging = folder.Staging().string();
      calibration::WriteFitOutputs(staging, out);
      try {  // as ttfit fit: a fitted model that cannot be evaluated again leaves compare.json out
        diagnosis::Comparison c = diagnosis::Compare(*out.problem, out.result.full_params_si, diagnosis::CompareOptionsFor(cfg));
        c.calib = cfg.source;
        diagnosis::WriteCompareOutputs(staging, c);
      } catch (const std::exception& e) {
        job["warning"] = "no compare.json: " + EscapeControl(e.what());
      }
      const bool met = TargetsMet(out.result);
      o.status = out.result.converged ? JobStatus::Done : JobStatus::NotConverged;
      if (!out.result.converged) o.reason = out.summary.BriefReport();
      job["converged"] = out.result.converged;
      job["targets_met"] = met;
      job["rms_error_db"] = out.result.rms_error_db;
      if (options.diagnose && !met) {
        // which effect is missing: one round, linear, with the virtual-test confirmation
        diagnosis::DiagnoseOptions dopt;
        dopt.jobs = 1;
        dopt.should_stop = options.should_stop;
        const diagnosis::Stage stage = diagnosis::LoadStage(spec.calib, ds, dopt);
        const diagnosis::Round round = diagnosis::DiagnoseStage(stage, ds, dopt);
        if (options.should_stop && options.should_stop()) {  // a partial round is no diagnosis
          folder.Discard();
          o.status = JobStatus::Interrupted;
          o.reason = "interrupted";
          o.seconds = seconds();
          return o;
        }
        WriteFileAtomically((fs::path(staging) / "diagnosis.json").string(), diagnosis::DiagnosisJson({stage}, {round}));
        json cands = json::array();
        for (size_t i = 0; i < round.candidates.size() && i < 3; ++i) {
          const auto& s = round.candidates[i];
          cands.push_back({{"rank", i + 1}, {"effect", s.candidate.effect}, {"target", s.candidate.target},
                           {"delta_bic", s.evaluated ? json(s.delta_bic) : json(nullptr)}, {"plausible", s.plausible},
                           {"sentence", s.evaluated ? s.sentence : s.failure}});
        }
        job["diagnosis"] = {{"verdict", round.verdict}, {"winner", round.winner >= 0 ? json(round.winner + 1) : json(nullptr)},
                            {"candidates", cands}};
      }
    } catch (const std::exception& e) {
      folder.Discard();  // nothing of a half-done job survives: its folder holds job.json only
      if (options.should_stop && options.should_stop()) {  // stopped inside a stage that throws
        o.status = JobStatus::Interrupted;
        o.reason = "interrupted";
        o.seconds = seconds();
        return o;
      }
      o.status = JobStatus::Failed;
      o.reason = EscapeControl(e.what());
    }
    o.seconds = seconds();
    job["status"] = ToString(o.status);
    job["reason"] = o.reason;
    job["seconds"] = o.seconds;
    WriteFileAtomically((folder.Staging() / "job.json").string(), job.dump(2) + "\n");
    folder.Publish("complete");
  } catch (const std::exception& e) {  // the folder itself could not be written
    o.status = JobStatus::Failed;
    o.reason = EscapeControl(e.what());
    o.seconds = seconds();
  }
  return o;
}

}  // namespace

BatchLock::BatchLock(const std::string& dir_text) {
  const fs::path p = fs::path(dir_text) / ".ttfit-batch.lock";
  fd_ = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(p.string() + ": cannot be created: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(dir_text + ": is being written by another batch (its lock " + p.string() + " is held)");
  }
}

BatchLock::~BatchLock() {
  if (fd_ >= 0) ::close(fd_);
}

const char* ToString(JobStatus s) {
  switch (s) {
    case JobStatus::Done: return "done";
    case JobStatus::NotConverged: return "not converged";
    case JobStatus::UpToDate: return "up to date";
    case JobStatus::Failed: return "failed";
    case JobStatus::Interrupted: return "interrupted";
    case JobStatus::NotRun: return "not run";
  }
  return "?";
}

int BatchOutcome::failures() const {
  int n = 0;
  for (const JobOutcome& j : jobs) {
    n += j.status == JobStatus::Failed || j.status == JobStatus::NotConverged ||
         (j.status == JobStatus::UpToDate && !j.reason.empty());
  }
  return n;
}

BatchConfig LoadBatchConfig(const std::string& path) {
  const models::ConfigNode root = models::ConfigNode::LoadFile(path);
  if (!root.IsMap()) root.Fail("a BATCH file is a mapping (name:, jobs: | calibs: | template: + datasets:)");
  root.CheckKeys({"name", "description", "jobs", "calibs", "template", "datasets", "polish"});
  BatchConfig b;
  b.source = path;
  const fs::path base = fs::path(path).parent_path();
  b.name = root.String("name", fs::path(path).stem().string());
  if (auto p = root.Optional("polish")) {
    const std::string v = p->Scalar();
    if (v != "true" && v != "false") p->Fail(fmt::format("polish must be true or false (got '{}')", v));
    b.polish = v == "true";
  }
  const int forms = root.Has("jobs") + root.Has("calibs") + root.Has("template");
  if (forms != 1) {
    root.Fail("give exactly one of jobs: (a list of CALIBs), calibs: (a folder of them) or template: with datasets:");
  }
  const auto need_file = [](const std::string& p, const models::ConfigNode& n, const char* what) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) n.Fail(fmt::format("{} '{}' does not exist", what, p));
  };
  if (auto jobs = root.Optional("jobs")) {
    if (!jobs->IsSequence()) jobs->Fail("jobs is a list of {calib: FILE, id: NAME}");
    for (const auto& it : jobs->Items()) {
      JobSpec j;
      j.where = it.Where();
      if (it.IsScalar()) {
        j.calib = Resolve(base, it.Scalar());
      } else {
        it.CheckKeys({"calib", "id", "dataset"});
        j.calib = Resolve(base, it.String("calib"));
        if (it.Has("dataset")) {
          j.dataset = Resolve(base, it.String("dataset"));
          need_file(j.dataset, it.Child("dataset"), "dataset");
        }
        j.id = it.String("id", "");
      }
      need_file(j.calib, it, "CALIB");
      if (j.id.empty()) j.id = IdOfCalib(j.calib);
      b.jobs.push_back(j);
    }
  } else if (auto folder = root.Optional("calibs")) {
    const std::string dir = Resolve(base, folder->Scalar());
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) folder->Fail(fmt::format("'{}' is not a folder", dir));
    for (const std::string& c : CalibsIn(dir)) b.jobs.push_back({IdOfCalib(c), c, "", folder->Where()});
    if (b.jobs.empty()) folder->Fail(fmt::format("no calibrate*.yaml in '{}' or its subfolders", dir));
  } else {
    const models::ConfigNode t = root.Child("template");
    const std::string calib = Resolve(base, t.Scalar());
    need_file(calib, t, "CALIB template");
    const models::ConfigNode ds = root.Child("datasets");
    std::vector<std::string> files;
    if (ds.IsScalar()) {
      const std::string dir = Resolve(base, ds.Scalar());
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) ds.Fail(fmt::format("'{}' is not a folder (or give a list of datasets)", dir));
      files = DatasetsIn(dir);
      if (files.empty()) ds.Fail(fmt::format("no dataset (.h5, .hdf5, .csv, .mat) in '{}'", dir));
    } else {
      for (const auto& it : ds.Items()) {
        files.push_back(Resolve(base, it.Scalar()));
        need_file(files.back(), it, "dataset");
      }
    }
    for (const std::string& f : files) {
      // the hardware id comes from the dataset itself
      std::string id;
      try {
        id = data::ReadDataset(f).hardware;
      } catch (const std::exception& e) {
        ds.Fail(fmt::format("dataset '{}' cannot be read: {}", f, e.what()));
      }
      if (id.empty()) id = fs::path(f).stem().string();
      b.jobs.push_back({id, calib, f, ds.Where()});
    }
  }
  if (b.jobs.empty()) root.Fail("the batch has no jobs");
  std::set<std::string> ids;
  for (const JobSpec& j : b.jobs) {
    if (!PlainName(j.id)) {
      throw std::invalid_argument(fmt::format("{}: job id '{}' must be a plain name (letters, digits, '_', '-', '.')",
                                              j.where, EscapeControl(j.id)));
    }
    if (!ids.insert(j.id).second) {
      throw std::invalid_argument(fmt::format("{}: job id '{}' is used twice (give the jobs an id: each)", j.where, j.id));
    }
  }
  return b;
}

namespace {

// What the build that fits is: its version and git commit; a build from a tree with uncommitted
// changes ("+dirty") also by its executable's bytes, so a rebuilt binary reruns every job.
const std::string& BuildFingerprint() {
  static const std::string fp = [] {
    std::string f = fmt::format("ttfit {} {}", TtfitVersion(), TtfitGitCommit());
    if (std::string(TtfitGitCommit()).find("dirty") != std::string::npos || std::string(TtfitGitCommit()) == "unknown") {
      f += " " + Sha256(ReadBytes("/proc/self/exe"));
    }
    return f;
  }();
  return fp;
}

}  // namespace

std::string JobInputsHash(const BatchConfig& config, const JobSpec& job, const BatchOptions& options) {
  std::string all = fmt::format("{}\npolish {}\ndiagnose {}\n", BuildFingerprint(), config.polish, options.diagnose);
  // the files' bytes in their roles (CALIB, model, dataset, plan, initial_from), not their paths:
  // the same batch named by another path is the same batch
  const std::vector<std::string> files = FilesOf(job).inputs;
  for (size_t i = 0; i < files.size(); ++i) all += fmt::format("{} {}\n", i, Sha256(ReadBytes(files[i])));
  return Sha256(all);
}

namespace {

// Bad --only ids are bad input, refused before DIR is created; then DIR/jobs is made.
void CheckOnlyAndMakeDir(const BatchConfig& config, const fs::path& dir, const BatchOptions& options) {
  for (const std::string& id : options.only) {
    if (std::none_of(config.jobs.begin(), config.jobs.end(), [&](const JobSpec& j) { return j.id == id; })) {
      std::string ids;
      for (const JobSpec& j : config.jobs) ids += (ids.empty() ? "" : ", ") + j.id;
      throw std::invalid_argument(fmt::format("--only: '{}' is not a job of {} (jobs: {})", id, config.source, ids));
    }
  }
  std::error_code ec;
  fs::create_directories(dir / "jobs", ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot be created: " + ec.message());
}

}  // namespace

BatchOutcome PlanBatch(const BatchConfig& config, const std::string& dir_text, const BatchOptions& options,
                       std::vector<size_t>& pending) {
  const fs::path dir(dir_text);
  CheckOnlyAndMakeDir(config, dir, options);
  BatchOutcome outcome;
  outcome.jobs.resize(config.jobs.size());
  pending.clear();
  for (size_t i = 0; i < config.jobs.size(); ++i) {
    const JobSpec& spec = config.jobs[i];
    JobOutcome& o = outcome.jobs[i];
    o.spec = spec;
    o.inputs_sha256 = JobInputsHash(config, spec, options);
    const bool selected = options.only.empty() || std::find(options.only.begin(), options.only.end(), spec.id) != options.only.end();
    const fs::path jd = dir / "jobs" / spec.id;
    const std::optional<json> manifest = ReadJson(jd / "manifest.json");
    const std::optional<json> job = ReadJson(jd / "job.json");
    const bool complete = manifest && manifest->value("status", "") == "complete" && job &&
                          job->value("inputs_sha256", "") == o.inputs_sha256;
    const std::string was = job ? job->value("status", "") : "";
    if (complete && (was == "done" || was == "not converged")) {
      o.status = JobStatus::UpToDate;  // the same inputs give the same fit
      o.reason = job->value("reason", "");
      continue;
    }
    if (!selected) continue;  // NotRun
    pending.push_back(i);
  }
  return outcome;
}

JobOutcome RunBatchJob(const BatchConfig& config, size_t index, const std::string& dir, const BatchOptions& options,
                       int threads) {
  const JobSpec& spec = config.jobs.at(index);
  return RunJob(config, spec, JobInputsHash(config, spec, options), fs::path(dir) / "jobs" / spec.id, options, threads);
}

BatchOutcome RunBatch(const BatchConfig& config, const std::string& dir_text, const BatchOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path dir(dir_text);
  CheckOnlyAndMakeDir(config, dir, options);
  // a whole batch locks DIR; --only tasks (a cluster array) lock only their job folders, so
  // many run side by side in one DIR
  std::optional<BatchLock> lock;
  if (options.only.empty()) lock.emplace(dir.string());
  std::vector<size_t> pending;
  BatchOutcome outcome = PlanBatch(config, dir_text, options, pending);
  const int workers = std::max(1, std::min<int>(options.jobs, static_cast<int>(std::max<size_t>(pending.size(), 1))));
  const int threads = std::max(1, options.threads / workers);
  const long up_to_date = std::count_if(outcome.jobs.begin(), outcome.jobs.end(),
                                        [](const JobOutcome& j) { return j.status == JobStatus::UpToDate; });
  if (workers > 1) {
    // A dataset read checks an HDF5 file in a forked child first, which is safe only while this
    // process has one thread (data/h5_util.hpp): every job's dataset is read once now, before
    // the workers start, and their reads skip the check. A file that fails here fails its job
    // there, with the reason.
    std::set<std::string> datasets;
    for (const size_t i : pending) datasets.insert(FilesOf(config.jobs[i]).dataset);
    datasets.erase("");
    for (const std::string& dataset : datasets) {
      try {
        (void)data::ReadDataset(dataset);
      } catch (const std::exception&) {
      }
    }
  }
  std::mutex mu;
  int finished = 0, failed = 0;
  double job_seconds = 0;
  std::atomic<int> running{0};
  ParallelFor(pending.size(), workers, [&](size_t k) {
    const size_t i = pending[k];
    if (options.should_stop && options.should_stop()) {
      outcome.jobs[i].status = JobStatus::Interrupted;
      return;
    }
    ++running;
    JobOutcome o = RunJob(config, config.jobs[i], outcome.jobs[i].inputs_sha256, dir / "jobs" / config.jobs[i].id, options, threads);
    --running;
    std::lock_guard<std::mutex> g(mu);
    outcome.jobs[i] = o;
    ++finished;
    failed += o.status == JobStatus::Failed || o.status == JobStatus::NotConverged;
    job_seconds += o.seconds;
    if (options.progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int left = static_cast<int>(pending.size()) - finished;
      const double estimate = finished > 0 ? job_seconds / finished * left / workers : 0;
      options.progress(fmt::format("batch: {}/{} run ({} failed), {} running, {} up to date, {:.0f} s elapsed{}  [{} {}{}]",
                                   finished, pending.size(), failed, running.load(), up_to_date, elapsed,
                                   left > 0 ? fmt::format(", ~{:.0f} s left", estimate) : std::string(), o.spec.id,
                                   ToString(o.status), o.reason.empty() ? "" : ": " + o.reason));
    }
  });
  outcome.interrupted = std::any_of(outcome.jobs.begin(), outcome.jobs.end(),
                                    [](const JobOutcome& j) { return j.status == JobStatus::Interrupted; }) ||
                        (options.should_stop && options.should_stop());
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return outcome;
}

}  // namespace ttfit::batch
