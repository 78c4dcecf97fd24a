// The effect catalog on every shipped campaign's baseline: every candidate's patched model loads,
// declares parameters that exist in it, keeps every other value of the file, and with its CALIB
// edits passes every rule of the fit (calibration::CheckFit) before anything is solved; and the
// places each effect attaches to are the ones its rule names.
#include "common/yaml_patch.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

namespace ttfit::diagnosis {
namespace {

const std::string kCampaigns = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/";

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The campaign's CALIB as a stage, without fitting: config and model as written.
struct Unfitted {
  calibration::CalibConfig config;
  std::string model_text;
  models::Model model;
  std::vector<double> speeds;
};

Unfitted Load(const std::string& campaign) {
  Unfitted u;
  u.config = calibration::LoadCalibConfig(kCampaigns + campaign + "/calibrate.yaml");
  u.model_text = Read(u.config.model_path);
  u.model = models::LoadModelFromString(u.model_text, u.config.model_path);
  // the speeds of the points the CALIB selects, as diagnosis takes them from its stage
  const calibration::Problem problem(u.config, u.model, data::ReadDataset(u.config.dataset_path));
  std::set<double> s;
  for (const auto& p : problem.points()) s.insert(p.speed_rpm);
  u.speeds.assign(s.begin(), s.end());
  return u;
}

std::vector<Candidate> Candidates(const Unfitted& u) {
  const EffectContext ctx{u.model, u.model_text, u.config, u.speeds};
  std::vector<Candidate> all;
  for (const auto& e : EffectCatalog()) {
    for (auto& c : e->Enumerate(ctx)) all.push_back(std::move(c));
  }
  return all;
}

class EveryCampaign : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryCampaign, EveryCandidateLoadsKeepsTheFileAndPassesTheFitsRules) {
  const Unfitted u = Load(GetParam());
  const data::Dataset ds = data::ReadDataset(u.config.dataset_path);
  const auto candidates = Candidates(u);
  ASSERT_FALSE(candidates.empty());
  for (const auto& c : candidates) {
    SCOPED_TRACE(c.effect + " on " + c.target);
    EXPECT_FALSE(c.physics.empty());
    EXPECT_FALSE(c.change.empty());
    ASSERT_FALSE(c.parameters.empty());
    const models::Model m = models::LoadModelFromString(c.model_text, u.config.model_path);
    for (const auto& p : c.parameters) {
      EXPECT_TRUE(p.table ? !m.parameters.TableKnots(p.path).empty() : m.parameters.Find(p.path).has_value()) << p.path;
    }
    // every parameter of the baseline keeps its value, unless the effect re-knots or frees it
    for (int i = 0; i < u.model.parameters.size(); ++i) {
      const std::string& path = u.model.parameters.info(i).path;
      const bool touched = std::any_of(c.parameters.begin(), c.parameters.end(), [&](const EffectParameter& p) {
        return path == p.path || path.rfind(p.path + "[", 0) == 0;
      }) || std::find(c.rewritten.begin(), c.rewritten.end(), path) != c.rewritten.end();
      if (touched) continue;
      const auto j = m.parameters.Find(path);
      ASSERT_TRUE(j.has_value()) << path;
      EXPECT_EQ(m.parameters[*j], u.model.parameters[i]) << path;
    }
    // the CALIB with the effect's parameters: every rule of the fit holds
    calibration::CalibConfig cfg = u.config;
    cfg.polish.enabled = false;
    cfg.model_text = c.model_text;
    if (c.replaces_parameter) cfg.parameters.erase(cfg.parameters.begin() + *c.replaces_parameter);
    for (const auto& p : c.parameters) {
      if (p.table && c.replaces_table && cfg.tables[static_cast<size_t>(*c.replaces_table)].prefix == p.path) {
        cfg.tables[static_cast<size_t>(*c.replaces_table)].fixed_knots.clear();
      } else if (p.table) {
        calibration::TableConfig t;
        t.prefix = p.path, t.lower = p.lower, t.upper = p.upper, t.where = "test";
        cfg.tables.push_back(t);
      } else {
        calibration::ParameterConfig pc;
        pc.path = p.path, pc.lower = p.lower, pc.upper = p.upper, pc.scale = p.scale, pc.where = "test";
        cfg.parameters.push_back(pc);
      }
    }
    EXPECT_NO_THROW((void)calibration::CheckFit(cfg, m, ds));
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, EveryCampaign,
                         ::testing::Values("one_stage_td_locked", "two_stage_td_locked", "damper_cpa_locked",
                                           "one_stage_cd_locked", "dyno_2dof", "ptva_sun", "ptva_ring", "open_tc_a",
                                           "open_tc_b", "open_tc_c", "open_tc_d"));

// Where the one-stage TD baseline's effects attach: every node (inertia), every joined pair
// without a damper, plus pairs across two springs of similar stiffness (viscous damping), every
// pair without friction (Coulomb), its one friction element (re-knotted to the four test
// speeds), its damper spring (stiffness over speed); no controller (it has one) and no CPA effect.
TEST(EffectCatalog, AttachesWhereItsRulesSayOnTheOneStageBaseline) {
  const Unfitted u = Load("one_stage_td_locked");
  std::map<std::string, std::set<std::string>> at;
  for (const auto& c : Candidates(u)) at[c.effect].insert(c.target);
  EXPECT_EQ(at["added_inertia"],
            (std::set<std::string>{"actuator", "in_spindle", "pump_turbine", "hub", "out_spindle", "dyno"}));
  // in_shaft 40000 and damper 974 Nm/rad differ 41-fold: no pair across both
  EXPECT_EQ(at["viscous_damping"],
            (std::set<std::string>{"actuator-in_spindle", "in_spindle-pump_turbine", "pump_turbine-hub", "hub-out_spindle",
                                   "out_spindle-dyno", "actuator-pump_turbine", "hub-dyno"}));
  EXPECT_EQ(at["coulomb_friction"], (std::set<std::string>{"actuator-in_spindle", "in_spindle-pump_turbine",
                                                           "hub-out_spindle", "out_spindle-dyno"}));
  EXPECT_EQ(at["speed_friction"], (std::set<std::string>{"damper_fric"}));
  EXPECT_EQ(at["speed_stiffness"], (std::set<std::string>{"damper"}));  // the rig shafts are bare springs
  // the bare rig springs no torque meter reads (not the damper's, which has its friction and loss
  // beside it; not in_shaft and out_shaft, whose torques are T_in and T_out)
  EXPECT_EQ(at["rig_dof"], (std::set<std::string>{"in_ujoint", "out_ujoint"}));
  EXPECT_EQ(at.count("speed_controller"), 0u);
  EXPECT_EQ(at.count("cpa_damping"), 0u);
  // a split keeps the shaft statically (2k in series with 2k) and starts the new mode at the top of
  // the CALIB's band (16 Hz), or, where that needs more than half the heavier neighbour's inertia
  // (these stiff u-joints: 4.75 kg m^2 for in_ujoint), with a light part (a hundredth of the lighter
  // neighbour) and the mode above the band
  for (const auto& c : Candidates(u)) {
    if (c.effect != "rig_dof") continue;
    const models::Model m = models::LoadModelFromString(c.model_text, u.config.model_path);
    const double k = u.model.parameters.Get(c.target + ".stiffness");
    const double k1 = m.parameters.Get(c.target + ".stiffness"), k2 = m.parameters.Get(c.parameters[1].path);
    EXPECT_NEAR(1 / (1 / k1 + 1 / k2), k, 1e-9 * k) << c.target;
    const double j = m.parameters.Get(c.parameters[0].path);
    const double w = 2 * 3.14159265358979323846 * 16, j_top = 4 * k / (w * w);
    double j_side = 1e300, j_max = 0;
    for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{
             {"in_ujoint", "actuator"}, {"in_ujoint", "in_spindle"}, {"out_ujoint", "out_spindle"}, {"out_ujoint", "dyno"}}) {
      if (a != c.target) continue;
      j_side = std::min(j_side, u.model.parameters.Get(b + ".inertia"));
      j_max = std::max(j_max, u.model.parameters.Get(b + ".inertia"));
    }
    if (j_top <= 0.5 * j_max && j_top >= 2e-3 * j_side) {
      EXPECT_NEAR(std::sqrt((k1 + k2) / j) / w, 1, 1e-9) << c.target;
    } else if (j_top > 0.5 * j_max) {
      EXPECT_NEAR(j, 0.01 * j_side, 1e-12 * j_side) << c.target;
      EXPECT_GT(std::sqrt((k1 + k2) / j), w) << c.target;
    }
    EXPECT_EQ(c.rewritten, std::vector<std::string>{c.target + ".stiffness"});
  }
  // the re-knotted table starts from the baseline's law at the test speeds and replaces the
  // CALIB's table (whose 3000 rpm knot was held)
  for (const auto& c : Candidates(u)) {
    if (c.effect != "speed_friction") continue;
    ASSERT_TRUE(c.replaces_table.has_value());
    const models::Model m = models::LoadModelFromString(c.model_text, "m");
    const auto knots = m.parameters.TableKnots("damper_fric.torque");
    ASSERT_EQ(knots.size(), 4u);
    const double expected[] = {2.0, 2.25, 2.5, 3.0};  // Table 3.2 (2, 2, 3, 7 Nm at 0..3000 rpm) at 750..2000 rpm
    for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(m.parameters[knots[k]], expected[k], 1e-12);
  }
}

// A place an effect cannot patch (a tag where the value it rewrites is) is left out and said
// in the round's `skipped`; the effect's other places and the other effects there stay.
TEST(EffectCatalog, APlaceThatCannotBePatchedIsSaidAndTheOthersStay) {
  Unfitted u = Load("one_stage_td_locked");
  const std::string plain = "in_ujoint:    {type: spring,";
  const auto at = u.model_text.find(plain);
  ASSERT_NE(at, std::string::npos);
  u.model_text.replace(at, plain.size(), "in_ujoint:    {type: !!str spring,");
  u.model = models::LoadModelFromString(u.model_text, u.config.model_path);
  std::vector<std::string> skipped;
  const EffectContext ctx{u.model, u.model_text, u.config, u.speeds, &skipped};
  std::map<std::string, std::set<std::string>> targets;
  for (const auto& e : EffectCatalog()) {
    for (const auto& c : e->Enumerate(ctx)) targets[c.effect].insert(c.target);
  }
  EXPECT_EQ(targets["lash"], std::set<std::string>{"out_ujoint"});
  EXPECT_EQ(targets["rig_dof"], (std::set<std::string>{"in_ujoint", "out_ujoint"}));  // it leaves `type` as it is
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_EQ(skipped[0].rfind("lash on in_ujoint: not patched: ", 0), 0u) << skipped[0];
  EXPECT_NE(skipped[0].find("an anchor, alias or tag cannot be edited"), std::string::npos) << skipped[0];
}

// Sticking coils on the one-stage CD baseline: only on the damper's spring (its friction, damper
// and loss beside it; not the bare rig shafts). The split keeps the spring statically (2k in
// series with 2k), the coils' node lies where the rule puts it (a hundredth of the heavier
// neighbour, the cover and pump, unless that would bring their local mode on 2k + 2k below three
// times the top of the CALIB's band), the new part takes the spring's structural loss, its
// friction is a monotone table over the test speeds starting at k x 0.5 deg, and the CALIB's
// fitted stiffness is replaced by the free part's wider range.
TEST(EffectCatalog, StickingCoilsSplitTheDamperSpringOnly) {
  const Unfitted u = Load("one_stage_cd_locked");
  std::vector<Candidate> found;
  for (auto& c : Candidates(u)) {
    if (c.effect == "sticking_coils") found.push_back(std::move(c));
  }
  ASSERT_EQ(found.size(), 1u);
  const Candidate& c = found[0];
  EXPECT_EQ(c.target, "damper");
  const models::Model m = models::LoadModelFromString(c.model_text, u.config.model_path);
  const double k = u.model.parameters.Get("damper.stiffness");
  const double k1 = m.parameters.Get("damper.stiffness"), k2 = m.parameters.Get("damper_stuck.stiffness");
  EXPECT_NEAR(1 / (1 / k1 + 1 / k2), k, 1e-12 * k);
  const double j = m.parameters.Get("damper_coils.inertia");
  const double j_heavy = std::max(u.model.parameters.Get("cover_pump.inertia"), u.model.parameters.Get("turbine_hub.inertia"));
  const double w3 = 2 * 3.14159265358979323846 * 3 * 12;  // three times the CALIB's 12 Hz
  EXPECT_NEAR(j, std::min(0.01 * j_heavy, (k1 + k2) / (w3 * w3)), 1e-12 * j);
  EXPECT_GE(std::sqrt((k1 + k2) / j), w3 * (1 - 1e-12));
  EXPECT_DOUBLE_EQ(m.parameters.Get("damper_stuck_loss.loss_factor"), u.model.parameters.Get("damper_loss.loss_factor"));
  EXPECT_DOUBLE_EQ(m.parameters.Get("damper_stuck_loss.reference"), u.model.parameters.Get("damper_loss.reference"));
  const auto knots = m.parameters.TableKnots("damper_stick.torque");
  ASSERT_EQ(knots.size(), u.speeds.size());
  for (size_t i = 0; i < knots.size(); ++i) {
    EXPECT_NEAR(*m.parameters.info(knots[i]).table_x / models::kRpmToRadPerS, u.speeds[i], 1e-9);
    EXPECT_NEAR(m.parameters[knots[i]], k * 0.5 * 3.14159265358979323846 / 180, 1e-12 * k);
  }
  EXPECT_DOUBLE_EQ(m.parameters.Get("damper_stick.slip_speed"), u.model.parameters.Get("damper_fric.slip_speed"));
  ASSERT_EQ(c.parameters.size(), 3u);
  EXPECT_EQ(c.parameters[0].path, "damper.stiffness");
  ASSERT_TRUE(c.replaces_parameter.has_value());
  EXPECT_EQ(u.config.parameters[static_cast<size_t>(*c.replaces_parameter)].path, "damper.stiffness");
  EXPECT_TRUE(c.parameters[2].table && c.parameters[2].monotone);
  // the ranges, in the spring's unit: free part k .. 50 k, segment 0.5 k .. 4 k, knots 0 .. k x 60 deg
  const double deg = 3.14159265358979323846 / 180;
  const auto si = [&](const std::string& text, models::Quantity q) { return models::ParseQuantity(text, q); };
  EXPECT_NEAR(si(c.parameters[0].lower, models::Quantity::Stiffness), k, 1e-9 * k);
  EXPECT_NEAR(si(c.parameters[0].upper, models::Quantity::Stiffness), 50 * k, 1e-9 * k);
  EXPECT_EQ(c.parameters[1].path, "damper_stuck.stiffness");
  EXPECT_NEAR(si(c.parameters[1].lower, models::Quantity::Stiffness), 0.5 * k, 1e-9 * k);
  EXPECT_NEAR(si(c.parameters[1].upper, models::Quantity::Stiffness), 4 * k, 1e-9 * k);
  EXPECT_EQ(si(c.parameters[2].lower, models::Quantity::Torque), 0.0);
  EXPECT_NEAR(si(c.parameters[2].upper, models::Quantity::Torque), 60 * deg * k, 1e-9 * k);
  // a second split (of the free part) keeps the coils' scale: the heavier neighbour is the same
  const EffectContext ctx2{m, c.model_text, u.config, u.speeds};
  int second = 0;
  for (const auto& e : EffectCatalog()) {
    if (e->name() != "sticking_coils") continue;
    for (const auto& c2 : e->Enumerate(ctx2)) {
      if (c2.target != "damper") continue;
      const models::Model m2 = models::LoadModelFromString(c2.model_text, u.config.model_path);
      EXPECT_NEAR(m2.parameters.Get("damper_coils_2.inertia"), std::min(0.01 * j_heavy, 4 * k1 / (w3 * w3)), 1e-12);
      ++second;
    }
  }
  EXPECT_EQ(second, 1);
}

// New names avoid the elements the loader leaves out: the pinned springs of the amplitude
// campaign's build D, and the loss across one, still hold their names in the file.
TEST(EffectCatalog, NewNamesAvoidPinnedElements) {
  const Unfitted u = Load("cpa_amplitude");
  const EffectContext ctx{u.model, u.model_text, u.config, u.speeds};
  ASSERT_FALSE(u.model.network->FindElement("arc_spring"));  // pinned: not an element of the network
  EXPECT_EQ(ctx.NewElementName("arc_spring"), "arc_spring_2");
  EXPECT_EQ(ctx.NewElementName("straight_spring"), "straight_spring_2");
  EXPECT_EQ(ctx.NewElementName("arc_loss"), "arc_loss_2");  // across a pinned spring: left out as well
  EXPECT_EQ(ctx.NewElementName("pump"), "pump_2");          // a node
  EXPECT_EQ(ctx.NewElementName("arc_spring_coils"), "arc_spring_coils");
}

// Without a controller the speed controller attaches to the heaviest node; damping across the
// two stages of the two-stage damper (85 and 28 Nm/deg) is offered.
TEST(EffectCatalog, ControllerOnTheHeaviestNodeAndDampingAcrossTwoStages) {
  Unfitted u = Load("one_stage_td_locked");
  u.model_text = yaml_patch::RemoveMapEntry(u.model_text, "baseline.yaml", {"elements"}, "dyno_control");
  u.model = models::LoadModelFromString(u.model_text, "baseline.yaml");
  bool controller = false;
  for (const auto& c : Candidates(u)) {
    if (c.effect == "speed_controller") controller = c.target == "dyno";
  }
  EXPECT_TRUE(controller);
  const Unfitted two = Load("two_stage_td_locked");
  bool across = false;
  for (const auto& c : Candidates(two)) across = across || (c.effect == "viscous_damping" && c.target == "pump_turbine-hub");
  EXPECT_TRUE(across);
}

// The flow inertia attaches to both members of the open converter and nowhere in a model
// without one; a member that carries one already (the truth of open_tc_a) is not offered again.
TEST(EffectCatalog, FlowInertiaOnTheConvertersMembersOnly) {
  Unfitted u = Load("open_tc_a");
  std::map<std::string, std::set<std::string>> at;
  for (const auto& c : Candidates(u)) at[c.effect].insert(c.target);
  EXPECT_EQ(at["flow_inertia"], (std::set<std::string>{"pump", "turbine"}));
  for (const auto& c : Candidates(u)) {
    if (c.effect != "flow_inertia" || c.target != "turbine") continue;
    const models::Model m = models::LoadModelFromString(c.model_text, "m");
    EXPECT_NEAR(m.parameters.Get("flow_turbine.inertia"), 0.1 * u.model.parameters.Get("turbine.inertia"), 1e-12);
    EXPECT_EQ(m.parameters.Get("flow_turbine.vanishing_speed_ratio"), 1.0);
  }
  for (const char* locked : {"one_stage_td_locked", "damper_cpa_locked"}) {
    for (const auto& c : Candidates(Load(locked))) EXPECT_NE(c.effect, "flow_inertia") << locked;
  }
  u.model_text = Read(kCampaigns + "open_tc_a/truth.yaml");
  u.model = models::LoadModelFromString(u.model_text, "truth.yaml");
  std::set<std::string> targets;
  for (const auto& c : Candidates(u)) {
    if (c.effect == "flow_inertia") targets.insert(c.target);
  }
  EXPECT_EQ(targets, (std::set<std::string>{"pump"}));
}

// The converter-curve effect frees the K and TR knots the CALIB does not fit, each within
// 0.7-1.4 x its value: on open_tc_a all six K knots and all four TR knots, on open_tc_d (whose
// CALIB fits the K knots at SR 0.85 and 0.93) the other four K knots; locked models have none.
TEST(EffectCatalog, ConverterCurvesFreeTheKnotsTheCalibHolds) {
  auto knots = [](const std::string& campaign) {
    std::map<std::string, std::vector<std::string>> at;
    const Unfitted u = Load(campaign);
    for (const auto& c : Candidates(u)) {
      if (c.effect != "converter_curves") continue;
      EXPECT_EQ(c.model_text, u.model_text) << c.target;  // nothing added, knots freed
      for (const auto& p : c.parameters) {
        at[c.target].push_back(p.path);
        const double v = u.model.parameters.Get(p.path);
        EXPECT_EQ(p.baseline_si, v) << p.path;
        EXPECT_EQ(p.lower, QuantityText(0.7 * v, p.unit, p.quantity)) << p.path;
        EXPECT_EQ(p.upper, QuantityText(1.4 * v, p.unit, p.quantity)) << p.path;
      }
    }
    return at;
  };
  const auto a = knots("open_tc_a");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.at("converter.capacity_factor").size(), 6u);
  EXPECT_EQ(a.at("converter.torque_ratio").size(), 4u);
  const auto d = knots("open_tc_d");
  EXPECT_EQ(d.at("converter.capacity_factor"),
            (std::vector<std::string>{"converter.capacity_factor[0]", "converter.capacity_factor[1]",
                                      "converter.capacity_factor[2]", "converter.capacity_factor[5]"}));
  EXPECT_TRUE(knots("one_stage_td_locked").empty());
}

}  // namespace
}  // namespace ttfit::diagnosis
