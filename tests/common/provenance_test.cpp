// Provenance: SHA-256 against FIPS 180-4's published examples (one block, padding into a second
// block, a million bytes), file hashing, and the provenance object of every output folder.
#include "common/provenance.hpp"

#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

TEST(Sha256, FipsExamples) {
  // FIPS 180-4 / NIST CSRC example values for SHA-256
  EXPECT_EQ(ttfit::Sha256(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(ttfit::Sha256("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // 56 bytes: the length no longer fits the first block, the padding takes a second one
  EXPECT_EQ(ttfit::Sha256("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(ttfit::Sha256(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, FileEqualsItsBytesAndUnreadableFileIsNamed) {
  const fs::path p = ttfit::testing::TempPath("prov", "file.bin");
  std::string bytes;
  for (int i = 0; i < 4097; ++i) bytes += static_cast<char>(i * 7);
  std::ofstream(p, std::ios::binary) << bytes;
  EXPECT_EQ(ttfit::Sha256File(p.string()), ttfit::Sha256(bytes));
  fs::remove(p);
  try {
    ttfit::Sha256File(p.string());
    FAIL() << "no error for a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
}

TEST(Provenance, JsonNamesVersionCommandLineAndEachInputOnce) {
  const fs::path p = ttfit::testing::TempPath("prov", "input.yaml");
  std::ofstream(p) << "model: m\n";
  const char* argv[] = {"ttfit", "fit", "it's here.yaml", "--out", "d"};
  ttfit::SetInvocation(5, argv);
  EXPECT_EQ(ttfit::InvocationLine(), "ttfit fit 'it'\\''s here.yaml' --out d");
  const auto j = nlohmann::json::parse(ttfit::ProvenanceJson({p.string(), p.string(), "/nonexistent/file", ""}, "  "));
  EXPECT_EQ(j["ttfit_version"], ttfit::TtfitVersion());
  EXPECT_FALSE(j["git_commit"].get<std::string>().empty());
  EXPECT_EQ(j["command_line"], ttfit::InvocationLine());
  EXPECT_EQ(j["date"].get<std::string>().size(), 20u);  // 2026-12-21T14:55:03Z
  ASSERT_EQ(j["inputs"].size(), 1u);                    // once; the unreadable one left out
  EXPECT_EQ(j["inputs"][0]["sha256"], ttfit::Sha256("model: m\n"));
  EXPECT_EQ(j["inputs"][0]["bytes"], 9);
  fs::remove(p);
}

TEST(Provenance, ShellQuoteLeavesSafeWordsAndQuotesTheRest) {
  EXPECT_EQ(ttfit::ShellQuote("configs/c/calibrate.yaml"), "configs/c/calibrate.yaml");
  EXPECT_EQ(ttfit::ShellQuote("viscous_damping:pump_turbine-hub"), "viscous_damping:pump_turbine-hub");
  EXPECT_EQ(ttfit::ShellQuote("my runs/c.yaml"), "'my runs/c.yaml'");
  EXPECT_EQ(ttfit::ShellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(ttfit::ShellQuote("$HOME;rm"), "'$HOME;rm'");
  EXPECT_EQ(ttfit::ShellQuote(""), "''");
}

}  // namespace
