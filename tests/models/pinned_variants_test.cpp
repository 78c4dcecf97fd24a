// Pinned hardware and variants (docs/model_format.md "Pinned hardware", "Variants"): chapter 5's
// four builds of one converter as switches over one base model.
//   - A pinned build's linear TTFRF equals that of the same network written with the pinned
//     nodes merged into one (their inertias summed; a pinned CPA's pendulums lumped into the
//     host as m (R + r)^2), to 1e-9: pinned straight spring, pinned CPA, pinned damper.
//   - A variant file (`base:`, `pinned:`, `set:`) loads as the base with those switches, its
//     values are written back into the variant (never into the base), and `base:` is rewritten
//     when the written file goes elsewhere.
//   - Bad input: one line naming the file, the key and what is wrong.
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"
#include "models/network.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

namespace fs = std::filesystem;

// The locked damper with CPA of chapter 3/5 in the rig: arc spring pump -> turbine, CPA on the
// turbine (4 x 0.3 kg, R 80 mm, order 2: r = 20 mm), straight spring turbine -> hub with
// structural loss, viscous damping and friction.
std::string BaseText() {
  std::ifstream in(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/damper_cpa_locked/baseline.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// `text` without the lines that start (after indentation) with `key:`, and the continuation
// lines indented deeper than it.
std::string DropEntry(std::string text, const std::string& key) {
  const auto at = text.find("\n  " + key + ":");
  EXPECT_NE(at, std::string::npos) << key;
  if (at == std::string::npos) return text;
  auto end = text.find('\n', at + 1);
  while (end != std::string::npos && text.compare(end, 4, "\n   ") == 0) end = text.find('\n', end + 1);
  text.erase(at, end - at);
  return text;
}

std::vector<double> Tones() {
  std::vector<double> f;
  for (double x = 1; x <= 120; x += 0.5) f.push_back(x);
  return f;
}

// T_out / T_in of a model by a direct LU solve of its state space at each tone (the same
// numerical path for both models compared: the pinned one keeps its parallel friction, which
// sends ComputeTtfrf down the describing-function path; that path and the state-space path of a
// network without amplitude-dependent elements differ by up to 3e-9 at the 51 Hz pendulum
// resonance (zeta 0.0035), which is the solvers' rounding, not the pinning).
std::vector<std::complex<double>> DirectTtfrf(const Model& m, const OperatingPoint& op) {
  const Assembly a(*m.network, m.parameters.values(), op);
  const StateSpace ss = ComputeStateSpace(a);
  const Eigen::MatrixXcd H = ComputeFrequencyResponseDirect(ss, Tones());
  const int out = *m.network->FindSensor("T_out"), in = *m.network->FindSensor("T_in");
  std::vector<std::complex<double>> h;
  for (int i = 0; i < H.rows(); ++i) h.push_back(H(i, out) / H(i, in));
  return h;
}

void ExpectSameTtfrf(const Model& a, const Model& b, double tol) {
  for (const double rpm : {900.0, 1500.0, 2100.0}) {
    SCOPED_TRACE(rpm);
    OperatingPoint op;
    op.speed_rad_s = rpm * kRpmToRadPerS;
    op.mean_torque_Nm = 30;
    op.amplitude_Nm = 10;  // the straight spring's friction by its describing function
    const auto ha = DirectTtfrf(a, op), hb = DirectTtfrf(b, op);
    double worst = 0;
    size_t at = 0;
    for (size_t i = 0; i < ha.size(); ++i) {
      const double e = std::abs(ha[i] - hb[i]) / std::abs(hb[i]);
      if (e > worst) worst = e, at = i;
    }
    EXPECT_LE(worst, tol) << "at " << Tones()[at] << " Hz, |H| " << std::abs(hb[at]);
    // and the production path (ComputeTtfrf) agrees to the solvers' rounding
    const Ttfrf ta = ComputeTtfrf(Assembly(*a.network, a.parameters.values(), op), Tones());
    const Ttfrf tb = ComputeTtfrf(Assembly(*b.network, b.parameters.values(), op), Tones());
    for (size_t i = 0; i < ha.size(); ++i) {
      EXPECT_LE(std::abs(ta.value[i] - tb.value[i]), 1e-7 * std::abs(tb.value[i])) << Tones()[i];
    }
  }
}

Model Load(const std::string& text) { return LoadModelFromString(text, "m.yaml"); }

TEST(Pinning, PinnedStraightSpringIsTurbineAndHubMerged) {
  const Model pinned = Load(BaseText() + "pinned: [straight_spring]\n");
  std::string merged = BaseText();
  merged = Replace(merged, "turbine:      {inertia: 0.09 kg m^2}", "turbine:      {inertia: 0.102 kg m^2}");
  for (const char* key : {"hub", "straight_spring", "straight_loss", "straight_damping", "straight_fric"}) merged = DropEntry(merged, key);
  merged = Replace(merged, "between: [hub, out_spindle]", "between: [turbine, out_spindle]");
  ExpectSameTtfrf(pinned, Load(merged), 1e-9);
  // the pinned spring's values are not read, its structural loss goes with it, the parallel
  // damper and friction stay (they carry nothing)
  EXPECT_FALSE(pinned.parameters.Find("straight_spring.stiffness"));
  EXPECT_FALSE(pinned.network->FindElement("straight_loss"));
  EXPECT_TRUE(pinned.network->FindElement("straight_fric"));
  EXPECT_EQ(pinned.network->pinned, std::vector<std::string>{"straight_spring"});
}

TEST(Pinning, PinnedCpaIsItsInertiaLumpedIntoTheHost) {
  const Model pinned = Load(BaseText() + "pinned: [cpa]\n");
  // m (R + r)^2 = 4 x 0.3 kg x (80 mm + 20 mm)^2 = 0.012 kg m^2 on the turbine's 0.09
  std::string merged = Replace(BaseText(), "turbine:      {inertia: 0.09 kg m^2}", "turbine:      {inertia: 0.102 kg m^2}");
  merged = DropEntry(merged, "cpa");
  ExpectSameTtfrf(pinned, Load(merged), 1e-9);
  // no pendulum coordinate; the damping acts on nothing and is not a parameter
  EXPECT_EQ(pinned.network->num_coords(), Load(merged).network->num_coords());
  EXPECT_FALSE(pinned.parameters.Find("cpa.damping"));
  EXPECT_TRUE(pinned.parameters.Find("cpa.mass"));
}

TEST(Pinning, PinnedDamperIsPumpTurbineAndHubMerged) {
  const Model pinned = Load(BaseText() + "pinned: [arc_spring, straight_spring]\n");
  std::string merged = BaseText();
  merged = Replace(merged, "pump:         {inertia: 0.22 kg m^2}", "pump:         {inertia: 0.322 kg m^2}");
  for (const char* key : {"turbine", "hub", "arc_spring", "arc_loss", "straight_spring", "straight_loss", "straight_damping",
                          "straight_fric"}) {
    merged = DropEntry(merged, key);
  }
  merged = Replace(merged, "host: turbine", "host: pump");
  merged = Replace(merged, "between: [hub, out_spindle]", "between: [pump, out_spindle]");
  ExpectSameTtfrf(pinned, Load(merged), 1e-9);
}

// A variant in a folder of its own, its base beside it.
class Variants : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ttfit_variants_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "builds");
    Write("base.yaml", BaseText());
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string Error(const std::string& variant) {
    const std::string path = Write("builds/v.yaml", variant);
    try {
      LoadModel(path);
    } catch (const ModelError& e) {
      return e.what();
    }
    return "accepted";
  }
  fs::path dir_;
};

const char* kPinnedCpa =
    "# the pinned-CPA build, with its own damper specification\n"
    "base: ../base.yaml\n"
    "model: pinned_cpa\n"
    "pinned: [cpa]\n"
    "set:\n"
    "  straight_spring.stiffness: 60 Nm/deg   # the build's own straight spring\n";

TEST_F(Variants, AVariantIsItsBaseWithTheSwitches) {
  const Model v = LoadModel(Write("builds/pinned_cpa.yaml", kPinnedCpa));
  Model full = Load(BaseText() + "pinned: [cpa]\n");
  full.parameters.Set("straight_spring.stiffness", ParseQuantity("60 Nm/deg", Quantity::Stiffness));
  ASSERT_EQ(v.parameters.size(), full.parameters.size());
  for (int i = 0; i < v.parameters.size(); ++i) {
    EXPECT_EQ(v.parameters.info(i).path, full.parameters.info(i).path);
    EXPECT_DOUBLE_EQ(v.parameters[i], full.parameters[i]) << v.parameters.info(i).path;
  }
  ExpectSameTtfrf(v, full, 1e-14);
  EXPECT_EQ(v.network->name, "pinned_cpa");
  EXPECT_EQ(v.network->base_written, "../base.yaml");
  EXPECT_EQ(v.parameters.info(v.parameters.Index("straight_spring.stiffness")).user_unit, "Nm/deg");
  EXPECT_EQ(v.parameters.info(v.parameters.Index("arc_spring.stiffness")).location.form, ValueLocation::Form::Inherited);
  // a variant of a variant: pins and values add up
  const Model vv = LoadModel(Write("builds/vv.yaml", "base: pinned_cpa.yaml\npinned: [arc_spring]\nset: {straight_spring.stiffness: 40 Nm/deg}\n"));
  EXPECT_EQ(vv.network->pinned, (std::vector<std::string>{"arc_spring", "cpa"}));
  EXPECT_EQ(vv.parameters.Get("straight_spring.stiffness"), ParseQuantity("40 Nm/deg", Quantity::Stiffness));
  EXPECT_FALSE(vv.parameters.Find("arc_spring.stiffness"));
  // ...but a variant cannot pin what its base sets
  EXPECT_THAT(Error("base: pinned_cpa.yaml\npinned: [straight_spring]\n"), ::testing::HasSubstr("'straight_spring' is pinned in this model"));
}

TEST_F(Variants, ValuesAreWrittenIntoTheVariantNeverIntoTheBase) {
  const std::string path = Write("builds/pinned_cpa.yaml", kPinnedCpa);
  const Model v = LoadModel(path);
  std::vector<double> values = v.parameters.values();
  const int straight = v.parameters.Index("straight_spring.stiffness"), arc = v.parameters.Index("arc_spring.stiffness");
  const int fric = v.parameters.Index("straight_fric.torque");
  values[static_cast<size_t>(straight)] = ParseQuantity("58.5 Nm/deg", Quantity::Stiffness);
  values[static_cast<size_t>(arc)] = ParseQuantity("44.5 Nm/deg", Quantity::Stiffness);
  values[static_cast<size_t>(fric)] = 2.5;
  const std::string base_before = Read((dir_ / "base.yaml").string());
  const std::string out = WriteParameterValues(Read(path), path, values, "Fitted by test");
  EXPECT_THAT(out, ::testing::HasSubstr("  straight_spring.stiffness: 58.5 Nm/deg   # the build's own straight spring\n"));
  EXPECT_THAT(out, ::testing::HasSubstr(fmt::format("  arc_spring.stiffness: {} Nm/deg\n", RoundTripNumber(FromSi(values[static_cast<size_t>(arc)], "Nm/deg", Quantity::Stiffness)))));
  EXPECT_THAT(out, ::testing::HasSubstr("  straight_fric.torque: 2.5 Nm\n"));
  EXPECT_EQ(Read((dir_ / "base.yaml").string()), base_before);
  // stored in another folder: `base:` reaches the same base from there; the values read back
  fs::create_directories(dir_ / "out" / "fit");
  const std::string elsewhere = (dir_ / "out" / "fit" / "fitted_model.yaml").string();
  const std::string moved = WriteParameterValues(Read(path), path, values, "", elsewhere);
  EXPECT_THAT(moved, ::testing::HasSubstr("base: \"../../base.yaml\"\n"));
  std::ofstream(elsewhere, std::ios::binary) << moved;
  const Model back = LoadModel(elsewhere);
  for (int i = 0; i < back.parameters.size(); ++i) {
    EXPECT_NEAR(back.parameters[i], values[static_cast<size_t>(i)], 1e-12 * std::abs(values[static_cast<size_t>(i)]))
        << back.parameters.info(i).path;
  }
  // a variant without `set:` gets one
  const std::string bare = Write("builds/bare.yaml", "base: ../base.yaml\npinned: [straight_spring]");
  Model b = LoadModel(bare);
  std::vector<double> bv = b.parameters.values();
  bv[static_cast<size_t>(b.parameters.Index("cpa.order"))] = 1.95;
  const std::string bout = WriteParameterValues(Read(bare), bare, bv);
  EXPECT_EQ(bout, "base: ../base.yaml\npinned: [straight_spring]\nset:\n  cpa.order: 1.95\n");
}

TEST_F(Variants, FlattenedIsTheWholeModelItStandsFor) {
  // a variant of a variant: the outer pins the straight spring, the inner pins the CPA and sets
  // a value, the outer another
  Write("builds/pinned_cpa.yaml", kPinnedCpa);
  const std::string path = Write("builds/vv.yaml", "base: pinned_cpa.yaml\nmodel: vv\ndescription: \"two \\\"levels\\\"\"\n"
                                                  "pinned: [arc_spring]\nset: {straight_fric.torque: 3 Nm}\n");
  const Model v = LoadModel(path);
  const std::string flat = FlattenModelText(Read(path), path);
  EXPECT_EQ(flat.find("\nbase:"), std::string::npos);
  EXPECT_THAT(flat, ::testing::HasSubstr("\npinned: [\"arc_spring\", \"cpa\"]\n"));
  EXPECT_THAT(flat, ::testing::HasSubstr("\nmodel: \"vv\"\n"));
  const Model f = LoadModelFromString(flat, (dir_ / "elsewhere" / "flat.yaml").string());
  EXPECT_EQ(f.network->description, "two \"levels\"");
  ASSERT_EQ(f.parameters.size(), v.parameters.size());
  for (int i = 0; i < v.parameters.size(); ++i) {
    EXPECT_EQ(f.parameters.info(i).path, v.parameters.info(i).path);
    EXPECT_EQ(f.parameters[i], v.parameters[i]) << v.parameters.info(i).path;
  }
  ExpectSameTtfrf(f, v, 1e-14);
  // a model that is no variant comes back as it was
  EXPECT_EQ(FlattenModelText(BaseText(), "m.yaml"), BaseText());
  // a base whose pinned list spans lines cannot be written out in full
  Write("block_base.yaml", BaseText() + "pinned:\n  - straight_spring\n");
  const std::string b = Write("builds/b.yaml", "base: ../block_base.yaml\npinned: [cpa]\n");
  EXPECT_THROW(FlattenModelText(Read(b), b), std::runtime_error);
}

// CRLF line ends are kept in a new set: map; a path that is not plain (an element name with a
// quote and a colon) is written quoted and reads back; an absolute base stays absolute when the
// variant is stored elsewhere.
TEST_F(Variants, LineEndsOddNamesAndAbsoluteBases) {
  std::string odd = Replace(BaseText(), "  straight_fric:", "  \"fr\\\"ic:x\":");
  Write("odd_base.yaml", odd);
  ASSERT_NO_THROW(LoadModel((dir_ / "odd_base.yaml").string()));
  const std::string path = Write("builds/crlf.yaml", "base: ../odd_base.yaml\r\npinned: [cpa]\r\n");
  const Model v = LoadModel(path);
  std::vector<double> values = v.parameters.values();
  values[static_cast<size_t>(v.parameters.Index("fr\"ic:x.torque"))] = 2.5;
  const std::string out = WriteParameterValues(Read(path), path, values);
  EXPECT_EQ(out, "base: ../odd_base.yaml\r\npinned: [cpa]\r\nset:\r\n  \"fr\\\"ic:x.torque\": 2.5 Nm\r\n");
  const std::string absolute = Write("builds/abs.yaml", "base: " + (dir_ / "base.yaml").string() + "\npinned: [cpa]\n");
  const Model va = LoadModel(absolute);
  const std::string moved = WriteParameterValues(Read(absolute), absolute, va.parameters.values(), "",
                                                 (dir_ / "out" / "f.yaml").string());
  EXPECT_EQ(moved, Read(absolute));
  // flattening: a base with an empty pinned list takes the variant's; a description continued on
  // the next line cannot be replaced on one line
  Write("empty_pins.yaml", BaseText() + "pinned:\n");
  const std::string e = Write("builds/e.yaml", "base: ../empty_pins.yaml\npinned: [cpa]\n");
  EXPECT_THAT(FlattenModelText(Read(e), e), ::testing::HasSubstr("\npinned: [\"cpa\"]\n"));
  Write("long_description.yaml", Replace(BaseText(), "description: damper with CPA, clutch locked, nominal values (Table 3.1)",
                                         "description: damper with CPA,\n  clutch locked"));
  const std::string l = Write("builds/l.yaml", "base: ../long_description.yaml\ndescription: short\n");
  EXPECT_THROW(FlattenModelText(Read(l), l), std::runtime_error);
}

TEST_F(Variants, TableKnotsAreQuotedInSet) {
  Write("table_base.yaml", Replace(BaseText(), "damping: 0.002 Nm s/rad}",
                                   "damping: {table: {speed: [1000 rpm, 2000 rpm], damping: [0.002 Nm s/rad, 0.003 Nm s/rad]}}}"));
  const std::string path = Write("builds/t.yaml", "base: ../table_base.yaml\nset: {\"cpa.damping[1]\": 0.004 Nm s/rad}\n");
  const Model v = LoadModel(path);
  EXPECT_NEAR(v.parameters.Get("cpa.damping[1]"), 0.004, 1e-15);
  std::vector<double> values = v.parameters.values();
  values[static_cast<size_t>(v.parameters.Index("cpa.damping[0]"))] = 0.0025;
  values[static_cast<size_t>(v.parameters.Index("cpa.damping[1]"))] = 0.0035;
  EXPECT_EQ(WriteParameterValues(Read(path), path, values),
            "base: ../table_base.yaml\nset: {\"cpa.damping[1]\": 0.0035 Nm s/rad, \"cpa.damping[0]\": 0.0025 Nm s/rad}\n");
}

TEST_F(Variants, BadInput) {
  using ::testing::HasSubstr;
  EXPECT_THAT(Error("base: ../nowhere.yaml\n"), HasSubstr("v.yaml:1: base: base: no model file '../nowhere.yaml'"));
  EXPECT_THAT(Error("base: v.yaml\n"), HasSubstr("leads back to"));
  EXPECT_THAT(Error("base: ../base.yaml\nnodes: {x: 1 kg m^2}\n"), HasSubstr("v.yaml:2: nodes: unknown key 'nodes'"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: [clutch]\n"), HasSubstr("v.yaml:2: pinned[0]: pinned: 'clutch' is not an element of the base model"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: straight_spring\n"), HasSubstr("pinned must be a list of element names"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: [dyno_control]\n"),
              HasSubstr("a 'pi_speed_controller' element cannot be pinned (pinnable: spring, damper"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: [cpa, cpa]\n"), HasSubstr("'cpa' is pinned twice"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: [out_shaft]\n"), HasSubstr("'out_shaft' is pinned: pinned hardware is a constraint"));
  EXPECT_THAT(Error("base: ../base.yaml\nset: {straight_spring.stifness: 60 Nm/deg}\n"),
              HasSubstr("v.yaml:2: set.straight_spring.stifness: unknown parameter path 'straight_spring.stifness' (known: straight_spring.stiffness)"));
  EXPECT_THAT(Error("base: ../base.yaml\npinned: [straight_spring]\nset: {straight_spring.stiffness: 60 Nm/deg}\n"),
              HasSubstr("'straight_spring' is pinned in this model, its values are not read"));
  EXPECT_THAT(Error("base: ../base.yaml\nset: {straight_spring.stiffness: 60 Nm}\n"), HasSubstr("set.straight_spring.stiffness"));
  EXPECT_THAT(Error("base: ../base.yaml\nset: {straight_spring.stiffness: -60 Nm/deg}\n"), HasSubstr("set.straight_spring.stiffness"));
  EXPECT_THAT(Error("base: ../base.yaml\nset: [1]\n"), HasSubstr("set must be a mapping of parameter paths to values"));
  EXPECT_THAT(Error("base: ../base.yaml\nset:   # the fitted values go here\n"), HasSubstr("v.yaml:2: set: no entries"));
  // errors of the base name the base
  Write("broken.yaml", Replace(BaseText(), "stiffness: 55 Nm/deg", "stiffness: 55 Nm"));
  EXPECT_THAT(Error("base: ../broken.yaml\n"), HasSubstr("broken.yaml:"));
}

}  // namespace
}  // namespace ttfit::models
