// Deterministic mutation fuzzing of the ttfit executable: a fixed seed mutates the shipped
// models, test plans, CALIBs, a CSV and an HDF5 dataset (numbers swapped for nan/inf/huge/negative
// values, lines dropped, doubled or swapped, stray bytes, truncation, byte flips) and runs
// each mutant through the command that reads it. Every run must end by exit (no signal, no
// hang), with 0, 1 or 2; a refusal is ONE line on stderr with the command's prefix and no
// control character; a success writes no NaN or Inf; a refusal leaves no output file.
// (scripts/fuzz runs coverage-guided libFuzzer targets on the same readers for longer.)
#include "tests/robustness/process.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using ttfit::testing::ProcessResult;
using ttfit::testing::ReadWhole;
using ttfit::testing::RunProcess;

namespace {

const std::string kSource = TTFIT_SOURCE_DIR;
const std::string kBinary = TTFIT_BINARY;
constexpr double kTimeoutS = 60;   // generous: the sanitizer build is several times slower

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    cur += c;
    if (c == '\n') {
      out.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l;
  return s;
}

// One text mutation chosen by the generator; `what` describes it for the failure message.
std::string MutateText(const std::string& text, std::mt19937_64& rng, std::string& what) {
  static const std::vector<std::string> kNumbers = {"nan", "inf", "-inf", "1e308", "-1", "0", "1e-308",
                                                    "99999999999999999999999", "0x1p3", "-0", "1e-30", ""};
  static const std::vector<std::string> kBytes = {std::string(1, '\0'), "\r", "\t", "[", "{", ":", "- ", "#", "\"",
                                                  "\xff", ".", "&a", "*a", "!!binary ", "\x1b[2J", "'"};
  auto pick = [&rng](size_t n) { return static_cast<size_t>(rng() % std::max<size_t>(n, 1)); };
  std::vector<std::string> lines = Lines(text);
  switch (rng() % 8) {
    case 0: {  // a number replaced
      static const std::regex number(R"([-+]?[0-9]+\.?[0-9]*(e[-+]?[0-9]+)?)");
      std::vector<std::pair<size_t, size_t>> spans;
      for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
        spans.emplace_back(static_cast<size_t>(it->position()), static_cast<size_t>(it->length()));
      }
      if (spans.empty()) break;
      const auto [pos, len] = spans[pick(spans.size())];
      const std::string rep = kNumbers[pick(kNumbers.size())];
      what = "number at byte " + std::to_string(pos) + " -> '" + rep + "'";
      return text.substr(0, pos) + rep + text.substr(pos + len);
    }
    case 1: {
      if (lines.empty()) break;
      const size_t i = pick(lines.size());
      what = "line " + std::to_string(i + 1) + " deleted";
      lines.erase(lines.begin() + static_cast<long>(i));
      return Join(lines);
    }
    case 2: {
      if (lines.empty()) break;
      const size_t i = pick(lines.size());
      what = "line " + std::to_string(i + 1) + " doubled";
      lines.insert(lines.begin() + static_cast<long>(i), lines[i]);
      return Join(lines);
    }
    case 3: {
      const size_t pos = pick(text.size() + 1);
      const std::string b = kBytes[pick(kBytes.size())];
      what = "bytes inserted at " + std::to_string(pos);
      return text.substr(0, pos) + b + text.substr(pos);
    }
    case 4: {
      const size_t pos = pick(text.size());
      what = "truncated at byte " + std::to_string(pos);
      return text.substr(0, pos);
    }
    case 5: {
      if (lines.size() < 2) break;
      const size_t i = pick(lines.size()), j = pick(lines.size());
      what = "lines " + std::to_string(i + 1) + " and " + std::to_string(j + 1) + " swapped";
      std::swap(lines[i], lines[j]);
      return Join(lines);
    }
    case 6: {  // a unit swapped for another quantity's
      static const std::vector<std::string> kUnits = {"Nm/deg", "rpm", "kg m^2", "Nm", "Hz", "rad/s", "Nm/rpm", "deg"};
      const std::string from = kUnits[pick(kUnits.size())], to = kUnits[pick(kUnits.size())];
      const auto pos = text.find(from);
      if (pos == std::string::npos) break;
      what = "unit '" + from + "' -> '" + to + "'";
      return text.substr(0, pos) + to + text.substr(pos + from.size());
    }
    default: {
      if (text.empty()) break;
      std::string t = text;
      const size_t pos = pick(t.size());
      t[pos] = static_cast<char>(t[pos] ^ (1 << pick(8)));
      what = "bit flipped at byte " + std::to_string(pos);
      return t;
    }
  }
  what = "unchanged";
  return text;
}

std::string MutateBinary(const std::string& bytes, std::mt19937_64& rng, std::string& what) {
  std::string b = bytes;
  switch (rng() % 3) {
    case 0: {
      const size_t pos = rng() % b.size();
      what = "truncated at byte " + std::to_string(pos);
      return b.substr(0, pos);
    }
    case 1: {
      const int n = 1 + static_cast<int>(rng() % 16);
      for (int k = 0; k < n; ++k) b[rng() % b.size()] = static_cast<char>(rng() & 0xff);
      what = std::to_string(n) + " random bytes overwritten";
      return b;
    }
    default: {
      const size_t pos = rng() % b.size(), len = std::min<size_t>(b.size() - pos, 1 + rng() % 256);
      for (size_t k = pos; k < pos + len; ++k) b[k] = 0;
      what = std::to_string(len) + " bytes zeroed at " + std::to_string(pos);
      return b;
    }
  }
}

void WriteFile(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

struct Expectations {
  std::string command;   // "modes", "frf", ...
  fs::path output;       // a file the command writes on success ("" = stdout only)
};

// Checks one run; returns "" when it behaved, else what went wrong.
std::string Judge(const ProcessResult& r, const Expectations& e) {
  if (r.timed_out) return "did not finish within the time limit";
  if (!r.exited) return "ended by signal " + std::to_string(r.signal);
  if (r.exit_code != 0 && r.exit_code != 1 && r.exit_code != 2) return "exit code " + std::to_string(r.exit_code);
  if (r.err.find("Sanitizer") != std::string::npos || r.err.find("runtime error:") != std::string::npos) {
    return "sanitizer report: " + r.err.substr(0, 600);
  }
  if (r.exit_code != 0) {
    std::string msg = r.err;
    if (!msg.empty() && msg.back() == '\n') msg.pop_back();
    if (msg.empty()) return "failed without a message";
    if (msg.find('\n') != std::string::npos) return "message of several lines: " + msg.substr(0, 600);
    for (unsigned char c : msg) {
      if (c < 0x20 || c == 0x7f) return "control character in the message: " + msg.substr(0, 300);
    }
    if (msg.rfind("ttfit " + e.command + ": ", 0) != 0) return "message without the command prefix: " + msg.substr(0, 300);
    if (!e.output.empty() && fs::exists(e.output)) return "a refused run left its output file behind";
    return "";
  }
  std::string produced = r.out;
  if (!e.output.empty()) produced += ReadWhole(e.output.string());
  static const std::regex non_finite(R"((^|[,\s:\[])-?(nan|NaN|inf|Inf|NAN|INF)\b)");
  if (std::regex_search(produced, non_finite)) return "a success wrote NaN or Inf";
  return "";
}

class MutationFuzz : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ttfit_mutation_fuzz_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Mutates `seed_file` n times and runs `args` (with {IN} and {OUT} replaced) on each mutant.
  void Campaign(const std::string& seed_file, const std::string& extension, bool binary,
                const std::vector<std::string>& args, const std::string& out_name, int n, uint64_t seed,
                const std::function<std::string(const std::string&)>& prepare = nullptr) {
    std::string original = ReadWhole(kSource + "/" + seed_file);
    if (prepare) original = prepare(original);
    ASSERT_FALSE(original.empty()) << seed_file;
    std::mt19937_64 rng(seed);
    for (int k = 0; k < n; ++k) {
      std::string what;
      const std::string mutant = binary ? MutateBinary(original, rng, what) : MutateText(original, rng, what);
      const fs::path in = dir_ / ("mutant" + extension);
      const fs::path out = out_name.empty() ? fs::path() : dir_ / out_name;
      WriteFile(in, mutant);
      if (!out.empty()) fs::remove_all(out);
      std::vector<std::string> argv = {kBinary};
      for (const auto& a : args) {
        if (a == "{IN}") {
          argv.push_back(in.string());
        } else if (a == "{OUT}") {
          argv.push_back(out.string());
        } else {
          argv.push_back(a);
        }
      }
      const ProcessResult r = RunProcess(argv, kTimeoutS, (dir_ / "run").string());
      const std::string verdict = Judge(r, {args.front(), out});
      ++runs_;
      if (!verdict.empty()) {
        const fs::path kept = fs::temp_directory_path() / ("ttfit_fuzz_finding_" + std::to_string(runs_) + extension);
        WriteFile(kept, mutant);
        ADD_FAILURE() << seed_file << " mutant " << k << " (" << what << "), kept as " << kept << ": `ttfit "
                      << args.front() << "` " << verdict;
      }
    }
  }

  fs::path dir_;
  int runs_ = 0;
};

// Every shipped model, each mutated 12 times, through `modes` and `frf`.
TEST_F(MutationFuzz, ShippedModelsThroughModesAndFrf) {
  std::vector<std::string> models;
  for (const auto& e : fs::recursive_directory_iterator(kSource + "/configs/models")) {
    if (e.is_regular_file()) models.push_back(fs::relative(e.path(), kSource).generic_string());
  }
  for (const auto& c : fs::directory_iterator(kSource + "/configs/campaigns")) {
    if (!c.is_directory()) continue;
    for (const char* f : {"truth.yaml", "baseline.yaml", "model_effects.yaml"}) {
      if (fs::exists(c.path() / f)) models.push_back("configs/campaigns/" + c.path().filename().string() + "/" + f);
    }
  }
  std::sort(models.begin(), models.end());
  ASSERT_GE(models.size(), 20u);
  uint64_t seed = 20261215;
  for (const auto& m : models) {
    // a variant's `base:` made absolute, so the mutant in the scratch folder still finds it
    const std::string dir = (fs::path(kSource) / m).parent_path().string();
    const auto absolute = [&dir](const std::string& text) {
      static const std::regex base_key(R"((^|\n)base: *([^ #\n]+))");
      return std::regex_replace(text, base_key, "$1base: " + dir + "/$2");
    };
    Campaign(m, ".yaml", false, {"modes", "{IN}", "--speed", "1000"}, "", 6, seed++, absolute);
    Campaign(m, ".yaml", false, {"frf", "{IN}", "--speed", "1000", "--fmin", "1", "--fmax", "100", "--points", "40", "--out", "{OUT}"},
             "frf.csv", 6, seed++, absolute);
  }
  EXPECT_GE(runs_, 240);
}

// The shipped test plans through `plan`.
TEST_F(MutationFuzz, ShippedPlansThroughPlan) {
  std::vector<std::string> plans = {"configs/plans/example_tritone.yaml"};
  for (const auto& c : fs::directory_iterator(kSource + "/configs/campaigns")) {
    if (fs::exists(c.path() / "plan.yaml")) plans.push_back("configs/campaigns/" + c.path().filename().string() + "/plan.yaml");
  }
  std::sort(plans.begin(), plans.end());
  uint64_t seed = 7001;
  for (const auto& p : plans) Campaign(p, ".yaml", false, {"plan", "{IN}", "--out", "{OUT}"}, "plan.csv", 10, seed++);
  EXPECT_GE(runs_, 70);
}

// Every shipped CALIB through `fit --check` (all input rules of both stages, nothing solved). Its
// relative file names are made absolute first, so a mutant in the scratch folder still finds
// the campaign's model, plan and dataset.
TEST_F(MutationFuzz, ShippedCalibsThroughFitCheck) {
  std::vector<std::string> calibs;
  for (const auto& c : fs::directory_iterator(kSource + "/configs/campaigns")) {
    if (!c.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(c.path())) {
      const std::string n = f.path().filename().string();
      if (n.rfind("calibrate", 0) == 0) calibs.push_back("configs/campaigns/" + c.path().filename().string() + "/" + n);
    }
  }
  std::sort(calibs.begin(), calibs.end());
  ASSERT_GE(calibs.size(), 13u);
  uint64_t seed = 4242;
  for (const auto& c : calibs) {
    const std::string dir = (fs::path(kSource) / c).parent_path().string();
    const auto absolute = [&dir](const std::string& text) {
      // top-level keys, and a joint CALIB's per-build ones ("  - name: ...\n    model: ...")
      static const std::regex file_key(R"((^|\n)([ -]*)(model|dataset|plan): *([^ #\n]+))");
      return std::regex_replace(text, file_key, "$1$2$3: " + dir + "/$4");
    };
    Campaign(c, ".yaml", false, {"fit", "{IN}", "--check"}, "", 12, seed++, absolute);
  }
  EXPECT_GE(runs_, 130);
}

// A shipped HDF5 dataset (bytes) and its CSV form (text) through `data info` and `data convert`.
TEST_F(MutationFuzz, ShippedDatasetsThroughData) {
  Campaign("datasets/ptva_sun.h5", ".h5", true, {"data", "info", "{IN}"}, "", 60, 99);
  Campaign("tests/robustness/ptva_sun.csv", ".csv", false, {"data", "convert", "{IN}", "{OUT}"}, "converted.h5", 60, 100);
  EXPECT_EQ(runs_, 120);
}

}  // namespace
