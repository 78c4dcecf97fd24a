// The torsional network: nodes with inertia, force elements, constraints, sensors and the
// excitation point. Structure only; values live in a ParameterSet (models/parameters.hpp).
#pragma once

#include "models/element.hpp"
#include "models/parameters.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ttfit::models {

struct Node {
  std::string name;
  int inertia = -1;            // parameter index
  double initial_angle = 0;    // rad, for free simulations
  double initial_speed = 0;    // rad/s, for free simulations
  std::string source;          // file:line
};

struct Sensor {
  enum class Kind { Torque, Speed };
  std::string name;
  Kind kind = Kind::Torque;
  std::vector<int> elements;   // Torque: elements whose carried torques are summed
  int node = -1;               // Speed: node index
};

enum class ExcitationKind { Torque, Speed };

class Network {
 public:
  std::string name;
  std::string description;
  std::string source_file;
  // A variant (docs/model_format.md "Variants"): its base file as written (`base:`), the path
  // that resolves to (relative to the variant's directory), and where the scalar stands.
  std::string base_written, base_resolved;
  ValueLocation base_location;
  std::vector<std::string> pinned;             // the model's `pinned:` list, a base's included
  std::vector<Node> nodes;
  std::vector<std::unique_ptr<Element>> elements;
  std::vector<std::unique_ptr<Constraint>> constraints;
  std::vector<Sensor> sensors;
  int excitation_node = -1;                    // where the test plan's torque enters
  ExcitationKind excitation_kind = ExcitationKind::Torque;
  int speed_node = -1;                         // node whose mean speed is the operating speed
  std::string ttfrf_output = "T_out";          // sensor names of the TTFRF ratio
  std::string ttfrf_input = "T_in";            // "" or absent sensor: the excitation torque

  // Layout of the physical coordinate vector: node angles, then each element's extra dofs.
  int num_nodes() const { return static_cast<int>(nodes.size()); }
  int num_coords() const { return num_coords_; }
  int num_states() const { return num_states_; }        // first-order element states
  int first_extra(int element) const { return first_extra_[static_cast<size_t>(element)]; }
  int first_state(int element) const { return first_state_[static_cast<size_t>(element)]; }
  // Local dof -> coordinate index (kGround for ground ports).
  int LocalCoord(int element, int local) const;
  std::string CoordName(int coord) const;

  std::optional<int> FindNode(const std::string& n) const;
  std::optional<int> FindElement(const std::string& n) const;
  std::optional<int> FindSensor(const std::string& n) const;

  // Called once after elements are added: assigns coordinates and states.
  void Finalize();

 private:
  int num_coords_ = 0;
  int num_states_ = 0;
  std::vector<int> first_extra_;
  std::vector<int> first_state_;
};

// A loaded model: its (shared, immutable) network and the parameter values from the file.
struct Model {
  std::shared_ptr<const Network> network;
  ParameterSet parameters;
};

}  // namespace ttfit::models
