// Writing parameter values into a model file's own text (models/model_writer.hpp): every form a
// value can take in a model file, the recorded locations, what stays byte for byte (comments,
// quoting, CRLF), defaults, derived values and the reload check.
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"
#include "models/network.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

using Form = ValueLocation::Form;

// The model's values with some of them replaced (path -> SI).
std::vector<double> With(const Model& m, const std::vector<std::pair<std::string, double>>& set) {
  std::vector<double> v = m.parameters.values();
  for (const auto& [path, si] : set) v[static_cast<size_t>(m.parameters.Index(path))] = si;
  return v;
}

// Writes `set` into `text`, reloads, and checks every parameter against the written vector.
std::string WriteAndCheck(const std::string& text, const std::vector<std::pair<std::string, double>>& set,
                          const std::string& header = "") {
  const Model m = LoadModelFromString(text, "m.yaml");
  const std::vector<double> v = With(m, set);
  const std::string out = WriteParameterValues(text, "m.yaml", v, header);
  const Model back = LoadModelFromString(out, "back.yaml");
  EXPECT_EQ(back.parameters.size(), m.parameters.size());
  for (int i = 0; i < m.parameters.size() && i < back.parameters.size(); ++i) {
    EXPECT_EQ(back.parameters.info(i).path, m.parameters.info(i).path);
    if (m.parameters.info(i).location.form == Form::Derived) continue;
    EXPECT_NEAR(back.parameters[i], v[static_cast<size_t>(i)], 1e-12 * std::abs(v[static_cast<size_t>(i)]))
        << m.parameters.info(i).path;
  }
  return out;
}

// `text` with the first occurrence of `from` replaced by `to` (the expected output).
std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) text.replace(p, from.size(), to);
  return text;
}

std::string ErrorOf(const std::string& text, const std::vector<std::pair<std::string, double>>& set) {
  const Model m = LoadModelFromString(text, "m.yaml");
  try {
    WriteParameterValues(text, "m.yaml", With(m, set));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

const char* kDyno = R"(# Sun pTVA on the dyno: ±0.5 % (a UTF-8 comment before the values)
model: dyno
nodes:
  J1: {inertia: 0.07 kg m^2}        # drive motor
  J2: 1.37 kg m^2                   # shorthand
  J3:
    inertia: 2073 g cm^2            # block map
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.48 Nm s/rad}  # tail
  rubber:
    type: spring_damper
    between: [J2, J3]
    stiffness: "47.39 Nm/rad"       # double-quoted
    damping: '0.2 Nm s/rad'         # single-quoted
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
)";

TEST(ModelWriter, LocationsAreRecordedForEveryFormOfTheDynoFile) {
  const Model m = LoadModelFromString(kDyno, "m.yaml");
  const auto& ps = m.parameters;
  const auto loc = [&](const std::string& p) { return ps.info(ps.Index(p)).location; };
  EXPECT_EQ(loc("J1.inertia").form, Form::Scalar);
  EXPECT_EQ(loc("J1.inertia").line, 3);   // 0-based: line 4 of the file
  EXPECT_EQ(loc("J1.inertia").column, 16);
  EXPECT_TRUE(loc("J1.inertia").flow);
  EXPECT_EQ(loc("J1.inertia").unit, "kg m^2");
  EXPECT_EQ(loc("J2.inertia").form, Form::Scalar);  // shorthand: the node's own scalar
  EXPECT_EQ(loc("J2.inertia").line, 4);
  EXPECT_EQ(loc("J2.inertia").column, 6);
  EXPECT_FALSE(loc("J2.inertia").flow);
  EXPECT_EQ(loc("J3.inertia").unit, "g cm^2");
  EXPECT_EQ(loc("rubber.stiffness").scalar, "47.39 Nm/rad");
  EXPECT_EQ(loc("rubber.stiffness").line, 12);
  EXPECT_EQ(loc("rubber.stiffness").column, 15);  // the opening quote
  const std::string text = kDyno;
  EXPECT_EQ(text.substr(static_cast<size_t>(loc("shaft.damping").pos), 4), "0.48");  // byte offset past the '±'
}

TEST(ModelWriter, ScalarsKeepTheirUnitQuotesAndCommentsAndOnlyTheNumberChanges) {
  const std::string out = WriteAndCheck(kDyno, {{"shaft.stiffness", 1300.5},
                                                {"shaft.damping", 0.515},
                                                {"J1.inertia", 0.0715},
                                                {"J2.inertia", 1.3712},
                                                {"J3.inertia", 2.5e-4},
                                                {"rubber.stiffness", 47.125},
                                                {"rubber.damping", 0.25}});
  std::string want = Replaced(kDyno, "stiffness: 1295.7 Nm/rad", "stiffness: 1300.5 Nm/rad");
  want = Replaced(want, "damping: 0.48 Nm s/rad", "damping: 0.515 Nm s/rad");
  want = Replaced(want, "{inertia: 0.07 kg m^2}", "{inertia: 0.0715 kg m^2}");
  want = Replaced(want, "J2: 1.37 kg m^2  ", "J2: 1.3712 kg m^2  ");
  want = Replaced(want, "inertia: 2073 g cm^2",  // in the unit written
                  "inertia: " + RoundTripNumber(FromSi(2.5e-4, "g cm^2", Quantity::Inertia)) + " g cm^2");
  want = Replaced(want, "\"47.39 Nm/rad\"", "\"47.125 Nm/rad\"");
  want = Replaced(want, "'0.2 Nm s/rad'", "'0.25 Nm s/rad'");
  EXPECT_EQ(out, want);
}

TEST(ModelWriter, UnchangedValuesLeaveTheTextAsItWasUnderTheHeader) {
  const Model m = LoadModelFromString(kDyno, "m.yaml");
  EXPECT_EQ(WriteParameterValues(kDyno, "m.yaml", m.parameters.values()), kDyno);
  EXPECT_EQ(WriteParameterValues(kDyno, "m.yaml", m.parameters.values(), "Fitted by test"),
            std::string("# Fitted by test\n") + kDyno);
}

TEST(ModelWriter, ValuesAreWrittenInTheUsersUnitAndRoundTrip) {
  const std::string text = "nodes: {J1: {inertia: 0.07 kg m^2}, J2: {inertia: 1.37 kg m^2}}\n"
                           "elements:\n"
                           "  d: {type: spring_damper, between: [J1, J2], stiffness: 17 Nm/deg, damping: 0.05 Nm/rpm}\n"
                           "excitation: {node: J1}\n";
  const double k = 17.123456789012345 / kDegToRad, c = 0.1 / 3;  // SI; c in Nm s/rad
  const std::string out = WriteAndCheck(text, {{"d.stiffness", k}, {"d.damping", c}});
  const std::string ks = RoundTripNumber(FromSi(k, "Nm/deg", Quantity::Stiffness));
  const std::string cs = RoundTripNumber(FromSi(c, "Nm/rpm", Quantity::Damping));
  EXPECT_EQ(ks.substr(0, 10), "17.1234567");
  EXPECT_EQ(out, Replaced(Replaced(text, "17 Nm/deg", ks + " Nm/deg"), "0.05 Nm/rpm", cs + " Nm/rpm"));
  EXPECT_EQ(RoundTripNumber(0.1), "0.1");
  EXPECT_EQ(std::stod(RoundTripNumber(c)), c);
}

const char* kStaged = R"(nodes:
  a: {inertia: 0.3 kg m^2}
  b: {inertia: 0.1 kg m^2}
elements:
  k: {type: staged_spring, between: [a, b], stiffness: [17 Nm/deg, 40 Nm/deg],  # two stages
      knees: [6 deg], stop: {angle: 9 deg, stiffness: 2000 Nm/deg}}
  f: {type: friction, between: [a, b], slip_speed: 0.3 rad/s,
      torque: {table: {speed: [0 rpm, 1000 rpm, 2000 rpm], torque: [2 Nm, 3 Nm, 4.5 Nm]}}}
excitation: {node: a}
)";

TEST(ModelWriter, ListsOfQuantitiesGetEachItemWrittenInItsOwnUnit) {
  const Model m = LoadModelFromString(kStaged, "m.yaml");
  EXPECT_EQ(m.parameters.info(m.parameters.Index("k.stiffness[1]")).location.form, Form::ListItem);
  EXPECT_EQ(m.parameters.info(m.parameters.Index("k.stop.angle")).location.form, Form::Scalar);
  EXPECT_EQ(m.parameters.info(m.parameters.Index("f.torque[2]")).location.form, Form::ListItem);
  const double deg = 1 / kDegToRad;
  const std::string out = WriteAndCheck(kStaged, {{"k.stiffness[1]", 20.5 * deg},
                                                  {"k.knees[0]", 6.5 * kDegToRad},
                                                  {"k.stop.stiffness", 2500 * deg},
                                                  {"f.torque[0]", 2.25},
                                                  {"f.torque[2]", 4.75}});
  std::string want = Replaced(kStaged, "40 Nm/deg]", RoundTripNumber(FromSi(20.5 * deg, "Nm/deg", Quantity::Stiffness)) + " Nm/deg]");
  want = Replaced(want, "[6 deg]", "[" + RoundTripNumber(FromSi(6.5 * kDegToRad, "deg", Quantity::Angle)) + " deg]");
  want = Replaced(want, "2000 Nm/deg", RoundTripNumber(FromSi(2500 * deg, "Nm/deg", Quantity::Stiffness)) + " Nm/deg");
  want = Replaced(want, "[2 Nm, 3 Nm, 4.5 Nm]", "[2.25 Nm, 3 Nm, 4.75 Nm]");
  EXPECT_EQ(out, want);
}

TEST(ModelWriter, StringTablesAndValuesUnitMapsGetTheItemsNumberInTheListsUnit) {
  const std::string text = R"(nodes: {a: {inertia: 0.3 kg m^2}, b: {inertia: 0.1 kg m^2}}
elements:
  s: {type: spring, between: [a, b], stiffness: 100 Nm/rad}
  f: {type: friction, between: [a, b], slip_speed: 0.3 rad/s,
      torque: {table: {speed: "[0, 1000, 2000] rpm", torque: "[2, 3,4 ] Nm"}}}
  g:
    type: friction
    between: [a, b]
    slip_speed: 0.3 rad/s
    torque:
      table:
        speed: {values: [0, 1000], unit: rpm}
        torque: {values: [1.5, 2.5], unit: kNm}   # kilo on purpose
  h: {type: friction, between: [a, b], slip_speed: 0.3 rad/s,
      torque: {table: {speed: '[0, 1000] rpm', values: '[7, 8] Nm'}}}
excitation: {node: a}
)";
  const Model m = LoadModelFromString(text, "m.yaml");
  const auto& f2 = m.parameters.info(m.parameters.Index("f.torque[2]")).location;
  EXPECT_EQ(f2.form, Form::StringTable);
  EXPECT_EQ(f2.item, 2);
  EXPECT_EQ(f2.unit, "Nm");
  const auto& g1 = m.parameters.info(m.parameters.Index("g.torque[1]")).location;
  EXPECT_EQ(g1.form, Form::ValuesUnitMap);
  EXPECT_EQ(g1.unit, "kNm");
  EXPECT_EQ(m.parameters.info(m.parameters.Index("h.torque[0]")).location.form, Form::StringTable);
  const std::string out =
      WriteAndCheck(text, {{"f.torque[0]", 2.5}, {"f.torque[2]", 4.125}, {"g.torque[1]", 2750}, {"h.torque[1]", 8.5}});
  std::string want = Replaced(text, "\"[2, 3,4 ] Nm\"", "\"[2.5, 3,4.125 ] Nm\"");
  want = Replaced(want, "[1.5, 2.5], unit: kNm", "[1.5, 2.75], unit: kNm");
  want = Replaced(want, "'[7, 8] Nm'", "'[7, 8.5] Nm'");
  EXPECT_EQ(out, want);
}

TEST(ModelWriter, CrlfLineEndingsAndByteOrderMarkStay) {
  std::string text;
  for (char c : std::string(kStaged)) {
    if (c == '\n') text += "\r\n";
    else text += c;
  }
  text = "\xEF\xBB\xBF" + text;
  const std::string out = WriteAndCheck(text, {{"f.torque[1]", 3.5}, {"a.inertia", 0.35}}, "Fitted by test");
  std::string want = Replaced(text, "[2 Nm, 3 Nm,", "[2 Nm, 3.5 Nm,");
  want = Replaced(want, "0.3 kg m^2", "0.35 kg m^2");
  want.insert(3, "# Fitted by test\r\n");
  EXPECT_EQ(out, want);
}

TEST(ModelWriter, DefaultsAreInsertedIntoFlowAndBlockMaps) {
  const std::string text = R"(nodes: {a: {inertia: 0.3 kg m^2}, b: {inertia: 0.1 kg m^2}}
elements:
  s: {type: spring, between: [a, b], stiffness: 100 Nm/rad}
  loss: {type: structural_damper, across: s, loss_factor: 0.02}   # reference: default 70 Hz
  loss2:
    # the key goes before the first one
    type: structural_damper
    across: s
    loss_factor: 0.03
  drive: {type: torque_source, node: a,
          tones: [{frequency: 10 Hz, amplitude: 2 Nm}]}
  drive2:
    type: torque_source
    node: b
    tones:
      - frequency: 12 Hz
        amplitude: 1 Nm
  empty_ok: {type: torque_source, node: b, mean: 1 Nm, tones: [{frequency: 5 Hz, amplitude: 1 Nm, }]}
excitation: {node: a}
)";
  const Model m = LoadModelFromString(text, "m.yaml");
  const auto& ref = m.parameters.info(m.parameters.Index("loss.reference")).location;
  EXPECT_EQ(ref.form, Form::Default);
  EXPECT_EQ(ref.key, "reference");
  EXPECT_TRUE(ref.flow);
  EXPECT_EQ(m.parameters.info(m.parameters.Index("drive2.tones[0].phase")).location.form, Form::Default);
  const std::string out = WriteAndCheck(text, {{"loss.reference", 400},
                                               {"loss2.reference", 450},
                                               {"drive.mean", 1.5},
                                               {"drive.tones[0].phase", 0.25},
                                               {"drive2.tones[0].phase", -0.5},
                                               {"drive2.mean", 2},
                                               {"empty_ok.tones[0].phase", 0.125}});
  std::string want = Replaced(text, "loss_factor: 0.02}", "loss_factor: 0.02, reference: 400 rad/s}");
  want = Replaced(want, "    type: structural_damper\n", "    reference: 450 rad/s\n    type: structural_damper\n");
  want = Replaced(want, "tones: [{frequency: 10 Hz, amplitude: 2 Nm}]}",
                  "tones: [{frequency: 10 Hz, amplitude: 2 Nm, phase: 0.25 rad}], mean: 1.5 Nm}");
  want = Replaced(want, "    type: torque_source\n    node: b\n", "    mean: 2 Nm\n    type: torque_source\n    node: b\n");
  want = Replaced(want, "      - frequency: 12 Hz\n", "      - phase: -0.5 rad\n        frequency: 12 Hz\n");
  want = Replaced(want, "amplitude: 1 Nm, }", "amplitude: 1 Nm, phase: 0.125 rad }");
  EXPECT_EQ(out, want);
}

TEST(ModelWriter, DefaultsGoIntoMapsBehindAnAnchor) {
  const std::string text = "nodes: {a: {inertia: 0.3 kg m^2}, b: {inertia: 0.1 kg m^2}}\n"
                           "elements:\n"
                           "  s: {type: spring, between: [a, b], stiffness: 100 Nm/rad}\n"
                           "  loss: &l {type: structural_damper, across: s, loss_factor: 0.02}\n"
                           "  loss2: &m\n"
                           "    type: structural_damper\n"
                           "    across: s\n"
                           "    loss_factor: 0.02\n"
                           "excitation: {node: b}\n";
  const std::string out = WriteAndCheck(text, {{"loss.reference", 400}, {"loss2.reference", 410}});
  EXPECT_EQ(out, Replaced(Replaced(text, "loss_factor: 0.02}", "loss_factor: 0.02, reference: 400 rad/s}"),
                          "  loss2: &m\n    type", "  loss2: &m\n    reference: 410 rad/s\n    type"));
}

TEST(ModelWriter, InsertionSkipsQuotedScalarsButNotApostrophesInPlainOnes) {
  const std::string text = "nodes: {a: {inertia: 0.3 kg m^2}, b: {inertia: 0.1 kg m^2}}\n"
                           "elements:\n"
                           "  's}': {type: spring, between: [a, b], stiffness: 100 Nm/rad}\n"
                           "  j's: {type: spring, between: [a, b], stiffness: 200 Nm/rad}\n"
                           "  loss1: {type: structural_damper, across: 's}', loss_factor: 0.02}  # a '}' in quotes\n"
                           "  loss2: {type: structural_damper, across: j's, loss_factor: 0.02}\n"
                           "excitation: {node: b}\n";
  const std::string out = WriteAndCheck(text, {{"loss1.reference", 400}, {"loss2.reference", 410}});
  EXPECT_EQ(out, Replaced(Replaced(text, "across: 's}', loss_factor: 0.02}", "across: 's}', loss_factor: 0.02, reference: 400 rad/s}"),
                          "across: j's, loss_factor: 0.02}", "across: j's, loss_factor: 0.02, reference: 410 rad/s}"));
}

TEST(ModelWriter, TwoDefaultsIntoOneFlowMapAreSeparated) {
  const std::string text = "nodes: {a: {inertia: 0.3 kg m^2}}\n"
                           "elements:\n"
                           "  c: {type: cpa, host: a, mass: 0.3 kg, pivot_radius: 80 mm, order: 2, friction: 1 Nm}\n"
                           "excitation: {node: a}\n";
  const std::string out = WriteAndCheck(text, {{"c.damping", 0.01}, {"c.slip_speed", 0.1}});
  EXPECT_EQ(out, Replaced(text, "friction: 1 Nm}", "friction: 1 Nm, damping: 0.01 Nm s/rad, slip_speed: 0.1 rad/s}"));
}

TEST(ModelWriter, DerivedValuesAndConflictingAliasesAreRefusedNamingTheParameter) {
  const std::string text = "nodes: {a: {inertia: 0.3 kg m^2}, b: {inertia: 0.1 kg m^2}}\n"
                           "elements:\n"
                           "  s: {type: spring, between: [a, b], stiffness: 100 Nm/rad}\n"
                           "  motor: {type: speed_source, node: a, bandwidth: 500 Hz}\n"
                           "excitation: {node: b}\n"
                           "operating: {speed_node: a}\n";
  const Model m = LoadModelFromString(text, "m.yaml");
  EXPECT_EQ(m.parameters.info(m.parameters.Index("motor.stiffness")).location.form, Form::Derived);
  EXPECT_EQ(ErrorOf(text, {{"motor.stiffness", 1e6}}),
            "m.yaml:4: parameter 'motor.stiffness' (derived): cannot write the fitted value: it is computed by its "
            "element from other values and has no place in the model file");
  // a scalar shared through an alias cannot take two values
  const std::string alias = "nodes: {a: {inertia: &j 0.3 kg m^2}, b: {inertia: *j}}\n"
                            "elements:\n"
                            "  s: {type: spring, between: [a, b], stiffness: 100 Nm/rad}\n"
                            "excitation: {node: b}\n";
  EXPECT_NE(ErrorOf(alias, {{"a.inertia", 0.4}, {"b.inertia", 0.5}}).find("'a.inertia' and 'b.inertia' share one value"),
            std::string::npos);
  const std::string out = WriteAndCheck(alias, {{"a.inertia", 0.4}, {"b.inertia", 0.4}});
  EXPECT_EQ(out, Replaced(alias, "&j 0.3 kg", "&j 0.4 kg"));
  EXPECT_THROW(WriteAndCheck(alias, {{"a.inertia", 0.4}}), std::runtime_error);  // b would read back 0.4, not 0.3
}

TEST(ModelWriter, BlockScalarsAndPlainScalarsInBlockContext) {
  const std::string text = "nodes:\n"
                           "  a:\n"
                           "    inertia: >-\n"
                           "      0.3 kg m^2\n"
                           "  b:\n"
                           "    inertia: 0.1 kg m^2 # no space before? one is enough\n"
                           "elements:\n"
                           "  s:\n"
                           "    type: spring\n"
                           "    between:\n"
                           "      - a\n"
                           "      - b\n"
                           "    stiffness: +100 Nm/rad\n"
                           "excitation: {node: b}\n";
  const std::string out = WriteAndCheck(text, {{"a.inertia", 0.25}, {"b.inertia", 0.125}, {"s.stiffness", 1e-5}});
  std::string want = Replaced(text, "      0.3 kg m^2\n", "      0.25 kg m^2\n");
  want = Replaced(want, "0.1 kg m^2 #", "0.125 kg m^2 #");
  want = Replaced(want, "+100 Nm/rad", "1e-05 Nm/rad");
  EXPECT_EQ(out, want);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The shipped two_stage_td_locked baseline: stage2's stiffness list `[28 Nm/deg]` used to come
// back as a map ("elements.stage2.stiffness.0: unknown key '0'") and lose its fitted value.
TEST(ModelWriter, TwoStageTdLockedStage2StiffnessListIsWrittenInPlace) {
  const std::string path = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/two_stage_td_locked/baseline.yaml";
  const std::string text = ReadFile(path);
  ASSERT_FALSE(text.empty()) << path;
  const double deg = 1 / kDegToRad;
  const std::string out = WriteAndCheck(text, {{"stage2.stiffness[0]", 33.002 * deg},
                                               {"stage1.stiffness", 76.993 * deg},
                                               {"stage2_fric.torque[1]", 0.9995},
                                               {"stage2_loss.damping", 4.03}},
                                        "Fitted by ttfit fit from baseline.yaml (calibration calibrate.yaml)");
  std::string want = Replaced(text, "stiffness: [28 Nm/deg]",
                              "stiffness: [" + RoundTripNumber(FromSi(33.002 * deg, "Nm/deg", Quantity::Stiffness)) + " Nm/deg]");
  want = Replaced(want, "stiffness: 85 Nm/deg",
                  "stiffness: " + RoundTripNumber(FromSi(76.993 * deg, "Nm/deg", Quantity::Stiffness)) + " Nm/deg");
  want = Replaced(want, "torque: [2 Nm, 2 Nm, 3 Nm, 7 Nm]}}}\n  out_shaft", "torque: [2 Nm, 0.9995 Nm, 3 Nm, 7 Nm]}}}\n  out_shaft");
  want = Replaced(want, "damping: 0.0728 Nm s/rad}", "damping: 4.03 Nm s/rad}");
  want.insert(0, "# Fitted by ttfit fit from baseline.yaml (calibration calibrate.yaml)\n");
  EXPECT_EQ(out, want);
  const Model back = LoadModelFromString(out, "fitted.yaml");
  EXPECT_NEAR(back.parameters.Get("stage2.stiffness[0]") / (33.002 * deg), 1, 1e-12);
}

}  // namespace
}  // namespace ttfit::models
