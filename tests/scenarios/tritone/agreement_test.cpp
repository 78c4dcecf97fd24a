// The tri-tone campaign (configs/campaigns/tritone_td_locked): the linear TTFRF with the
// plan's records (multiple-input describing function with harmonic balance) against the CVODE
// virtual test of the same plan, at the truth; the single-tone form against it for comparison.
// The reference figure is the single-tone form on a stepped-sine plan of the same truth (one
// tone per record), where the describing function is the established model: the multi-tone
// form must agree with the tri-tone virtual test about as well (worst tone within 1.5 x the
// stepped-sine worst + 0.5 %, rms no worse) across 2-40 Hz, and within 1.5 % in the rig-mode
// band 60-100 Hz at every speed; the single-tone form on the tri-tone test is off by far more.
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

namespace ttfit {
namespace {

const std::string kCampaign = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/tritone_td_locked/";

struct Agreement {
  double worst_pct = 0, rms_pct = 0;
  double worst_f = 0;
};

// |H_linear / H_virtual - 1| over the tones in [lo, hi] Hz.
Agreement Compare(const models::Ttfrf& lin, const data::MeasuredPoint& vt, double lo, double hi) {
  Agreement a;
  double ss = 0;
  int n = 0;
  for (size_t i = 0; i < vt.frequency_Hz.size(); ++i) {
    const double f = vt.frequency_Hz[i];
    if (f < lo || f > hi) continue;
    size_t j = 0;
    while (j < lin.frequency_Hz.size() && std::abs(lin.frequency_Hz[j] - f) > 1e-6) ++j;
    EXPECT_LT(j, lin.frequency_Hz.size()) << f;
    if (j >= lin.frequency_Hz.size()) continue;
    const double e = 100.0 * std::abs(lin.magnitude[j] / vt.ttfrf[i] - 1.0);
    if (e > a.worst_pct) a.worst_pct = e, a.worst_f = f;
    ss += e * e;
    ++n;
  }
  a.rms_pct = n ? std::sqrt(ss / n) : 0;
  return a;
}

TEST(Tritone, MultiToneDescribingFunctionMatchesTheVirtualTest) {
  const models::Model model = models::LoadModel(kCampaign + "truth.yaml");
  const signal::TestPlan plan = signal::LoadTestPlan(kCampaign + "plan.yaml");
  signal::TestPlan stepped = plan;  // the same truth and tones, one tone per record
  stepped.tones_per_record = 1;
  stepped.records = signal::GroupTones(plan.frequencies_Hz, std::vector<double>(plan.frequencies_Hz.size(), 0.0), 1,
                                       signal::ToneGrouping::Spaced);
  estimation::VirtualTestOptions o;
  for (size_t p = 0; p < plan.points.size(); ++p) {
    const auto& pt = plan.points[p];
    const models::OperatingPoint op{pt.speed_rpm * std::numbers::pi / 30.0, pt.mean_torque_Nm, pt.amplitude_Nm};
    const models::Assembly a(*model.network, model.parameters.values(), op);
    const data::MeasuredPoint vt3 = estimation::SimulateDatasetPoint(model, model.parameters.values(), plan, p, o);
    const data::MeasuredPoint vt1 = estimation::SimulateDatasetPoint(model, model.parameters.values(), stepped, p, o);
    const auto recs = estimation::PlanToneRecords(plan, p);
    const models::Ttfrf multi = models::ComputeTtfrf(a, plan.frequencies_Hz, recs);
    const models::Ttfrf single = models::ComputeTtfrf(a, plan.frequencies_Hz);
    for (auto [lo, hi, what] : {std::tuple{2.0, 40.0, "2-40 Hz"}, std::tuple{60.0, 100.0, "60-100 Hz"}}) {
      const Agreement m = Compare(multi, vt3, lo, hi), s = Compare(single, vt3, lo, hi), ref = Compare(single, vt1, lo, hi);
      std::printf("%-8s %-9s tri-tone: multi-tone DF worst %5.2f %% (at %g Hz) rms %5.2f %% | single-tone DF worst %5.2f %% (at %g Hz) | stepped sine, single-tone DF worst %5.2f %% rms %5.2f %%\n",
                  pt.label.c_str(), what, m.worst_pct, m.worst_f, m.rms_pct, s.worst_pct, s.worst_f, ref.worst_pct, ref.rms_pct);
      if (lo < 50) {
        EXPECT_LE(m.worst_pct, 1.5 * ref.worst_pct + 0.5) << pt.label << " " << what;
        EXPECT_LE(m.rms_pct, ref.rms_pct + 0.05) << pt.label << " " << what;
      } else {
        EXPECT_LE(m.worst_pct, 1.5) << pt.label << " " << what;
      }
      EXPECT_GT(s.worst_pct, 10.0 * m.worst_pct) << pt.label << " " << what;
    }
  }
}

}  // namespace
}  // namespace ttfit
