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

#include <cstdio>
#include <string>

namespace ttfit::models {
namespace {

void CheckAgainstReference(const std::string& model_file, const std::string& ref_file) {
  const auto tubes = reference::CompareWithReference(std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + model_file,
                                                     std::string(TTFIT_SOURCE_DIR) + "/tests/reference/msl/" + ref_file);
  for (const auto& [signal, tr] : tubes) {
    std::printf("%s %-24s tube excess %.3g, strict |err|/dy %.3g (at t = %.5g s)\n", ref_file.c_str(), signal.c_str(),
                tr.worst_tube, tr.worst_strict, tr.worst_time);
    EXPECT_EQ(tr.violations, 0) << signal;
    EXPECT_LT(tr.worst_strict, 1.0) << signal << " at t = " << tr.worst_time;
  }
}

TEST(MslReference, FirstStaysInTheTube) { CheckAgainstReference("msl_first.yaml", "First.csv"); }

TEST(MslReference, BacklashStaysInTheTube) { CheckAgainstReference("msl_backlash.yaml", "Backlash.csv"); }

}  // namespace
}  // namespace ttfit::models
