// Output helpers for commands: atomic text files (write FILE.tmp, then rename) or stdout.
#pragma once

#include <string>

namespace ttfit::cli {

// Writes `text` to `path` atomically; "" or "-" writes to stdout.
void WriteTextAtomic(const std::string& path, const std::string& text);

}  // namespace ttfit::cli
