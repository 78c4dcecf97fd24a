// gear and planetary with a support node: the housing of an elastically mounted gearbox.
//
//     T_in -> [A] =gear r= [B] --k_b-- ground          theta_a - theta_h = r (theta_b - theta_h)
//                   |
//                  [H] --k_h-- ground                  (the housing takes -(tau_a + tau_b))
//
// In the independent coordinates (theta_b, theta_h), theta_a = r theta_b + (1 - r) theta_h:
//   M = [[J_a r^2 + J_b, J_a r (1 - r)], [J_a r (1 - r), J_a (1 - r)^2 + J_h]],  K = diag(k_b, k_h),
// and the two modes are the roots of det(K - w^2 M) = 0:
//   det(M) w^4 - (k_b M_22 + k_h M_11) w^2 + k_b k_h = 0.
// Statically a torque T on A puts r T into k_b and (1 - r) T into the housing mount.
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

constexpr double kJa = 0.02, kJb = 0.3, kJh = 0.5, kR = 3.0, kKb = 5000, kKh = 2000;

std::string GearModel(const std::string& support, const std::string& output = "T_out") {
  return fmt::format(R"(model: mounted_gear
nodes:
  A: {{inertia: {} kg m^2}}
  B: {{inertia: {} kg m^2}}
  H: {{inertia: {} kg m^2}}
elements:
  g: {{type: gear, between: [A, B], ratio: {}{}}}
  mount: {{type: spring, between: [H, ground], stiffness: {} Nm/rad}}
  out: {{type: spring, between: [B, ground], stiffness: {} Nm/rad}}
excitation: {{node: A}}
sensors:
  T_mount: {{torque_of: mount}}
  T_out: {{torque_of: out}}
ttfrf: {{output: {}}}
)",
                     kJa, kJb, kJh, kR, support.empty() ? "" : ", support: " + support, kKh, kKb, output);
}

// The TTFRF (the model's output over the excitation torque) at tones f.
Ttfrf Response(const std::string& text, const std::vector<double>& f) {
  const Model m = LoadModelFromString(text, "gear.yaml");
  return ComputeTtfrf(Assembly(*m.network, m.parameters.values(), {}), f);
}

TEST(GearSupport, ModesOfAnElasticallyMountedGearAreTheClosedForm) {
  const Model m = LoadModelFromString(GearModel("H"), "mounted_gear.yaml");
  const double m11 = kJa * kR * kR + kJb, m12 = kJa * kR * (1 - kR), m22 = kJa * (1 - kR) * (1 - kR) + kJh;
  const double a2 = m11 * m22 - m12 * m12, a1 = kKb * m22 + kKh * m11, a0 = kKb * kKh;
  const double d = std::sqrt(a1 * a1 - 4 * a2 * a0);
  const double f1 = std::sqrt((a1 - d) / (2 * a2)) / (2 * M_PI), f2 = std::sqrt((a1 + d) / (2 * a2)) / (2 * M_PI);
  const Assembly a(*m.network, m.parameters.values(), {});
  std::vector<double> fn;
  for (const Mode& mode : ComputeModes(ComputeStateSpace(a))) {
    if (mode.kind == "oscillatory") fn.push_back(mode.fn_Hz);
  }
  std::sort(fn.begin(), fn.end());
  ASSERT_EQ(fn.size(), 2u);
  EXPECT_NEAR(fn[0] / f1, 1.0, 1e-9);  // 9.23 Hz
  EXPECT_NEAR(fn[1] / f2, 1.0, 1e-9);  // 16.9 Hz
  // with the support on ground (the plain gear) the housing node is on its mount alone: the gear's
  // mode sqrt(k_b / M_11) and the housing's own sqrt(k_h / J_h)
  const Model held = LoadModelFromString(GearModel("ground"), "held_gear.yaml");
  std::vector<double> fh;
  for (const Mode& mode : ComputeModes(ComputeStateSpace(Assembly(*held.network, held.parameters.values(), {})))) {
    if (mode.kind == "oscillatory") fh.push_back(mode.fn_Hz);
  }
  std::sort(fh.begin(), fh.end());
  ASSERT_EQ(fh.size(), 2u);
  EXPECT_NEAR(fh[0] / (std::sqrt(kKh / kJh) / (2 * M_PI)), 1.0, 1e-9);  // 10.1 Hz
  EXPECT_NEAR(fh[1] / (std::sqrt(kKb / m11) / (2 * M_PI)), 1.0, 1e-9);  // 16.2 Hz
}

TEST(GearSupport, TheHousingTakesTheReactionTorque) {
  const std::vector<double> f = {1e-3};  // quasi-static: (f / f1)^2 ~ 1e-8
  const auto out = Response(GearModel("H"), f), mount = Response(GearModel("H", "T_mount"), f);
  // both springs read node - ground: T_out = r T, T_mount = (1 - r) T
  EXPECT_NEAR(out.value[0].real(), kR, 1e-6);
  EXPECT_NEAR(mount.value[0].real(), 1 - kR, 1e-6);
  EXPECT_NEAR(std::abs(out.value[0].imag()) + std::abs(mount.value[0].imag()), 0, 1e-6);
  // without a support the plain gear: the same TTFRF as support: ground
  const std::vector<double> tones = {2, 5, 9, 14, 30};
  const auto hp = Response(GearModel(""), tones), hg = Response(GearModel("ground"), tones);
  for (size_t i = 0; i < tones.size(); ++i) EXPECT_EQ(hp.value[i], hg.value[i]) << tones[i];
}

TEST(GearSupport, APlanetarysHeldMemberIsHeldByItsSupport) {
  const auto text = [](const std::string& ring, const std::string& support, const std::string& output) {
    return fmt::format(R"(model: mounted_planetary
nodes:
  S: {{inertia: 0.01 kg m^2}}
  C: {{inertia: 0.2 kg m^2}}
  H: {{inertia: 0.4 kg m^2}}
elements:
  set: {{type: planetary, sun: S, ring: {}, carrier: C, sun_teeth: 39, ring_teeth: 81{}}}
  mount: {{type: spring, between: [H, ground], stiffness: 3000 Nm/rad}}
  out: {{type: spring, between: [C, ground], stiffness: 8000 Nm/rad}}
excitation: {{node: S}}
sensors:
  T_mount: {{torque_of: mount}}
  T_out: {{torque_of: out}}
ttfrf: {{output: {}}}
)",
                       ring, support.empty() ? "" : ", support: " + support, output);
  };
  const std::vector<double> tones = {1e-3, 3, 8, 15, 40};
  for (const char* sensor : {"T_out", "T_mount"}) {
    const auto a = Response(text("ground", "H", sensor), tones), b = Response(text("H", "", sensor), tones);
    for (size_t i = 0; i < tones.size(); ++i) EXPECT_EQ(a.value[i], b.value[i]) << sensor << " " << tones[i];
  }
  // statically the carrier takes (S + R) / S of the sun's torque, the ring -R / S (eqs. 2.2-2.3)
  EXPECT_NEAR(Response(text("ground", "H", "T_out"), {1e-3}).value[0].real(), 120.0 / 39, 1e-6);
  EXPECT_NEAR(Response(text("ground", "H", "T_mount"), {1e-3}).value[0].real(), -81.0 / 39, 1e-6);
}

TEST(GearSupport, ASupportOnTheGearsOwnNodesIsRefused) {
  const auto message = [](const std::string& text) {
    try {
      LoadModelFromString(text, "bad.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message(GearModel("A")), ::testing::HasSubstr("support 'A' is one of the gear's own nodes"));
  EXPECT_THAT(message(GearModel("nowhere")), ::testing::HasSubstr("nowhere"));
  const std::string p = R"(model: p
nodes:
  S: {inertia: 0.01 kg m^2}
  C: {inertia: 0.2 kg m^2}
  H: {inertia: 0.4 kg m^2}
  R: {inertia: 0.1 kg m^2}
elements:
  set: {type: planetary, sun: S, ring: RING, carrier: C, sun_teeth: 39, ring_teeth: 81, support: H}
  out: {type: spring, between: [C, ground], stiffness: 8000 Nm/rad}
excitation: {node: S}
sensors:
  T: {torque_of: out}
)";
  const auto with_ring = [&](const std::string& ring) {
    std::string t = p;
    t.replace(t.find("RING"), 4, ring);
    return t;
  };
  std::string twice = with_ring("ground");
  twice.replace(twice.find("carrier: C"), 10, "carrier: H");
  EXPECT_THAT(message(twice), ::testing::HasSubstr("support 'H' is also a member's node"));
  EXPECT_THAT(message(with_ring("R")), ::testing::HasSubstr("no member is"));
  EXPECT_THAT(message(with_ring("R")), ::testing::HasSubstr("bad.yaml"));
}

}  // namespace
}  // namespace ttfit::models
