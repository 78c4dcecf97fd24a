// Runs a shell command for the CLI tests: exit status and combined stdout+stderr.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace ttfit::testing {

inline int RunCommand(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string text;
  std::array<char, 4096> buf{};
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) text.append(buf.data(), n);
  if (out) *out = text;
  return WEXITSTATUS(pclose(p));
}

}  // namespace ttfit::testing
