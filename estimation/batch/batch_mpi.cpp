// The MPI form of a batch (batch.hpp RunBatchMpi): rank 0 plans and hands out jobs one at a
// time, ranks 1..K-1 run them into the shared DIR. Messages are short JSON texts:
//   worker -> 0: {"ready": true} first, then {"index", "status", "reason", "seconds"} per job
//   0 -> worker: {"index": i} (run job i) or {"stop": true}
// Built with MPI when CMake finds it (TTFIT_HAVE_MPI); otherwise the functions say so.
#include "estimation/batch/batch.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>

#ifdef TTFIT_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only (Open MPI would pull its deprecated C++ bindings)
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace ttfit::batch {

#ifdef TTFIT_HAVE_MPI
namespace {

using json = nlohmann::json;
constexpr int kTag = 7;

void Send(const json& j, int to) {
  const std::string s = j.dump();
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, kTag, MPI_COMM_WORLD);
}

json Receive(int from, int* source) {
  MPI_Status st;
  MPI_Probe(from, kTag, MPI_COMM_WORLD, &st);
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  std::string s(static_cast<size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, st.MPI_SOURCE, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (source) *source = st.MPI_SOURCE;
  return json::parse(s);
}

JobStatus StatusOf(const std::string& s) {
  for (JobStatus st : {JobStatus::Done, JobStatus::NotConverged, JobStatus::UpToDate, JobStatus::Failed, JobStatus::Interrupted}) {
    if (s == ToString(st)) return st;
  }
  return JobStatus::NotRun;
}

}  // namespace

bool MpiAvailable() { return true; }

MpiSession::MpiSession(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { MPI_Finalize(); }

BatchOutcome RunBatchMpi(const BatchConfig& config, const std::string& dir, const BatchOptions& options) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size == 1) return RunBatch(config, dir, options);
  if (rank != 0) {
    // a worker: one job at a time, one solver thread (the ranks share the machine's cores).
    // RunBatchJob never throws; anything else that does (out of memory, a broken message) would
    // leave rank 0 waiting for ever, so it ends the whole run instead.
    try {
      Send({{"ready", true}}, 0);
      for (;;) {
        const json m = Receive(0, nullptr);
        if (m.contains("stop")) return {};
        const size_t i = m.at("index").get<size_t>();
        const JobOutcome o = RunBatchJob(config, i, dir, options, 1);
        Send({{"index", i}, {"status", ToString(o.status)}, {"reason", o.reason}, {"seconds", o.seconds}}, 0);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ttfit batch: error: MPI rank %d: %s\n", rank, e.what());
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<size_t> pending;
  std::optional<BatchLock> lock;
  BatchOutcome outcome;
  std::exception_ptr failure;  // rethrown as it was (bad --only stays bad input) once the workers stop
  try {
    outcome = PlanBatch(config, dir, options, pending);  // checks --only, makes DIR/jobs
    if (options.only.empty()) lock.emplace(dir);        // as RunBatch: --only tasks lock their job only
  } catch (...) {
    failure = std::current_exception();
  }
  size_t next = 0, finished = 0;
  int failed = 0, stopped = 0;
  // every worker gets work or the stop; results come back in any order
  try {
  while (stopped < size - 1) {
    int from = 0;
    const json m = Receive(MPI_ANY_SOURCE, &from);
    if (m.contains("index")) {
      const size_t i = m["index"].get<size_t>();
      JobOutcome& o = outcome.jobs[i];
      o.status = StatusOf(m["status"].get<std::string>());
      o.reason = m["reason"].get<std::string>();
      o.seconds = m["seconds"].get<double>();
      ++finished;
      failed += o.status == JobStatus::Failed || o.status == JobStatus::NotConverged;
      if (options.progress) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        options.progress(fmt::format("batch (mpi, {} ranks): {}/{} run ({} failed), {:.0f} s elapsed  [{} {}{}]", size, finished,
                                     pending.size(), failed, elapsed, o.spec.id, ToString(o.status),
                                     o.reason.empty() ? "" : ": " + o.reason));
      }
    }
    const bool stop = failure || next >= pending.size() || (options.should_stop && options.should_stop());
    if (stop) {
      Send({{"stop", true}}, from);
      ++stopped;
    } else {
      Send({{"index", pending[next++]}}, from);
    }
  }
  } catch (const std::exception& e) {  // the workers would wait for ever
    std::fprintf(stderr, "ttfit batch: error: MPI rank 0: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  if (failure) std::rethrow_exception(failure);
  for (size_t k = next; k < pending.size(); ++k) outcome.jobs[pending[k]].status = JobStatus::Interrupted;
  outcome.interrupted = std::any_of(outcome.jobs.begin(), outcome.jobs.end(),
                                    [](const JobOutcome& j) { return j.status == JobStatus::Interrupted; }) ||
                        (options.should_stop && options.should_stop());
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return outcome;
}

#else

bool MpiAvailable() { return false; }
MpiSession::MpiSession(int*, char***) { throw std::runtime_error("--mpi: this ttfit was built without MPI (libopenmpi-dev)"); }
MpiSession::~MpiSession() = default;
BatchOutcome RunBatchMpi(const BatchConfig&, const std::string&, const BatchOptions&) {
  throw std::runtime_error("--mpi: this ttfit was built without MPI (libopenmpi-dev)");
}

#endif

}  // namespace ttfit::batch
