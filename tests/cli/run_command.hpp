// For the CLI tests: run a shell command (exit status and combined stdout+stderr), name a
// temporary path of this process, read a file back.
#pragma once

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace ttfit::testing {

inline int RunCommand(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string text;
  std::array<char, 4096> buf{};
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) text.append(buf.data(), n);
  if (out) *out = text;
  return WEXITSTATUS(pclose(p));
}

// <temporary folder>/ttfit_<prefix>_<pid>_<name>: no two test processes share it.
inline std::filesystem::path TempPath(const std::string& prefix, const std::string& name) {
  return std::filesystem::temp_directory_path() / ("ttfit_" + prefix + "_" + std::to_string(::getpid()) + "_" + name);
}

// A file's whole content ("" when it cannot be read).
inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace ttfit::testing
