// OutputFolder: versions published by rename with manifest.json last, later versions carry the
// earlier files, --force keeps the old folder until the new one is published and then leaves
// nothing of it, an unpublished staging folder and the lock disappear with the object, a second
// writer and a used folder are refused; nothing beside DIR that ttfit did not make is touched.
#include "common/output_folder.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit {
namespace {

namespace fs = std::filesystem;

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_outfolder_" + std::to_string(::getpid()) + "_" + name);
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// Entries of the writer beside DIR: DIR.* (staging, replaced) and .DIR.* (the lock files).
size_t EntriesBeside(const fs::path& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    const std::string name = e.path().filename().string(), d = dir.filename().string();
    n += name.rfind(d + ".", 0) == 0 || name.rfind("." + d + ".", 0) == 0;
  }
  return n;
}

fs::path LockOf(const fs::path& dir) { return dir.parent_path() / ("." + dir.filename().string() + ".ttfit-lock"); }

// A pid no process has: a child that has exited and been reaped.
pid_t GonePid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(OutputFolder, VersionsArePublishedWholeAndCarryTheEarlierFiles) {
  const fs::path dir = Temp("versions");
  fs::remove_all(dir);
  {
    OutputFolder f(dir.string() + "/", "fit", false);  // a trailing slash names the same folder
    EXPECT_EQ(f.dir(), dir);
    fs::create_directories(f.Staging() / "linear_fit");
    Write(f.Staging() / "linear_fit" / "fit.json", "{\"stage\": 1}\n");
    EXPECT_FALSE(fs::exists(dir));  // nothing visible before Publish
    f.Publish("linear stage only");
    EXPECT_TRUE(fs::exists(dir / "linear_fit" / "fit.json"));
    EXPECT_NE(Read(dir / "manifest.json").find("\"status\": \"linear stage only\""), std::string::npos);
    EXPECT_NE(Read(dir / "manifest.json").find("\"files\": [\"linear_fit/fit.json\"]"), std::string::npos);
    Write(f.Staging() / "fit.json", "{\"stage\": 2}\n");
    EXPECT_FALSE(fs::exists(dir / "fit.json"));  // the published version is untouched until Publish
    f.Publish("complete");
    EXPECT_EQ(Read(dir / "fit.json"), "{\"stage\": 2}\n");
    EXPECT_EQ(Read(dir / "linear_fit" / "fit.json"), "{\"stage\": 1}\n");
    EXPECT_NE(Read(dir / "manifest.json").find("\"files\": [\"fit.json\", \"linear_fit/fit.json\"]"), std::string::npos);
    EXPECT_NE(Read(dir / "manifest.json").find("\"status\": \"complete\""), std::string::npos);
    EXPECT_EQ(EntriesBeside(dir), 1u);  // the lock, while f lives
    EXPECT_EQ(Read(LockOf(dir)), "ttfit-lock pid " + std::to_string(::getpid()) + "\n");
  }
  EXPECT_EQ(EntriesBeside(dir), 0u);
  fs::remove_all(dir);
}

TEST(OutputFolder, UsedFoldersAreRefusedAndForceReplacesThemWholeOnPublish) {
  const fs::path dir = Temp("used");
  fs::remove_all(dir);
  fs::create_directories(dir / "linear_fit");
  Write(dir / "fit.json", "old\n");
  Write(dir / "linear_fit" / "fit.json", "old\n");
  // --force replaces a result folder only: without the manifest of a ttfit run it is refused
  try {
    OutputFolder f(dir.string(), "fit", true);
    ADD_FAILURE() << "--force took a folder that is no result folder";
  } catch (const OutputFolderExists& e) {
    EXPECT_NE(std::string(e.what()).find("holds files that are not a ttfit result (fit.json, linear_fit; no manifest.json"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(Read(dir / "fit.json"), "old\n");
  // nor when it was empty at the start and filled with other files while the run wrote
  {
    const fs::path late = Temp("late");
    fs::remove_all(late);
    OutputFolder f(late.string(), "fit", true);
    Write(f.Staging() / "fit.json", "new\n");
    fs::create_directories(late);
    Write(late / "mine.txt", "the user's\n");
    EXPECT_THROW(f.Publish("complete"), OutputFolderExists);
    EXPECT_EQ(Read(late / "mine.txt"), "the user's\n");
    fs::remove_all(late);
  }
  Write(dir / "manifest.json", "{\"format\": \"ttfit-output\", \"command\": \"fit\", \"status\": \"complete\"}\n");
  try {
    OutputFolder f(dir.string(), "fit", false);
    ADD_FAILURE() << "a used folder was accepted";
  } catch (const OutputFolderExists& e) {
    EXPECT_NE(std::string(e.what()).find("already holds results of another run (fit.json, linear_fit, manifest.json)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(EntriesBeside(dir), 0u);  // the refusal leaves no lock behind
  {
    OutputFolder f(dir.string(), "fit", true);
    Write(f.Staging() / "fit.json", "new\n");
    EXPECT_EQ(Read(dir / "fit.json"), "old\n");  // the old results stay until the new ones are ready
    f.Publish("complete");
  }
  EXPECT_EQ(Read(dir / "fit.json"), "new\n");
  EXPECT_FALSE(fs::exists(dir / "linear_fit"));
  EXPECT_EQ(EntriesBeside(dir), 0u);
  // an empty folder is not another run's results
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_NO_THROW(OutputFolder(dir.string(), "fit", false));
  fs::remove_all(dir);
}

TEST(OutputFolder, ASecondWriterIsRefusedAndAnUnpublishedStagingFolderIsRemoved) {
  const fs::path dir = Temp("busy");
  fs::remove_all(dir);
  {
    OutputFolder f(dir.string(), "fit", false);
    const fs::path staging = f.Staging();
    Write(staging / "fit.json", "partial\n");
    EXPECT_THROW(OutputFolder(dir.string(), "fit", true), OutputFolderBusy);
    EXPECT_TRUE(fs::exists(staging));
  }  // destroyed unpublished (an error, an interrupt)
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_EQ(EntriesBeside(dir), 0u);
}

TEST(OutputFolder, StaleStagingFoldersOfKilledRunsAreRemoved) {
  const fs::path dir = Temp("stale");
  fs::remove_all(dir);
  const std::string gone = std::to_string(GonePid());
  fs::create_directories(dir.string() + ".staging-" + gone);
  fs::create_directories(dir.string() + ".replaced-" + gone);
  {
    OutputFolder f(dir.string(), "fit", false);
    EXPECT_FALSE(fs::exists(dir.string() + ".staging-" + gone));
    EXPECT_FALSE(fs::exists(dir.string() + ".replaced-" + gone));
  }
  EXPECT_EQ(EntriesBeside(dir), 0u);
}


// Files beside DIR that ttfit did not make are never truncated or removed: DIR.lock (a user's
// Cargo.lock next to --out Cargo) and even a foreign file under the lock's own name, which is
// locked as it is; a lock file of a killed ttfit run is taken over and removed when done.
TEST(OutputFolder, TheLockNeverTouchesAFileTtfitDidNotMake) {
  const fs::path parent = Temp("userlock");
  fs::remove_all(parent);
  fs::create_directories(parent);
  const fs::path dir = parent / "Cargo";
  Write(parent / "Cargo.lock", "# user's lock file\n");
  {
    OutputFolder f(dir.string(), "fit", false);
    Write(f.Staging() / "fit.json", "{}\n");
    f.Publish("complete");
    EXPECT_EQ(Read(parent / "Cargo.lock"), "# user's lock file\n");
  }
  EXPECT_EQ(Read(parent / "Cargo.lock"), "# user's lock file\n");
  EXPECT_FALSE(fs::exists(LockOf(dir)));
  // a foreign file under the lock name: locked, never written or removed
  Write(LockOf(dir), "not ttfit's\n");
  {
    OutputFolder f(dir.string(), "fit", true);
    EXPECT_THROW(OutputFolder(dir.string(), "fit", true), OutputFolderBusy);  // it is the lock while f lives
    f.Publish("complete");
  }
  EXPECT_EQ(Read(LockOf(dir)), "not ttfit's\n");
  // the lock file of a killed run (nobody holds it): taken over, removed when done
  Write(LockOf(dir), "ttfit-lock pid " + std::to_string(GonePid()) + "\n");
  { OutputFolder f(dir.string(), "fit", true); }
  EXPECT_FALSE(fs::exists(LockOf(dir)));
  EXPECT_EQ(Read(parent / "Cargo.lock"), "# user's lock file\n");
  fs::remove_all(parent);
}

// A busy message names the holder's pid from a ttfit lock file and echoes nothing of another file.
TEST(OutputFolder, TheBusyMessageShowsOnlyAPidTtfitWrote) {
  const fs::path dir = Temp("busymsg");
  fs::remove_all(dir);
  for (const auto& [text, pid] : std::vector<std::pair<std::string, std::string>>{
           {"ttfit-lock pid 4242\n", "(pid 4242,"}, {"\x1b[31m4242\nrm -rf /\n", "(pid ?,"}}) {
    Write(LockOf(dir), text);
    const int fd = ::open(LockOf(dir).c_str(), O_RDONLY);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    try {
      OutputFolder f(dir.string(), "fit", true);
      ADD_FAILURE() << "a held lock was taken";
    } catch (const OutputFolderBusy& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("is being written by another run " + pid), std::string::npos) << what;
      EXPECT_EQ(what.find("rm -rf"), std::string::npos) << what;
      EXPECT_EQ(what.find('\x1b'), std::string::npos) << what;
    }
    ::close(fd);
    EXPECT_EQ(Read(LockOf(dir)), text);  // the refused writer changed nothing
  }
  fs::remove(LockOf(dir));
  EXPECT_EQ(EntriesBeside(dir), 0u);
}

// Only NAME.staging-PID / NAME.replaced-PID directories of processes that are gone are removed.
TEST(OutputFolder, StaleCleanupRemovesOnlyItsOwnNamesOfGoneProcesses) {
  const fs::path parent = Temp("stalenames");
  fs::remove_all(parent);
  fs::create_directories(parent);
  const fs::path dir = parent / "Cargo";
  const std::string gone = std::to_string(GonePid()), alive = std::to_string(::getppid());
  for (const std::string& n : std::vector<std::string>{"Cargo.staging-notes", "Cargo.replaced-old", "Cargo.staging-12a", "Cargo.staging-",
                              "Cargo.staging-" + gone + "x", "Cargo.stagingX" + gone, "Cargo.staging-" + alive,
                              "Cargo.replaced-" + alive, "Cargo.staging-" + gone + "/sub", "Cargo.replaced-" + gone}) {
    fs::create_directories(parent / n);
    Write(parent / n / "notes.txt", "user's\n");
  }
  Write(parent / ("Cargo.replaced-" + gone + "0"), "a file, not a folder\n");
  {
    OutputFolder f(dir.string(), "fit", false);
  }
  for (const std::string& n : std::vector<std::string>{"Cargo.staging-notes", "Cargo.replaced-old", "Cargo.staging-12a", "Cargo.staging-",
                              "Cargo.staging-" + gone + "x", "Cargo.stagingX" + gone, "Cargo.staging-" + alive,
                              "Cargo.replaced-" + alive}) {
    EXPECT_TRUE(fs::exists(parent / n / "notes.txt")) << n;
  }
  EXPECT_TRUE(fs::exists(parent / ("Cargo.replaced-" + gone + "0")));
  EXPECT_FALSE(fs::exists(parent / ("Cargo.staging-" + gone)));
  EXPECT_FALSE(fs::exists(parent / ("Cargo.replaced-" + gone)));
  fs::remove_all(parent);
}

// Without --force a folder that appears or fills during the run is refused at Publish, never
// deleted; an empty one is still fine.
TEST(OutputFolder, WithoutForceAFolderThatAppearsDuringTheRunIsRefusedAndKept) {
  const fs::path dir = Temp("appears");
  fs::remove_all(dir);
  {
    OutputFolder f(dir.string(), "fit", false);
    Write(f.Staging() / "fit.json", "ours\n");
    fs::create_directories(dir);  // another program writes DIR meanwhile
    Write(dir / "fit.json", "theirs\n");
    EXPECT_THROW(f.Publish("complete"), OutputFolderExists);
    EXPECT_FALSE(f.published());
  }
  EXPECT_EQ(Read(dir / "fit.json"), "theirs\n");
  EXPECT_EQ(EntriesBeside(dir), 0u);
  // empty when checked, filled before Publish
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    OutputFolder f(dir.string(), "fit", false);
    Write(f.Staging() / "fit.json", "ours\n");
    Write(dir / "notes.txt", "theirs\n");
    EXPECT_THROW(f.Publish("complete"), OutputFolderExists);
  }
  EXPECT_EQ(Read(dir / "notes.txt"), "theirs\n");
  // still empty: replaced
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    OutputFolder f(dir.string(), "fit", false);
    Write(f.Staging() / "fit.json", "ours\n");
    f.Publish("linear stage only");
    // a later version replaces only the folder this run published
    const fs::path elsewhere = dir.string() + "_moved";
    fs::remove_all(elsewhere);
    fs::rename(dir, elsewhere);
    fs::create_directories(dir);
    Write(dir / "notes.txt", "theirs\n");
    EXPECT_THROW(f.Publish("complete"), OutputFolderExists);
    EXPECT_EQ(Read(dir / "notes.txt"), "theirs\n");
    fs::remove_all(elsewhere);
  }
  EXPECT_EQ(Read(dir / "notes.txt"), "theirs\n");
  EXPECT_EQ(EntriesBeside(dir), 0u);
  fs::remove_all(dir);
}

// A DIR that is a symbolic link is refused (a rename into place would replace the link), even
// with --force; the folder it points to is untouched.
TEST(OutputFolder, ASymbolicLinkIsRefused) {
  const fs::path dir = Temp("symlink"), target = Temp("symlink_target");
  fs::remove_all(dir);
  fs::remove_all(target);
  fs::create_directories(target);
  Write(target / "notes.txt", "theirs\n");
  fs::create_directory_symlink(target, dir);
  EXPECT_THROW(OutputFolder(dir.string(), "fit", false), OutputFolderExists);
  EXPECT_THROW(OutputFolder(dir.string(), "fit", true), OutputFolderExists);
  EXPECT_TRUE(fs::is_symlink(dir));
  EXPECT_EQ(Read(target / "notes.txt"), "theirs\n");
  EXPECT_EQ(EntriesBeside(dir), 0u);
  fs::remove(dir);
  fs::remove_all(target);
}

// DIR's missing parent folders are created only when the first version is staged; a parent that
// cannot be created is bad input naming it.
TEST(OutputFolder, ParentFoldersAreCreatedOnlyWhenStaging) {
  const fs::path root = Temp("parents");
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path dir = root / "a" / "b" / "out";
  { OutputFolder f(dir.string(), "fit", false); }  // e.g. a refused CALIB: nothing is left
  EXPECT_FALSE(fs::exists(root / "a"));
  {
    OutputFolder f(dir.string(), "fit", false);
    Write(f.Staging() / "fit.json", "{}\n");
    f.Publish("complete");
  }
  EXPECT_TRUE(fs::exists(dir / "fit.json"));
  EXPECT_EQ(EntriesBeside(dir), 0u);
  Write(root / "file", "x\n");
  try {
    OutputFolder f((root / "file" / "sub" / "out").string(), "fit", false);
    ADD_FAILURE() << "a parent under a file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find((root / "file").string() + " is not a folder"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace ttfit
