// Where a result came from, for every output folder (manifest.json "provenance") and the
// report: the ttfit version and git commit it was built from, the command line, the date, and
// the SHA-256 of each input file. Layer-neutral: no physics, no measurements.
//
//   SetInvocation(argc, argv);                      // once, in main()
//   std::string h = Sha256File("calibrate.yaml");   // "9f86d0..." (64 hex digits)
//   nlohmann-free JSON text: ProvenanceJson({"calibrate.yaml", "data.h5"}, "  ")
#pragma once

#include <string>
#include <vector>

namespace ttfit {

// The version of ttfit (CMake's project version) and the git commit of the source tree it was
// built from ("abc123def456", "+dirty" appended for uncommitted changes; "unknown" outside a git
// checkout), refreshed at every build.
const char* TtfitVersion();
const char* TtfitGitCommit();

// The process's command line, remembered for provenance (main() calls it once). Arguments with
// spaces or quotes are shell-quoted so the line can be pasted back.
void SetInvocation(int argc, const char* const* argv);
const std::string& InvocationLine();
// `s` as one word of a POSIX shell command: as it is when it holds only safe characters, else in
// single quotes ('it'\''s').
std::string ShellQuote(const std::string& s);
// The arguments of the command line that name regular files (the inputs a user gave).
std::vector<std::string> InvocationFiles();

// SHA-256 (FIPS 180-4) of a byte string and of a file's contents, as 64 lower-case hex digits.
// Sha256File throws std::runtime_error naming the file when it cannot be read.
std::string Sha256(const std::string& bytes);
std::string Sha256File(const std::string& path);

// The UTC date and time now, "2026-12-21T14:55:03Z".
std::string UtcNow();

// The provenance object as JSON text (one line per key, `indent` before each):
// {"ttfit_version", "git_commit", "command_line", "date", "inputs": [{"path", "sha256",
// "bytes"}]}. `inputs` are hashed in the order given, each once (duplicates and files that
// cannot be read are left out: a result is never refused for its provenance).
std::string ProvenanceJson(const std::vector<std::string>& inputs, const std::string& indent);

}  // namespace ttfit
