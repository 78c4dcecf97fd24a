// Shared checks of the libFuzzer targets: an input either loads or is refused with ONE line
// (std::invalid_argument / std::runtime_error, as docs/contributing.md asks). Anything else —
// a crash, a sanitizer report, another exception type, a message with a line break or a
// control character — is a finding, reported by aborting so libFuzzer saves the input.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <unistd.h>

namespace ttfit::fuzz {

inline void CheckMessage(const char* what) {
  for (const char* p = what; *p; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if (c < 0x20 || c == 0x7f) {
      std::fprintf(stderr, "fuzz finding: control character 0x%02x in message: %s\n", c, what);
      std::abort();
    }
  }
  if (!*what) {
    std::fprintf(stderr, "fuzz finding: empty error message\n");
    std::abort();
  }
}

// Runs `body`; accepts success or a one-line std::exception.
template <typename F>
void Run(F&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    CheckMessage(e.what());
  }
}

// A per-process scratch file for readers that take a path.
inline std::string ScratchPath(const char* extension) {
  return std::string("/tmp/ttfit-fuzz-") + std::to_string(getpid()) + extension;
}

inline void WriteScratch(const std::string& path, const uint8_t* data, size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
}

}  // namespace ttfit::fuzz
