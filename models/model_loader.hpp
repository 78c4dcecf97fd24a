// Loads a YAML model file (docs/model_format.md) into a Model. Every error is one line naming
// file:line and the key path.
#pragma once

#include "models/network.hpp"

#include <string>

namespace ttfit::models {

Model LoadModel(const std::string& path);
// A variant's `base:` (docs/model_format.md "Variants") is read from disk relative to the
// folder of `source_name`.
Model LoadModelFromString(const std::string& yaml_text, const std::string& source_name);

}  // namespace ttfit::models
