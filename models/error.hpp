// Error types of the models layer.
#pragma once

#include <stdexcept>
#include <string>

namespace ttfit::models {

// Bad user input in a model file or a parameter value. The message is one line naming the
// place ("file.yaml:12: elements.damper.stiffness: ...").
class ModelError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A computation on a valid model failed (singular system, integration failure, ...).
class ComputationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ttfit::models
