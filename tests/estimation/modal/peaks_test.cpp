// Peak finding and tracking of the damper mode across operating points, with the rig's
// 1 Hz controller mode and ~98 Hz shaft mode present at every point (sections 3.4.5, 3.5.3).
#include <gtest/gtest.h>

#include <cmath>

#include "estimation/modal/modal.hpp"
#include "frf_fixtures.hpp"

namespace ttfit::modal {
namespace {

using testing::Sdof;
using testing::Tones;

// Damper mode (fn, zeta) from Table 3.4 per speed, on a rig with a 1 Hz and a 98 Hz mode.
std::vector<double> RigTtfrf(const std::vector<double>& f, double fn, double z, bool damper = true) {
  std::vector<double> m;
  for (double x : f) {
    double v = 0.3 * std::abs(Sdof(x, 1.0, 0.08)) + 0.2 * std::abs(Sdof(x, 98, 0.02)) + 0.05;
    if (damper) v += std::abs(Sdof(x, fn, z));
    m.push_back(v);
  }
  return m;
}

struct Pt { double rpm, fn, z; };
const Pt kTable34[] = {{750, 9.85, 0.032}, {1250, 9.90, 0.039}, {1500, 9.92, 0.049}, {2000, 9.68, 0.091}};

TEST(FindPeaks, FindsControllerDamperAndShaftModes) {
  const auto f = Tones(0.2, 100, 0.1);
  const auto m = RigTtfrf(f, 9.85, 0.032);
  const auto peaks = FindPeaks({f, m});
  ASSERT_EQ(peaks.size(), 3u);
  EXPECT_NEAR(peaks[0].frequency_Hz, 1.0, 0.05);
  EXPECT_NEAR(peaks[1].frequency_Hz, 9.85, 0.05);
  EXPECT_NEAR(peaks[2].frequency_Hz, 98, 0.2);
  ASSERT_TRUE(peaks[1].zeta);
  EXPECT_NEAR(*peaks[1].zeta, 0.032, 0.003);
  EXPECT_GT(peaks[1].prominence_dB, 20);
  EXPECT_EQ(f[peaks[1].tone_index], 9.8);  // a tone next to the spline maximum
  // band and prominence filters
  PeakFindOptions o;
  o.band = FrequencyBand{5, 50};
  EXPECT_EQ(FindPeaks({f, m}, o).size(), 1u);
  o.band.reset();
  o.min_prominence_dB = 100;
  EXPECT_TRUE(FindPeaks({f, m}, o).empty());
}

std::vector<PointPeaks> Campaign(const std::vector<bool>& damper_present) {
  const auto f = Tones(0.2, 100, 0.1);
  std::vector<PointPeaks> pts;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& p = kTable34[i];
    pts.push_back({p.rpm, FindPeaks({f, RigTtfrf(f, p.fn, p.z, damper_present[i])})});
  }
  return pts;
}

TEST(TrackMode, FollowsTheDamperModeNotTheRigModes) {
  const auto pts = Campaign({true, true, true, true});
  const auto track = TrackMode(pts, {0, std::nullopt, FrequencyBand{5, 20}});
  ASSERT_EQ(track.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(track[i]) << i;
    const double fpk = kTable34[i].fn * std::sqrt(1 - 2 * kTable34[i].z * kTable34[i].z);
    EXPECT_NEAR(track[i]->peak.frequency_Hz, fpk, 0.02) << i;
    EXPECT_NEAR(*track[i]->peak.zeta / kTable34[i].z, 1.0, 0.1) << i;
  }
  // seeding from the last point with a target frequency gives the same assignment
  const auto back = TrackMode(pts, {3, 9.7, std::nullopt});
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(back[i]->peak_index, track[i]->peak_index);
  // the controller mode, tracked on its own, stays at 1 Hz
  const auto ctrl = TrackMode(pts, {0, 1.0, std::nullopt});
  for (const auto& t : ctrl) EXPECT_NEAR(t->peak.frequency_Hz, 1.0, 0.05);
}

TEST(TrackMode, ModeDisappearsAndReappears) {
  // no damper peak at 1250 rpm (e.g. open converter past SR 0.8): nothing is matched there
  // (the 1 Hz and 98 Hz modes are outside the 15 % gate), and the mode is found again after
  const auto pts = Campaign({true, false, true, true});
  const auto track = TrackMode(pts, {0, std::nullopt, FrequencyBand{5, 20}});
  EXPECT_TRUE(track[0]);
  EXPECT_FALSE(track[1]);
  ASSERT_TRUE(track[2]);
  EXPECT_NEAR(track[2]->peak.frequency_Hz, 9.92, 0.03);
  ASSERT_TRUE(track[3]);
}

TEST(TrackMode, ZetaSimilarityRejectsANarrowSpuriousPeak) {
  // at the second point two candidates lie in the gate at equal frequency distance: a narrow
  // spike (an imbalance tone, zeta 0.004) and the damper mode (zeta 0.05)
  Peak damper0{10.0, 5, 20, 0, 0.045};
  Peak spike{10.4, 2, 6, 0, 0.004};
  Peak damper1{9.6, 4, 18, 0, 0.05};
  std::vector<PointPeaks> pts{{1000, {damper0}}, {1500, {spike, damper1}}};
  const auto t = TrackMode(pts, {0, 10.0, std::nullopt});
  ASSERT_TRUE(t[1]);
  EXPECT_EQ(t[1]->peak_index, 1u);
  // without the zeta term the spike (0.8 % nearer in log frequency) would have won
  TrackOptions o;
  o.zeta_weight = 0;
  EXPECT_EQ(TrackMode(pts, {0, 10.0, std::nullopt}, o)[1]->peak_index, 0u);
}

TEST(TrackMode, BadInput) {
  std::vector<PointPeaks> pts{{1500, {Peak{10, 1, 10, 0, 0.05}}}, {1000, {}}};
  auto msg = [&](const ModeTarget& t) {
    try {
      TrackMode(pts, t);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(msg({0, 10.0, std::nullopt}),
            "TrackMode: point 1 speed_rpm = 1000 is below point 0 speed_rpm = 1500 (sort points by speed)");
  pts[1].speed_rpm = 2000;
  EXPECT_EQ(msg({0, std::nullopt, std::nullopt}), "TrackMode: the target needs a frequency_Hz or a band");
  EXPECT_EQ(msg({5, 10.0, std::nullopt}), "TrackMode: target point_index 5 is beyond the 2 points");
  EXPECT_EQ(msg({0, std::nullopt, FrequencyBand{20, 30}}),
            "TrackMode: no peak in band [20, 30] Hz at point 0 (speed 1500 rpm)");
  EXPECT_EQ(msg({0, 30.0, std::nullopt}),
            "TrackMode: no peak within 15 % of 30 Hz at point 0 (speed 1500 rpm)");
  EXPECT_EQ(msg({0, std::nullopt, FrequencyBand{12, 8}}),
            "TrackMode: empty band [12, 8] Hz (lo must be below hi)");
}

}  // namespace
}  // namespace ttfit::modal
