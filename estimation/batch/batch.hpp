// Batch fitting of many hardware builds (docs/batch.md): one calibration per job, each into its
// own folder, resumable, with the combined tables across all the hardware.
//
//   BatchConfig b = LoadBatchConfig("configs/batches/locked_dampers.yaml");
//   BatchOptions o;  o.jobs = 2;
//   BatchOutcome r = RunBatch(b, "out/batch", o);       // jobs/<id>/ each, skipped when up to date
//   WriteCombined(b, "out/batch", r);                   // parameters.csv/.md, modal_errors, tables
//
// A BATCH file lists CALIBs (`jobs:`), a folder of them (`calibs:`), or one CALIB template
// applied to many datasets (`template:` + `datasets:`; the job id is the dataset's hardware
// name). A job's folder DIR/jobs/<id>/ is what `ttfit fit` writes (fit.json, parameters.csv,
// modal_errors.csv, fitted_model.yaml, compare.json, residuals.csv) plus job.json (status,
// reason, the SHA-256 of its inputs), published whole (common/output_folder); a failed job's
// folder holds job.json only. A rerun skips every job whose folder is complete, whose fit ran
// (converged or not) and whose inputs are unchanged: the CALIB, model, dataset, plan and
// initial_from files, the ttfit version and the batch's options that change a fit.
// The combined tables are made from the job folders, so they are whole after any rerun.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace ttfit::batch {

struct JobSpec {
  std::string id;        // the job's folder name under DIR/jobs/
  std::string calib;     // the CALIB file
  std::string dataset;   // "" = the CALIB's own dataset (template jobs name theirs)
  std::string where;     // "batch.yaml:7: jobs[2]" for messages
};

struct BatchConfig {
  std::string source;                // the BATCH file
  std::string name;                  // `name:` (default: the file's stem)
  std::vector<JobSpec> jobs;
  bool polish = true;                // `polish: false` runs the linear fit of every job only
};

// Reads and checks a BATCH file. Throws std::invalid_argument naming the file, line and key:
// unknown keys, no jobs, a missing CALIB or dataset file, ids that repeat or are not plain names.
BatchConfig LoadBatchConfig(const std::string& path);

struct BatchOptions {
  int jobs = 1;                      // jobs at a time
  int threads = 2;                   // threads in all: each job's solver gets threads / jobs (>= 1)
  bool diagnose = false;             // diagnose the jobs whose fit misses its targets
  std::vector<std::string> only;     // run only these job ids (a cluster array task); empty = all
  std::function<void(const std::string&)> progress;  // one line per finished job (may be empty)
  std::function<bool()> should_stop;                  // polled: stop handing out jobs, stop fits
};

enum class JobStatus { Done, NotConverged, UpToDate, Failed, Interrupted, NotRun };
const char* ToString(JobStatus s);  // "done", "not converged", "up to date", "failed", ...

struct JobOutcome {
  JobSpec spec;
  JobStatus status = JobStatus::NotRun;
  std::string reason;                // one line for failed / not converged jobs
  double seconds = 0;                // this run's (0 when up to date)
  std::string inputs_sha256;
};

struct BatchOutcome {
  std::vector<JobOutcome> jobs;      // in the BATCH file's order
  double seconds = 0;
  bool interrupted = false;
  // jobs that failed or whose fit did not converge (this run or, when up to date, before)
  int failures() const;
};

// The SHA-256 of everything a job's result depends on (files as bytes, the ttfit version, the
// options that change the fit). Files that cannot be read count as empty (the job then fails).
std::string JobInputsHash(const BatchConfig& config, const JobSpec& job, const BatchOptions& options);

// Runs every job (or options.only) not up to date, options.jobs at a time. Never throws for a
// job's failure (it is in the outcome); throws std::invalid_argument for an options.only id that
// is not a job, std::runtime_error when DIR cannot be created.
BatchOutcome RunBatch(const BatchConfig& config, const std::string& dir, const BatchOptions& options);

// DIR/batch.json, parameters.csv/.md, modal_errors.csv/.md, table_<prefix>.csv/.md for every
// fitted speed table, summary.md and manifest.json, from the job folders (each written
// atomically). Returns the Markdown summary.
std::string WriteCombined(const BatchConfig& config, const std::string& dir, const BatchOutcome& outcome);

}  // namespace ttfit::batch
