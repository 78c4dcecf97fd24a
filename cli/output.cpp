#include "cli/output.hpp"

#include "common/atomic_file.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace ttfit::cli {

void WriteTextAtomic(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  WriteFileAtomically(path, text);
}

}  // namespace ttfit::cli
