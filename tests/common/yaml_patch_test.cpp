// common/yaml_patch: edits keep every other byte of the file, and the result parses to the
// intended tree, for flow and block forms, comments, quotes, CRLF and a byte-order mark.
#include "common/yaml_patch.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

namespace ttfit::yaml_patch {
namespace {

const std::string kModel =
    "# a model\n"
    "nodes:\n"
    "  a: {inertia: 1 kg m^2}   # node a\n"
    "  b: {inertia: 2 kg m^2}\n"
    "elements:\n"
    "  k:  {type: spring, between: [a, b], stiffness: 10 Nm/deg}   # the spring\n"
    "  fr: {type: friction, between: [a, b], slip_speed: 0.3 rad/s,\n"
    "       torque: {table: {speed: [0 rpm, 1000 rpm], torque: [1 Nm, 2 Nm]}}}\n"
    "# trailing comment\n"
    "sensors:\n"
    "  T: {torque_of: k}\n";

TEST(YamlPatch, InsertsAnElementBeforeTheFirstAtItsIndentation) {
  const std::string out = InsertMapEntry(kModel, "m.yaml", {"elements"}, "d", "{type: damper, between: [a, b]}", "new");
  EXPECT_EQ(out, "# a model\n"
                 "nodes:\n"
                 "  a: {inertia: 1 kg m^2}   # node a\n"
                 "  b: {inertia: 2 kg m^2}\n"
                 "elements:\n"
                 "  d: {type: damper, between: [a, b]}  # new\n"
                 "  k:  {type: spring, between: [a, b], stiffness: 10 Nm/deg}   # the spring\n"
                 "  fr: {type: friction, between: [a, b], slip_speed: 0.3 rad/s,\n"
                 "       torque: {table: {speed: [0 rpm, 1000 rpm], torque: [1 Nm, 2 Nm]}}}\n"
                 "# trailing comment\n"
                 "sensors:\n"
                 "  T: {torque_of: k}\n");
  const YAML::Node n = YAML::Load(out);
  EXPECT_EQ(n["elements"]["d"]["type"].as<std::string>(), "damper");
  EXPECT_EQ(n["elements"].size(), 3u);
}

TEST(YamlPatch, InsertsIntoAFlowMapAfterItsBrace) {
  const std::string out = InsertMapEntry(kModel, "m.yaml", {"elements", "k"}, "note", "x");
  EXPECT_NE(out.find("  k:  {note: x, type: spring,"), std::string::npos);
  EXPECT_EQ(YAML::Load(out)["elements"]["k"]["note"].as<std::string>(), "x");
  EXPECT_THROW(InsertMapEntry(kModel, "m.yaml", {"elements", "k"}, "type", "y"), std::runtime_error);
}

TEST(YamlPatch, ReplacesANestedFlowValueAcrossLines) {
  const std::string out =
      ReplaceValue(kModel, "m.yaml", {"elements", "fr", "torque"}, "{table: {speed: [750 rpm], torque: [3 Nm]}}");
  EXPECT_NE(out.find("       torque: {table: {speed: [750 rpm], torque: [3 Nm]}}}\n# trailing comment"), std::string::npos);
  EXPECT_EQ(YAML::Load(out)["elements"]["fr"]["torque"]["table"]["torque"][0].as<std::string>(), "3 Nm");
  // only that span changed
  EXPECT_EQ(out.substr(0, out.find("torque: {table")), kModel.substr(0, kModel.find("torque: {table")));
}

TEST(YamlPatch, ReplacesPlainAndQuotedScalarsKeepingComments) {
  const std::string text = "model: base.yaml   # the model\ndataset: 'a b.h5'\nplan: \"p.yaml\"\nx: [1, 2]\n";
  std::string out = ReplaceValue(text, "c.yaml", {"model"}, "new.yaml");
  out = ReplaceValue(out, "c.yaml", {"dataset"}, "../d.h5");
  out = ReplaceValue(out, "c.yaml", {"plan"}, "q.yaml");
  out = ReplaceValue(out, "c.yaml", {"x", "1"}, "5");
  EXPECT_EQ(out, "model: new.yaml   # the model\ndataset: ../d.h5\nplan: q.yaml\nx: [1, 5]\n");
  EXPECT_THROW(ReplaceValue(text, "c.yaml", {"nothing"}, "1"), std::runtime_error);
}

TEST(YamlPatch, AppendsToBlockAndFlowSequencesAndCreatesAMissingOne) {
  const std::string text =
      "parameters:\n"
      "  - {path: a, lower: 1, upper: 2}\n"
      "  - path: b       # block item\n"
      "    lower: 0\n"
      "# between\n"
      "tables: []\n"
      "bands: [3, 16]\n";
  std::string out = AppendSequenceItem(text, "c.yaml", {"parameters"}, "{path: c, lower: 0, upper: 1}", "added");
  out = AppendSequenceItem(out, "c.yaml", {"tables"}, "{path: t}");
  out = AppendSequenceItem(out, "c.yaml", {"bands"}, "[20, 30]");
  out = AppendSequenceItem(out, "c.yaml", {"extra"}, "1");
  EXPECT_EQ(out,
            "parameters:\n"
            "  - {path: a, lower: 1, upper: 2}\n"
            "  - path: b       # block item\n"
            "    lower: 0\n"
            "  - {path: c, lower: 0, upper: 1}  # added\n"
            "# between\n"
            "tables: [{path: t}]\n"
            "bands: [3, 16, [20, 30]]\n"
            "extra:\n"
            "  - 1\n");
  const YAML::Node n = YAML::Load(out);
  EXPECT_EQ(n["parameters"].size(), 3u);
  EXPECT_EQ(n["parameters"][2]["path"].as<std::string>(), "c");
}

TEST(YamlPatch, RemovesMapEntriesAndSequenceItems) {
  const std::string text =
      "tables:\n"
      "  - {path: f, lower: 0 Nm, fixed_knots: [3000 rpm], upper: 20 Nm}\n"
      "parameters:\n"
      "  - {path: a}\n"
      "  - path: b\n"
      "    lower: 1\n"
      "  - {path: c}\n"
      "initial_from: x.json   # old\n"
      "mode: linear\n";
  std::string out = RemoveMapEntry(text, "c.yaml", {"tables", "0"}, "fixed_knots");
  out = RemoveSequenceItem(out, "c.yaml", {"parameters"}, 1);
  out = RemoveMapEntry(out, "c.yaml", {}, "initial_from");
  EXPECT_EQ(out,
            "tables:\n"
            "  - {path: f, lower: 0 Nm, upper: 20 Nm}\n"
            "parameters:\n"
            "  - {path: a}\n"
            "  - {path: c}\n"
            "mode: linear\n");
  const std::string flow = "x: [1, 2, 3]\n";
  EXPECT_EQ(RemoveSequenceItem(flow, "f", {"x"}, 2), "x: [1, 2]\n");
  EXPECT_EQ(RemoveSequenceItem(flow, "f", {"x"}, 0), "x: [2, 3]\n");
  EXPECT_THROW(RemoveSequenceItem(flow, "f", {"x"}, 3), std::runtime_error);
}

TEST(YamlPatch, EditsBlockItemsAndBlockCollections) {
  const std::string text =
      "tables:\n"
      "  - path: f\n"
      "    upper: 20 Nm\n"
      "    fixed_knots: [3000 rpm]   # held\n"
      "  - path: g\n"
      "speeds:\n"
      "  - 1\n"
      "  - 2\n"
      "mode: linear\n";
  std::string out = RemoveMapEntry(text, "c.yaml", {"tables", "0"}, "fixed_knots");
  EXPECT_EQ(out, "tables:\n  - path: f\n    upper: 20 Nm\n  - path: g\nspeeds:\n  - 1\n  - 2\nmode: linear\n");
  out = ReplaceValue(out, "c.yaml", {"speeds"}, "[750, 1500]");
  EXPECT_EQ(out, "tables:\n  - path: f\n    upper: 20 Nm\n  - path: g\nspeeds:\n  [750, 1500]\nmode: linear\n");
  EXPECT_EQ(YAML::Load(out)["speeds"][1].as<int>(), 1500);
  out = InsertMapEntry(out, "c.yaml", {"tables", "1"}, "lower", "0 Nm");
  EXPECT_NE(out.find("  - lower: 0 Nm\n    path: g\n"), std::string::npos) << out;
  EXPECT_EQ(YAML::Load(out)["tables"][1]["lower"].as<std::string>(), "0 Nm");
  // a key that shares its line with the item's dash cannot be removed by lines
  EXPECT_THROW(RemoveMapEntry(out, "c.yaml", {"tables", "1"}, "lower"), std::runtime_error);
}

TEST(YamlPatch, KeepsCrlfAndAByteOrderMark) {
  const std::string text = "\xEF\xBB\xBFmodel: a.yaml\r\nelements:\r\n  k: {stiffness: 1}\r\n";
  std::string out = ReplaceValue(text, "c.yaml", {"model"}, "b.yaml");
  out = InsertMapEntry(out, "c.yaml", {"elements"}, "d", "{damping: 2}");
  EXPECT_EQ(out, "\xEF\xBB\xBFmodel: b.yaml\r\nelements:\r\n  d: {damping: 2}\r\n  k: {stiffness: 1}\r\n");
  EXPECT_EQ(YAML::Load(out.substr(3))["elements"]["d"]["damping"].as<int>(), 2);
}

TEST(YamlPatch, RefusesWhatItCannotEditWithOneLine) {
  EXPECT_THROW(ReplaceValue("a: &x 1\nb: *x\n", "c.yaml", {"a"}, "2"), std::runtime_error);
  EXPECT_THROW(ReplaceValue("a: [1,\n", "c.yaml", {"a"}, "2"), std::invalid_argument);
  try {
    ReplaceValue("a: 1\n", "c.yaml", {"b", "c"}, "2");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "c.yaml: b.c: no such key");
  }
  EXPECT_TRUE(Has(kModel, {"elements", "fr", "torque", "table"}));
  EXPECT_FALSE(Has(kModel, {"elements", "zz"}));
}

}  // namespace
}  // namespace ttfit::yaml_patch
