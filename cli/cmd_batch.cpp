// ttfit batch BATCH.yaml --out DIR: fit every job of a batch into DIR/jobs/<id>/ (resumable),
// then the combined tables across the hardware (docs/batch.md). Parses the arguments, calls
// batch::RunBatch and batch::WriteCombined, prints progress and the summary. No physics.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/interrupt.hpp"
#include "estimation/batch/batch.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

namespace ttfit::cli {
namespace {

struct BatchArgs {
  std::string batch;
  std::string out;
  int jobs = 1;
  bool diagnose = false;
  bool list = false;
  bool quiet = false;
  bool mpi = false;
  std::vector<std::string> only;
};

int RunBatchCommand(const BatchArgs& a) {
  const batch::BatchConfig cfg = batch::LoadBatchConfig(a.batch);
  if (a.list) {
    // one job a line: id, CALIB, dataset ("-" = the CALIB's): the list a cluster array runs
    for (const auto& j : cfg.jobs) std::printf("%s\t%s\t%s\n", j.id.c_str(), j.calib.c_str(), j.dataset.empty() ? "-" : j.dataset.c_str());
    return kExitOk;
  }
  if (a.out.empty()) throw std::invalid_argument("--out: required (the batch folder; a rerun into it resumes)");
  std::vector<std::string> inputs = {a.batch};
  for (const auto& j : cfg.jobs) inputs.push_back(j.calib);
  CheckOutputFolderHoldsNoInput("--out", a.out, inputs);
  const InterruptGuard interrupt;
  batch::BatchOptions o;
  o.jobs = a.jobs;
  o.threads = std::max(1u, std::thread::hardware_concurrency());
  o.diagnose = a.diagnose;
  o.only = a.only;
  o.should_stop = [] { return InterruptGuard::Requested(); };
  if (!a.quiet) o.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  std::optional<batch::MpiSession> mpi;
  if (a.mpi) {
    mpi.emplace(nullptr, nullptr);
    if (mpi->rank() != 0) {  // a worker: runs what rank 0 hands out, prints nothing
      o.progress = nullptr;
      batch::RunBatchMpi(cfg, a.out, o);
      return kExitOk;
    }
  }
  const batch::BatchOutcome r = a.mpi ? batch::RunBatchMpi(cfg, a.out, o) : batch::RunBatch(cfg, a.out, o);
  if (!a.only.empty()) {
    // one task of many: the combined tables are the final run's (every job then up to date)
    for (const auto& j : r.jobs) {
      if (j.status != batch::JobStatus::NotRun) {
        std::fputs(fmt::format("{}: {}{}\n", j.spec.id, batch::ToString(j.status), j.reason.empty() ? "" : ": " + j.reason).c_str(), stdout);
      }
    }
    std::fputs(fmt::format("ttfit batch: --only: no combined tables; run ttfit batch {} --out {} when every task is done\n",
                           a.batch, a.out)
                   .c_str(),
               stdout);
    return r.interrupted ? 128 + (InterruptGuard::Signal() ? InterruptGuard::Signal() : 2) : (r.failures() > 0 ? kExitFailure : kExitOk);
  }
  const std::string summary = batch::WriteCombined(cfg, a.out, r);
  if (!a.quiet) std::fputs(summary.c_str(), stdout);
  std::fputs(fmt::format("batch {}: {} jobs, {} failed, {:.1f} s; results in {}/ (summary.md, parameters.csv/.md, "
                         "modal_errors.csv/.md, table_*.csv/.md, batch.json, jobs/<id>/)\n",
                         cfg.name, r.jobs.size(), r.failures(), r.seconds, a.out)
                 .c_str(),
             stdout);
  if (r.interrupted) {
    std::fprintf(stderr, "ttfit batch: interrupted by %s; completed jobs are kept, a rerun into %s does the rest\n",
                 InterruptGuard::SignalName(), a.out.c_str());
    return 128 + (InterruptGuard::Signal() ? InterruptGuard::Signal() : 2);
  }
  if (r.failures() > 0) {
    std::string which;
    for (const auto& j : r.jobs) {
      const bool failed = j.status == batch::JobStatus::Failed || j.status == batch::JobStatus::NotConverged ||
                          (j.status == batch::JobStatus::UpToDate && !j.reason.empty());
      if (failed) which += fmt::format("\n  {}: {}", j.spec.id, j.reason);
    }
    std::fprintf(stderr, "ttfit batch: %d job%s failed:%s\n", r.failures(), r.failures() == 1 ? "" : "s", which.c_str());
    return kExitFailure;
  }
  return kExitOk;
}

const RegisterCommand reg("batch",
                          "Fit every job of a batch (CALIBs, a folder of them, or a template over datasets) into "
                          "DIR/jobs/<id>/, resumable; combined parameter, modal-error and table files across the "
                          "hardware",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<BatchArgs>();
                            sub.add_option("batch", o->batch, "Batch file (BATCH.yaml)")->required()->check(CLI::ExistingFile);
                            sub.add_option("--out", o->out, "Batch folder; a rerun into it skips the jobs that are up to date");
                            sub.add_option("--jobs", o->jobs, "Jobs at a time (threads are shared among them)")
                                ->check(Integer(1, 256))
                                ->capture_default_str();
                            sub.add_flag("--diagnose", o->diagnose,
                                         "Diagnose every job whose fit misses its targets (one round, its ranked effects "
                                         "in the combined output)");
                            sub.add_option("--only", o->only, "Run only this job (repeatable): one task of a cluster array");
                            sub.add_flag("--mpi", o->mpi,
                                         "Run under mpirun: rank 0 hands out the jobs, the other ranks fit them "
                                         "into the shared DIR (--jobs is ignored)");
                            sub.add_flag("--list", o->list, "Print the jobs (id, CALIB, dataset), one a line, and exit");
                            sub.add_flag("--quiet", o->quiet, "No progress lines, no summary");
                            return [o] { return RunBatchCommand(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
