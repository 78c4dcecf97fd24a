// ttfit batch interrupted and resumed, as a user kills it: a batch of three shipped campaigns
// (--jobs 1) gets SIGINT once its first job's folder is complete; it exits 130 with the first
// job kept whole and the running one left out; the rerun does not redo the first job, completes
// the others, and the combined tables hold all three.
#include "tests/cli/run_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;

TEST(BatchResume, KilledAfterTheFirstJobTheRerunDoesOnlyTheRest) {
  const fs::path work = ttfit::testing::TempPath("batchresume", "kill");
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path c = kRoot / "configs/campaigns";
  std::ofstream(work / "b.yaml") << "name: three\npolish: false\njobs:\n"
                                 << "  - {id: td, calib: " << (c / "one_stage_td_locked/calibrate.yaml").string() << "}\n"
                                 << "  - {id: two_stage, calib: " << (c / "two_stage_td_locked/calibrate_effects.yaml").string() << "}\n"
                                 << "  - {id: sun, calib: " << (c / "ptva_sun/calibrate.yaml").string() << "}\n";
  const fs::path out = work / "out";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open((work / "log.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(kBin.c_str(), kBin.c_str(), "batch", (work / "b.yaml").c_str(), "--out", out.c_str(), "--jobs", "1",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // the first job's folder appears whole (manifest.json is written last)
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(600);
  while (!fs::exists(out / "jobs/td/manifest.json") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(fs::exists(out / "jobs/td/manifest.json")) << ReadFile(work / "log.txt");
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const std::string log = ReadFile(work / "log.txt");
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 130) << log;
  EXPECT_THAT(log, HasSubstr("ttfit batch: interrupted by SIGINT; completed jobs are kept"));
  EXPECT_EQ(json::parse(ReadFile(out / "jobs/td/job.json"))["status"], "done");
  EXPECT_FALSE(fs::exists(out / "jobs/two_stage/job.json")) << "the running job is lost, never half-written";
  const auto t_td = fs::last_write_time(out / "jobs/td/job.json");

  std::string text;
  ASSERT_EQ(RunCommand(kBin + " batch " + (work / "b.yaml").string() + " --out " + out.string() + " --jobs 1", &text), 0) << text;
  EXPECT_EQ(fs::last_write_time(out / "jobs/td/job.json"), t_td);  // not redone
  const json b = json::parse(ReadFile(out / "batch.json"));
  ASSERT_EQ(b["jobs"].size(), 3u);
  EXPECT_EQ(b["jobs"][0]["this_run"], "up to date");
  EXPECT_EQ(b["jobs"][1]["this_run"], "done");
  EXPECT_EQ(b["jobs"][2]["this_run"], "done");
  EXPECT_EQ(b["failures"], 0);
  // the combined tables are whole: every job's parameters in one table
  const std::string header = ReadFile(out / "parameters.csv").substr(0, ReadFile(out / "parameters.csv").find('\n'));
  EXPECT_EQ(header, "parameter,unit,td,td_std_error,td_flags,two_stage,two_stage_std_error,two_stage_flags,sun,sun_std_error,sun_flags");
  EXPECT_EQ(json::parse(ReadFile(out / "manifest.json"))["status"], "complete");
  fs::remove_all(work);
}

}  // namespace

namespace {

// --diagnose: a job that misses its targets (the shipped baseline with ζ within 5 %: its
// -10.9 % at 2000 rpm fails) is diagnosed, and the batch names the missing effect; a job that
// meets them is not.
TEST(BatchDiagnose, TheJobThatMissesItsTargetsGetsItsMissingEffect) {
  const fs::path work = ttfit::testing::TempPath("batchdiag", "diag");
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path camp = kRoot / "configs/campaigns/one_stage_td_locked";
  std::string calib = ReadFile(camp / "calibrate.yaml");
  for (const char* key : {"model: ", "dataset: ", "plan: "}) {
    const size_t at = calib.find(std::string("\n") + key);
    ASSERT_NE(at, std::string::npos) << key;
    const size_t v = at + 1 + std::string(key).size();
    const size_t end = calib.find_first_of(" \n", v);
    calib.replace(v, end - v, (camp / calib.substr(v, end - v)).lexically_normal().string());
  }
  const size_t t = calib.find("\ntargets:");
  ASSERT_NE(t, std::string::npos);
  calib.replace(t + 1, calib.find('\n', t + 1) - t - 1, "targets: {fn_pct: 10, zeta_pct: 5}");
  std::ofstream(work / "tight.yaml") << calib;
  std::ofstream(work / "b.yaml") << "jobs:\n  - {id: tight, calib: tight.yaml}\n  - {id: sun, calib: "
                                 << (kRoot / "configs/campaigns/ptva_sun/calibrate.yaml").string() << "}\n";
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " batch " + (work / "b.yaml").string() + " --out " + (work / "out").string() + " --diagnose --quiet", &text), 0)
      << text;
  const json tight = json::parse(ReadFile(work / "out/jobs/tight/job.json"));
  EXPECT_EQ(tight["targets_met"], false);
  ASSERT_TRUE(tight.contains("diagnosis")) << tight.dump(2);
  EXPECT_EQ(tight["diagnosis"]["candidates"][0]["effect"], "speed_friction");
  EXPECT_THAT(tight["diagnosis"]["verdict"].get<std::string>(), HasSubstr("speed_friction on damper_fric"));
  EXPECT_TRUE(fs::exists(work / "out/jobs/tight/diagnosis.json"));
  const json sun = json::parse(ReadFile(work / "out/jobs/sun/job.json"));
  EXPECT_EQ(sun["targets_met"], true);
  EXPECT_FALSE(sun.contains("diagnosis"));
  EXPECT_THAT(ReadFile(work / "out/summary.md"), HasSubstr("## Diagnosis of the jobs that miss their targets\n\n- **tight**: "));
  fs::remove_all(work);
}

}  // namespace

namespace {

// The MPI form: `mpirun -n 2 ttfit batch --mpi` (rank 0 hands out the jobs, rank 1 fits them)
// gives the same combined tables as the threaded form, byte for byte, and a rerun under mpirun
// finds every job up to date.
TEST(BatchMpi, MpirunGivesTheThreadedFormsTables) {
  const fs::path work = ttfit::testing::TempPath("batchmpi", "mpi");
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path c = kRoot / "configs/campaigns";
  std::ofstream(work / "b.yaml") << "name: mpi\njobs:\n"
                                 << "  - {id: td, calib: " << (c / "one_stage_td_locked/calibrate.yaml").string() << "}\n"
                                 << "  - {id: sun, calib: " << (c / "ptva_sun/calibrate.yaml").string() << "}\n"
                                 << "  - {id: ring, calib: " << (c / "ptva_ring/calibrate.yaml").string() << "}\n";
  const std::string mpirun = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 mpirun -n 2 ";
  std::string text;
  ASSERT_EQ(RunCommand(mpirun + kBin + " batch " + (work / "b.yaml").string() + " --out " + (work / "mpi").string() + " --mpi", &text), 0)
      << text;
  EXPECT_THAT(text, HasSubstr("batch (mpi, 2 ranks): 3/3 run (0 failed)"));
  ASSERT_EQ(RunCommand(kBin + " batch " + (work / "b.yaml").string() + " --out " + (work / "threads").string() + " --jobs 2 --quiet", &text),
            0)
      << text;
  for (const char* f : {"parameters.csv", "modal_errors.csv", "parameters.md", "modal_errors.md"}) {
    EXPECT_EQ(ReadFile(work / "mpi" / f), ReadFile(work / "threads" / f)) << f;
  }
  ASSERT_EQ(RunCommand(mpirun + kBin + " batch " + (work / "b.yaml").string() + " --out " + (work / "mpi").string() + " --mpi --quiet", &text),
            0)
      << text;
  const json b = json::parse(ReadFile(work / "mpi/batch.json"));
  for (const auto& j : b["jobs"]) EXPECT_EQ(j["this_run"], "up to date") << j["id"];
  fs::remove_all(work);
}

}  // namespace
