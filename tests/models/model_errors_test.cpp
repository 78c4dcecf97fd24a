// Bad model files give one-line errors naming file:line and the key path. The messages are
// pinned: users and scripts read them.
#include "models/element_builder.hpp"
#include "models/error.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <regex>

namespace ttfit::models {
namespace {

std::string Base(const std::string& nodes_extra = "", const std::string& elements_extra = "",
                 const std::string& shaft = "{type: spring, between: [J1, J2], stiffness: 1000 Nm/rad}",
                 const std::string& j1 = "0.07 kg m^2") {
  return "model: t\n"
         "nodes:\n"
         "  J1: {inertia: " + j1 + "}\n"
         "  J2: {inertia: 1.37 kg m^2}\n" + nodes_extra +
         "elements:\n"
         "  shaft: " + shaft + "\n" + elements_extra +
         "excitation: {node: J1}\n";
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadModelFromString(yaml, "bad.yaml");
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "error must be one line: " << msg;
    return msg;
  }
  ADD_FAILURE() << "no error for:\n" << yaml;
  return "";
}

TEST(ModelErrors, ValidBaseLoads) { EXPECT_NO_THROW(LoadModelFromString(Base(), "ok.yaml")); }

TEST(ModelErrors, UnknownElementType) {
  std::string known;
  for (const auto& t : ElementTypes()) known += (known.empty() ? "" : ", ") + t.name;
  EXPECT_EQ(ErrorOf(Base("", "", "{type: sprung, between: [J1, J2], stiffness: 1000 Nm/rad}")),
            "bad.yaml:6: elements.shaft.type: unknown element type 'sprung' (known: " + known + ")");
  EXPECT_NE(known.find("spring, damper, spring_damper, structural_damper"), std::string::npos);
}

TEST(ModelErrors, UndefinedNode) {
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J9], stiffness: 1000 Nm/rad}")),
            "bad.yaml:6: elements.shaft.between[1]: undefined node 'J9'");
}

TEST(ModelErrors, ZeroAndNegativeInertia) {
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: 1000 Nm/rad}", "0 kg m^2")),
            "bad.yaml:3: nodes.J1.inertia: inertia must be > 0 (got 0 kg m^2)");
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: 1000 Nm/rad}", "-0.07 kg m^2")),
            "bad.yaml:3: nodes.J1.inertia: inertia must be > 0 (got -0.07 kg m^2)");
}

TEST(ModelErrors, UnknownUnit) {
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: 1000 lbf in/rad}")),
            "bad.yaml:6: elements.shaft.stiffness: unknown unit 'lbf in/rad' for a stiffness (accepted: Nm/rad, "
            "Nm/deg, kNm/rad)");
  // A unit of the wrong kind is refused the same way.
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: 1000 Nm/rpm}")),
            "bad.yaml:6: elements.shaft.stiffness: unknown unit 'Nm/rpm' for a stiffness (accepted: Nm/rad, Nm/deg, "
            "kNm/rad)");
}

TEST(ModelErrors, MissingRequiredKey) {
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2]}")),
            "bad.yaml:6: elements.shaft: missing required key 'stiffness'");
  EXPECT_EQ(ErrorOf("model: t\nelements: {}\n"), "bad.yaml:1: (top level): missing required key 'nodes'");
}

TEST(ModelErrors, DuplicateName) {
  EXPECT_EQ(ErrorOf("model: t\nnodes:\n  J1: {inertia: 1}\n  J1: {inertia: 2}\nelements: {}\n"),
            "bad.yaml:4: nodes.J1: duplicate name 'J1'");
  EXPECT_EQ(ErrorOf(Base("", "  J2: {type: damper, between: [J1, J2], damping: 1 Nm s/rad}\n")),
            "bad.yaml:7: elements.J2: duplicate name 'J2' (already a node or element)");
}

TEST(ModelErrors, FloatingSubNetwork) {
  EXPECT_EQ(ErrorOf(Base("  A: {inertia: 1}\n  B: {inertia: 1}\n", "  ab: {type: spring, between: [A, B], stiffness: 10}\n")),
            "bad.yaml:5: nodes.A: floating sub-network {A, B}: not connected to ground, the excitation or a source");
}

TEST(ModelErrors, InvertedToothCounts) {
  EXPECT_EQ(ErrorOf(Base("  J3: {inertia: 0.002}\n",
                         "  g: {type: planetary, sun: J3, ring: ground, carrier: J1, sun_teeth: 81, ring_teeth: 39}\n")),
            "bad.yaml:8: elements.g.ring_teeth: ring_teeth (39) must exceed sun_teeth (81): tooth counts inverted?");
}

TEST(ModelErrors, UnknownKeyAndSyntax) {
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: 1000 Nm/rad, stifness: 3}")),
            "bad.yaml:6: elements.shaft.stifness: unknown key 'stifness' (allowed: between, stiffening, stiffness, type)");
  const std::string msg = ErrorOf("model: t\nnodes: {J1: {inertia: 1}\n");
  EXPECT_EQ(msg.rfind("bad.yaml:", 0), 0u) << msg;
  EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
}

TEST(ModelErrors, UnknownParameterPathNamesTheKnownOnes) {
  const Model m = LoadModelFromString(Base(), "ok.yaml");
  try {
    (void)m.parameters.Index("shaft.stifness");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown parameter path 'shaft.stifness' (known: shaft.stiffness)");
  }
}


// Parameters that would make the network active (unstable) are refused where they are
// written: every element of the catalogue is passive or a stabilising controller when its
// gains, stiffnesses, dampings and frictions are non-negative, so the sign rules are the
// stability guard.
TEST(ModelErrors, UnstableParametersAreRefused) {
  EXPECT_EQ(ErrorOf(Base("", "  pi: {type: pi_speed_controller, node: J2, kp: -8 Nm s/rad, ki: 80 Nm/rad}\n")),
            "bad.yaml:7: elements.pi.kp: must be >= 0 (got -8 Nm s/rad)");
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring_damper, between: [J1, J2], stiffness: 1000 Nm/rad, damping: -0.1 Nm s/rad}")),
            "bad.yaml:6: elements.shaft.damping: must be >= 0 (got -0.1 Nm s/rad)");
  EXPECT_EQ(ErrorOf(Base("", "", "{type: spring, between: [J1, J2], stiffness: -1000 Nm/rad}")),
            "bad.yaml:6: elements.shaft.stiffness: must be > 0 (got -1000 Nm/rad)");
  // ... and by the parameter set when an estimator tries such a value.
  Model m = LoadModelFromString(Base(), "ok.yaml");
  EXPECT_THROW(m.parameters.Set("shaft.stiffness", -5.0), std::invalid_argument);
}

// A ttfrf block that leaves out `input` while the torque sensor T_in exists would divide by the
// excitation torque behind the user's back (a rig's TTFRF came out 0.79 instead of 0.85 at
// 2.2 Hz that way): refused; `input: T_in` or `input: excitation` says which is meant.
TEST(ModelErrors, TtfrfInputMustBeNamedWhenTInExists) {
  const std::string sensors = "sensors:\n  T_in: {torque_of: shaft}\n  T_out: {torque_of: shaft}\n";
  EXPECT_EQ(ErrorOf(Base() + sensors + "ttfrf: {output: T_out}\n"),
            "bad.yaml:11: ttfrf: no 'input' although the torque sensor 'T_in' exists: write 'input: T_in' (the "
            "sensor) or 'input: excitation' (the excitation torque)");
  EXPECT_EQ(LoadModelFromString(Base() + sensors + "ttfrf: {output: T_out, input: T_in}\n", "ok.yaml").network->ttfrf_input,
            "T_in");
  EXPECT_EQ(LoadModelFromString(Base() + sensors + "ttfrf: {output: T_out, input: excitation}\n", "ok.yaml").network->ttfrf_input,
            "");
  EXPECT_EQ(ErrorOf(Base() + sensors + "ttfrf: {output: T_out, input: T_x}\n"),
            "bad.yaml:11: ttfrf.input: undefined sensor 'T_x' (a sensor name, or 'excitation' for the excitation torque)");
  // no T_in sensor: the excitation torque, as documented
  EXPECT_EQ(LoadModelFromString(Base() + "sensors:\n  T_out: {torque_of: shaft}\nttfrf: {output: T_out}\n", "ok.yaml")
                .network->ttfrf_input,
            "");
}

}  // namespace
}  // namespace ttfit::models
