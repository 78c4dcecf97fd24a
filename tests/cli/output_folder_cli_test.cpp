// `ttfit fit --out DIR` never mixes runs: a DIR holding results is refused unless --force, which
// replaces it as a whole; a second writer (.NAME.ttfit-lock held) is refused with main's one-line
// "ttfit fit: error:"; staging folders of killed runs are removed, files beside DIR that ttfit did
// not make are not; a refused fit creates no folder; an interrupted polish says so and leaves DIR
// with the linear stage only (manifest.json says which), no staging folder. The tests with two
// processes wait for what they need (a published linear stage of a polish that runs for tens of
// seconds) instead of assuming how long anything takes.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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

// Nothing of the writer is left beside DIR: no staging or replaced folder (DIR.*), no lock
// file (.DIR.*).
void ExpectNothingBeside(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    const std::string n = e.path().filename().string(), d = dir.filename().string();
    EXPECT_NE(n.rfind(d + ".", 0), 0u) << "left beside " << dir << ": " << n;
    EXPECT_NE(n.rfind("." + d + ".", 0), 0u) << "left beside " << dir << ": " << n;
  }
}

fs::path LockOf(const fs::path& dir) {
  std::string name = ".";
  name += dir.filename().string();
  name += ".ttfit-lock";
  return dir.parent_path() / name;
}

// A pid no process has: a child that has exited and been reaped.
pid_t GonePid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

// One line, main's error prefix, no control character but the final newline.
void ExpectOneErrorLine(const std::string& log) {
  EXPECT_EQ(log.rfind("ttfit fit: error: ", 0), 0u) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  EXPECT_TRUE(std::none_of(log.begin(), log.end() - 1, [](char c) { return static_cast<unsigned char>(c) < 0x20; })) << log;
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
  EXPECT_EQ(listed, (std::set<std::string>{"compare.json", "fit.json", "fit.mat", "fitted_model.yaml", "modal_errors.csv",
                                           "parameters.csv", "residuals.csv"}));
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
  // another run holds the lock (as `ttfit fit` does while it writes DIR)
  const fs::path lock = LockOf(out);
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(::write(fd, "ttfit-lock pid 4242\n", 20), 20);
  std::string log;
  EXPECT_EQ(RunCommand(DynoFit(out, " --force"), &log), 1) << log;
  EXPECT_EQ(log.rfind("ttfit fit: error: " + out.string() + ": is being written by another run (pid 4242, lock " +
                          lock.string() + ")", 0),
            0u)
      << log;
  ExpectOneErrorLine(log);
  EXPECT_FALSE(fs::exists(out));
  ::close(fd);  // the other run is killed: its lock file stays, nobody holds it
  ASSERT_EQ(RunCommand(DynoFit(out), &log), 0) << log;
  EXPECT_TRUE(fs::exists(out / "fit.json"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
}

TEST(CliOutputFolder, StagingFoldersOfKilledRunsAreRemoved) {
  const fs::path out = Temp("stale");
  fs::remove_all(out);
  const fs::path stale = out.string() + ".staging-" + std::to_string(GonePid());
  fs::create_directories(stale / "linear_fit");
  std::ofstream(stale / "fit.json") << "{}\n";
  std::string log;
  ASSERT_EQ(RunCommand(DynoFit(out), &log), 0) << log;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(out / "linear_fit"));
  ExpectNothingBeside(out);
  fs::remove_all(out);
}

// `--out PARENT/Cargo` beside a user's Cargo.lock and Cargo.staging-notes/: both untouched.
TEST(CliOutputFolder, FilesBesideTheFolderThatTtfitDidNotMakeAreUntouched) {
  const fs::path parent = Temp("beside");
  fs::remove_all(parent);
  fs::create_directories(parent / "Cargo.staging-notes");
  std::ofstream(parent / "Cargo.lock") << "# the user's lock file\n";
  std::ofstream(parent / "Cargo.staging-notes" / "notes.txt") << "the user's notes\n";
  std::string log;
  ASSERT_EQ(RunCommand(DynoFit(parent / "Cargo"), &log), 0) << log;
  EXPECT_EQ(Manifest(parent / "Cargo")["status"], "complete");
  std::ifstream lock(parent / "Cargo.lock"), notes(parent / "Cargo.staging-notes" / "notes.txt");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(lock), {}), "# the user's lock file\n");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(notes), {}), "the user's notes\n");
  EXPECT_FALSE(fs::exists(LockOf(parent / "Cargo")));
  fs::remove_all(parent);
}

// A fit refused for its CALIB creates none of DIR's missing parents; a parent that cannot be
// created is bad input naming it.
TEST(CliOutputFolder, ARefusedFitCreatesNoFolder) {
  const fs::path root = Temp("parents"), calib = Temp("parents_calib.yaml");
  fs::remove_all(root);
  fs::create_directories(root);
  {
    const fs::path dir = fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns/dyno_2dof";
    std::ofstream(calib) << "model: " << (dir / "baseline.yaml").string() << "\n"
                         << "dataset: " << (fs::path(TTFIT_SOURCE_DIR) / "datasets/dyno_2dof.h5").string() << "\n"
                         << "bands: [70, 80]\n"  // no tones there: refused by Fit's checks
                         << "parameters:\n"
                         << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n";
  }
  std::string log;
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + calib.string() + " --out " + (root / "a/b/out").string(), &log), 2)
      << log;
  EXPECT_NE(log.find("has no tones in [70, 80] Hz"), std::string::npos) << log;
  ExpectOneErrorLine(log);
  EXPECT_FALSE(fs::exists(root / "a"));
  std::ofstream(root / "file") << "x\n";
  EXPECT_EQ(RunCommand(DynoFit(root / "file/sub/out"), &log), 2) << log;
  EXPECT_NE(log.find((root / "file").string() + " is not a folder"), std::string::npos) << log;
  ExpectOneErrorLine(log);
  fs::remove_all(root);
  fs::remove(calib);
}

// The dyno_2dof CALIB with a time-domain polish that runs for tens of seconds (three correlated
// parameters over 2-50 Hz, jacobian: parallel, no iteration limit: about 22 s on an idle machine,
// far longer under load, while a stop request is honoured within one virtual test, about 0.6 s):
// a test that waits for the published linear stage finds the polish running.
void WriteSlowPolishCalib(const fs::path& calib) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = root / "configs/campaigns/dyno_2dof";
  std::ofstream(calib) << "model: " << (dir / "baseline.yaml").string() << "\n"
                       << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                       << "plan: " << (dir / "plan.yaml").string() << "\n"
                       << "bands: [2, 50]\n"
                       << "parameters:\n"
                       << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n"
                       << "  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}\n"
                       << "  - {path: J1.inertia, lower: 0.03 kg m^2, upper: 0.15 kg m^2}\n"
                       << "polish: {mode: time, bands: [2, 50], jacobian: parallel, max_iterations: 1000000}\n";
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

// DIR/manifest.json's status once DIR is published (by rename: whole), "" after `seconds`.
std::string WaitForStatus(const fs::path& dir, int seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(seconds)) {
    if (fs::exists(dir / "manifest.json")) return Manifest(dir).value("status", "");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "";
}

// Two real runs on one DIR: while the first is in its polish (its linear stage published, so it
// holds the lock), the second is refused with the first's pid; the first then stops on SIGINT
// with its linear stage intact.
TEST(CliOutputFolder, AConcurrentRunOnTheSameFolderIsRefused) {
  const fs::path calib = Temp("conc_calib.yaml"), out = Temp("concurrent"), log_path = Temp("conc_log");
  WriteSlowPolishCalib(calib);
  fs::remove_all(out);
  const pid_t pid = StartFit(calib, out, log_path);
  ASSERT_GT(pid, 0);
  const std::string status = WaitForStatus(out, 60);
  if (status != "linear stage only") ::kill(pid, SIGKILL);
  ASSERT_EQ(status, "linear stage only") << ReadText(log_path);
  EXPECT_EQ(ReadText(LockOf(out)), "ttfit-lock pid " + std::to_string(pid) + "\n");
  std::string log;
  EXPECT_EQ(RunCommand(DynoFit(out, " --force"), &log), 1) << log;
  EXPECT_NE(log.find(": is being written by another run (pid " + std::to_string(pid) + ","), std::string::npos) << log;
  ExpectOneErrorLine(log);
  ::kill(pid, SIGINT);
  int wstatus = 0;
  ASSERT_EQ(::waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFEXITED(wstatus)) << ReadText(log_path);
  EXPECT_EQ(WEXITSTATUS(wstatus), 128 + SIGINT) << ReadText(log_path);
  EXPECT_EQ(Manifest(out)["status"], "linear stage only");  // the refused run touched nothing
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
  WriteSlowPolishCalib(calib);
  fs::remove_all(out);
  const pid_t pid = StartFit(calib, out, log_path);
  ASSERT_GT(pid, 0);
  // wait for the linear stage to be published, then interrupt the polish (which runs for tens
  // of seconds, see WriteSlowPolishCalib)
  const std::string published = WaitForStatus(out, 60);
  if (published != "linear stage only") ::kill(pid, SIGKILL);
  ASSERT_EQ(published, "linear stage only") << ReadText(log_path);
  EXPECT_TRUE(fs::exists(out / "linear_fit" / "fit.json"));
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
