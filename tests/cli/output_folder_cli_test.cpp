// `ttfit fit --out DIR` never mixes runs: a DIR holding results is refused unless --force, which
// replaces it as a whole; a second writer (DIR.lock held) is refused; staging folders of killed
// runs are removed; an interrupted polish says so and leaves DIR with the linear stage only
// (manifest.json says which), no staging folder.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using ttfit::testing::RunCommand;

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_outdir_" + std::to_string(::getpid()) + "_" + name);
}

std::string DynoFit(const fs::path& out, const std::string& extra = "") {
  return std::string(TTFIT_BINARY) + " fit " + std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/dyno_2dof/calibrate.yaml --out " +
         out.string() + " --quiet" + extra;
}

nlohmann::json Manifest(const fs::path& dir) {
  std::ifstream in(dir / "manifest.json");
  return nlohmann::json::parse(in);
}

// Nothing of the writer is left beside DIR: no staging or replaced folder, no lock file.
void ExpectNothingBeside(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    const std::string n = e.path().filename().string();
    EXPECT_NE(n.rfind(dir.filename().string() + ".", 0), 0u) << "left beside " << dir << ": " << n;
  }
}

TEST(CliOutputFolder, RefusesResultsUnlessForceWhichReplacesTheFolderWhole) {
  const fs::path out = Temp("force");
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCommand(DynoFit(out), &log), 0) << log;
  const auto m = Manifest(out);
  EXPECT_EQ(m["status"], "complete");
  EXPECT_EQ(m["command"], "fit");
  std::set<std::string> listed(m["files"].begin(), m["files"].end());
  EXPECT_EQ(listed, (std::set<std::string>{"fit.json", "fitted_model.yaml", "modal_errors.csv", "parameters.csv"}));
  ExpectNothingBeside(out);
  // again without --force: refused (bad input, exit 2), nothing touched
  std::ofstream(out / "notes.txt") << "another run's file\n";
  const auto t0 = fs::last_write_time(out / "fit.json");
  EXPECT_EQ(RunCommand(DynoFit(out), &log), 2) << log;
  EXPECT_NE(log.find("already holds results of another run"), std::string::npos) << log;
  EXPECT_NE(log.find("--force"), std::string::npos) << log;
  EXPECT_EQ(fs::last_write_time(out / "fit.json"), t0);
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  // --force: the folder is replaced as a whole, so no stale file or linear_fit/ survives
  fs::create_directories(out / "linear_fit");
  std::ofstream(out / "linear_fit" / "fit.json") << "{}\n";
  ASSERT_EQ(RunCommand(DynoFit(out, " --force"), &log), 0) << log;
  EXPECT_FALSE(fs::exists(out / "notes.txt"));
  EXPECT_FALSE(fs::exists(out / "linear_fit"));
  EXPECT_TRUE(fs::exists(out / "fit.json"));
  EXPECT_EQ(Manifest(out)["status"], "complete");
  ExpectNothingBeside(out);
  fs::remove_all(out);
}

TEST(CliOutputFolder, ASecondWriterIsRefusedWhileTheLockIsHeld) {
  const fs::path out = Temp("busy");
  fs::remove_all(out);
  // another run holds DIR.lock (as `ttfit fit` does while it writes DIR)
  const fs::path lock = out.string() + ".lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(::write(fd, "4242\n", 5), 5);
  std::string log;
  EXPECT_EQ(RunCommand(DynoFit(out, " --force"), &log), 1) << log;
  EXPECT_NE(log.find("is being written by another run (pid 4242"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;  // one line
  EXPECT_FALSE(fs::exists(out));
  ::close(fd);  // the other run ends
  fs::remove(lock);
  ASSERT_EQ(RunCommand(DynoFit(out), &log), 0) << log;
  EXPECT_TRUE(fs::exists(out / "fit.json"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
}

TEST(CliOutputFolder, StagingFoldersOfKilledRunsAreRemoved) {
  const fs::path out = Temp("stale");
  fs::remove_all(out);
  const fs::path stale = out.string() + ".staging-999999";
  fs::create_directories(stale / "linear_fit");
  std::ofstream(stale / "fit.json") << "{}\n";
  std::string log;
  ASSERT_EQ(RunCommand(DynoFit(out), &log), 0) << log;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(out / "linear_fit"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
}

// The dyno_2dof CALIB with a time-domain polish (about 2 s of virtual tests) at `calib`.
void WritePolishCalib(const fs::path& calib) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = root / "configs/campaigns/dyno_2dof";
  std::ofstream(calib) << "model: " << (dir / "baseline.yaml").string() << "\n"
                       << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                       << "plan: " << (dir / "plan.yaml").string() << "\n"
                       << "bands: [2, 50]\n"
                       << "parameters:\n"
                       << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n"
                       << "  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}\n"
                       << "polish: {mode: time, bands: [18, 26], jacobian: parallel, max_iterations: 20}\n";
}

// Starts `ttfit fit calib --out out` with stdout and stderr to `log`; returns its pid.
pid_t StartFit(const fs::path& calib, const fs::path& out, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(TTFIT_BINARY, TTFIT_BINARY, "fit", calib.c_str(), "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool WaitFor(const fs::path& p, int seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(p) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(seconds)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return fs::exists(p);
}

// Two real runs on one DIR: the second is refused while the first writes, the first completes.
TEST(CliOutputFolder, AConcurrentRunOnTheSameFolderIsRefused) {
  const fs::path calib = Temp("conc_calib.yaml"), out = Temp("concurrent"), log_path = Temp("conc_log");
  WritePolishCalib(calib);
  fs::remove_all(out);
  const pid_t pid = StartFit(calib, out, log_path);
  ASSERT_GT(pid, 0);
  // the first run holds the lock once its pid is in the lock file
  const fs::path lock = out.string() + ".lock";
  const auto t0 = std::chrono::steady_clock::now();
  while (ReadText(lock).empty() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(ReadText(lock), std::to_string(pid) + "\n");
  std::string log;
  EXPECT_EQ(RunCommand(DynoFit(out, " --force"), &log), 1) << log;
  EXPECT_NE(log.find("is being written by another run (pid " + std::to_string(pid)), std::string::npos) << log;
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << ReadText(log_path);
  EXPECT_EQ(Manifest(out)["status"], "complete");
  EXPECT_TRUE(fs::exists(out / "linear_fit" / "fit.json"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
  fs::remove(calib);
  fs::remove(log_path);
}

// SIGINT during the time-domain polish: "interrupted" on stderr, exit 128 + 2, DIR holds the
// linear stage only (its manifest says so), no staging folder.
TEST(CliOutputFolder, AnInterruptedPolishLeavesTheLinearStageOnlyAndNoStaging) {
  const fs::path calib = Temp("polish.yaml"), out = Temp("interrupted"), log_path = Temp("intr_log");
  WritePolishCalib(calib);
  fs::remove_all(out);
  const pid_t pid = StartFit(calib, out, log_path);
  ASSERT_GT(pid, 0);
  // wait for the linear stage to be published, then interrupt the polish
  ASSERT_TRUE(WaitFor(out / "linear_fit" / "fit.json", 60));
  EXPECT_EQ(Manifest(out)["status"], "linear stage only");
  EXPECT_FALSE(fs::exists(out / "fit.json"));
  ::kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const std::string log = ReadText(log_path);
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGINT) << log;
  EXPECT_NE(log.find("ttfit fit: interrupted by SIGINT"), std::string::npos) << log;
  EXPECT_NE(log.find("holds the linear stage only"), std::string::npos) << log;
  EXPECT_EQ(Manifest(out)["status"], "linear stage only");
  EXPECT_TRUE(fs::exists(out / "linear_fit" / "parameters.csv"));
  EXPECT_FALSE(fs::exists(out / "fit.json"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
  fs::remove(calib);
  fs::remove(log_path);
}

}  // namespace
