// OutputFolder: versions published by rename with manifest.json last, later versions carry the
// earlier files, --force keeps the old folder until the new one is published and then leaves
// nothing of it, an unpublished staging folder and the lock disappear with the object, a second
// writer and a used folder are refused.
#include "common/output_folder.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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

// Only DIR itself, nothing named DIR.* beside it.
size_t EntriesBeside(const fs::path& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    n += e.path().filename().string().rfind(dir.filename().string() + ".", 0) == 0;
  }
  return n;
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
  try {
    OutputFolder f(dir.string(), "fit", false);
    ADD_FAILURE() << "a used folder was accepted";
  } catch (const OutputFolderExists& e) {
    EXPECT_NE(std::string(e.what()).find("already holds results of another run (fit.json, linear_fit)"), std::string::npos)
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
  fs::create_directories(dir.string() + ".staging-1");
  fs::create_directories(dir.string() + ".replaced-1");
  {
    OutputFolder f(dir.string(), "fit", false);
    EXPECT_FALSE(fs::exists(dir.string() + ".staging-1"));
    EXPECT_FALSE(fs::exists(dir.string() + ".replaced-1"));
  }
  EXPECT_EQ(EntriesBeside(dir), 0u);
}

}  // namespace
}  // namespace ttfit
