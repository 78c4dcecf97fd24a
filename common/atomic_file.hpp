// Atomic text output shared by every layer: write PATH.tmp, then rename it over PATH, so a
// failed write never leaves a partial file. No physics, no measurements.
#pragma once

#include <string>

namespace ttfit {

// Writes `text` to `path` atomically. Throws std::runtime_error naming the file on failure
// (the temporary file is removed).
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace ttfit
