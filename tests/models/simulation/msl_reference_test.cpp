// Our CVODE simulation of Modelica.Mechanics.Rotational.Examples.First and .Backlash against
// the Modelica Association's regression reference results (Dymola/DASSL, tolerance 1e-6).
//
// The tube. Modelica's regression uses CSV-compare with tolerance 2e-3 and its "former" base
// (SetFormerBaseAndRatio): for a reference curve (t_j, y_j)
//   base_x = max(t_max - t_min, |t_min|),   base_y = max(y_max - y_min, |y_min|, nominal)
// with nominal = 1e-3 standing in for the variable's nominal attribute, and a rectangle of
// half-width dx = tol * base_x and half-height dy = tol * base_y around every reference point.
// The tube is the envelope of the rectangles; a result passes when it stays inside it. We
// evaluate at the reference time points t_i: the envelope there is
//   [min_{|t_j - t_i| <= dx} y_j - dy,  max_{|t_j - t_i| <= dx} y_j + dy].
// An event time appears twice in the reference (left and right limit); both rows enter the
// window, so the value we compute there is compared with both sides. We also report the
// stricter pointwise error |ours(t_i) - y_i| / dy with no time slack, and require it < 1 too
// (at duplicated times, the closer of the two rows).
#include "tests/reference/msl/tube.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

void CheckAgainstReference(const std::string& model_file, const std::string& ref_file) {
  const std::string ref_path = std::string(TTFIT_SOURCE_DIR) + "/tests/reference/msl/" + ref_file;
  std::vector<double> ours;
  const auto tubes = reference::CompareWithReference(std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + model_file, ref_path, &ours);
  for (const auto& [signal, tr] : tubes) {
    std::printf("%s %-24s tube excess %.3g, strict |err|/dy %.3g (at t = %.5g s), %.3g more than 1e-6 s from events\n",
                ref_file.c_str(), signal.c_str(), tr.worst_tube, tr.worst_strict, tr.worst_time, tr.worst_strict_away);
    EXPECT_EQ(tr.violations, 0) << signal;
    // A mode code is judged more than 1e-6 s from the reference's events: Modelica passes through
    // a start phase ~1e-10 s long at the event instant, which we switch over at once.
    EXPECT_LT(reference::JudgedError(signal, tr), 1.0) << signal << " at t = " << tr.worst_time;
  }
  // Every state event of ours (a clutch's mode ending) lies within 1e-5 s of one of the
  // reference's events (the times it lists twice). The reference (DASSL at tolerance 1e-6) and we
  // differ by up to 6e-3 of the tube in the clutches' w_rel, ~1e-4 rad/s, which at the crossings'
  // slopes (10-40 rad/s^2) moves an event by a few microseconds (4e-6 s at most, measured).
  const std::vector<double> theirs = reference::EventTimes(reference::ReadCsv(ref_path));
  for (double t : ours) {
    double nearest = INFINITY;
    for (double u : theirs) nearest = std::min(nearest, std::abs(u - t));
    std::printf("%s event at %.9f s: the reference's nearest %.2g s away\n", ref_file.c_str(), t, nearest);
    EXPECT_LT(nearest, 1e-5) << ref_file << ": our event at " << t << " s";
  }
}

TEST(MslReference, FirstStaysInTheTube) { CheckAgainstReference("msl_first.yaml", "First.csv"); }

TEST(MslReference, BacklashStaysInTheTube) { CheckAgainstReference("msl_backlash.yaml", "Backlash.csv"); }

// Exact stick-slip at state events: the freewheel locks and releases, the clutch engages on a
// pulsed normal force (the stator's one-way clutch in miniature).
TEST(MslReference, OneWayClutchStaysInTheTube) { CheckAgainstReference("msl_one_way_clutch.yaml", "OneWayClutch.csv"); }

// Three clutches engaging in turn under a sine torque: sliding, sticking in a chain, breaking
// away, and opening when the normal force turns negative; the mode codes (1 forward, 0 stuck,
// -1 backward, 2 free) are compared too. startForward / startBackward flag the event instants
// only, which a sampled run cannot show (CompareWithReference leaves them out).
TEST(MslReference, CoupledClutchesStayInTheTube) { CheckAgainstReference("msl_coupled_clutches.yaml", "CoupledClutches.csv"); }

// The state events are the model's, not the output grid's: CoupledClutches sampled every 0.5 ms
// and every 0.5 s switches at the same instants, to 1e-7 s (the grid changes CVODE's root
// brackets and so its steps after each restart: at rtol 1e-9 a crossing moves by ~1e-9 s).
TEST(MslReference, CoupledClutchesEventsDoNotDependOnTheOutputGrid) {
  const Model m = LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/models/msl_coupled_clutches.yaml");
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  std::vector<std::vector<double>> events;
  for (int n : {3, 3000}) {
    SimulationOptions o;
    o.rtol = 1e-9, o.atol_angle = 1e-11, o.atol_speed = 1e-9;
    Simulator sim(a, o);
    sim.ResetToInitialConditions();
    std::vector<double> t;
    for (int i = 0; i <= n; ++i) t.push_back(1.5 * i / n);
    events.push_back(sim.Run(t, {"J1.w"}, nullptr).event_times);
  }
  ASSERT_EQ(events[0].size(), events[1].size());
  for (size_t k = 0; k < events[0].size(); ++k) EXPECT_NEAR(events[0][k], events[1][k], 1e-7) << k;
}

}  // namespace
}  // namespace ttfit::models
