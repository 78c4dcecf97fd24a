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

// Holds DIR/.ttfit-batch.lock (flock) while a batch writes DIR: a second batch on the same DIR
// is refused (std::runtime_error) instead of mixing its jobs in.
class BatchLock {
 public:
  explicit BatchLock(const std::string& dir);
  ~BatchLock();
  BatchLock(const BatchLock&) = delete;
  BatchLock& operator=(const BatchLock&) = delete;

 private:
  int fd_ = -1;
};

// The pieces of RunBatch for other launchers (the MPI form: rank 0 plans and hands out jobs,
// the other ranks run them). PlanBatch checks options.only, creates DIR/jobs and returns the
// outcome with every job's hash and the up-to-date ones marked; `pending` gets the indices to
// run. RunBatchJob runs job `index` into DIR/jobs/<id>/ with `threads` solver threads and never
// throws.
BatchOutcome PlanBatch(const BatchConfig& config, const std::string& dir, const BatchOptions& options,
                       std::vector<size_t>& pending);
JobOutcome RunBatchJob(const BatchConfig& config, size_t index, const std::string& dir, const BatchOptions& options,
                       int threads);

// The MPI form (`mpirun -n K ttfit batch ... --mpi`): call on every rank between MPI_Init and
// MPI_Finalize (MpiSession). Rank 0 holds DIR's lock, skips up-to-date jobs and hands out the
// rest one at a time to ranks 1..K-1, which run them (one solver thread each) into the shared
// DIR; with K = 1 it is RunBatch. Returns the outcome on rank 0 (an empty one on the others).
// Throws std::runtime_error when this ttfit was built without MPI.
BatchOutcome RunBatchMpi(const BatchConfig& config, const std::string& dir, const BatchOptions& options);
bool MpiAvailable();
// MPI_Init / MPI_Finalize for the process; rank() and size() of MPI_COMM_WORLD.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

// DIR/batch.json, parameters.csv/.md, modal_errors.csv/.md, table_<prefix>.csv/.md for every
// fitted speed table, summary.md and manifest.json, from the job folders (each written
// atomically). Returns the Markdown summary.
std::string WriteCombined(const BatchConfig& config, const std::string& dir, const BatchOutcome& outcome);

}  // namespace ttfit::batch
