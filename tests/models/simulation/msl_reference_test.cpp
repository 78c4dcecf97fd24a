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
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;  // cols[0] = time
};

Csv ReadCsv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Csv c;
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) {
    cell.erase(std::remove(cell.begin(), cell.end(), '"'), cell.end());
    c.names.push_back(cell);
  }
  c.cols.resize(c.names.size());
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ls(line);
    size_t k = 0;
    for (std::string cell; std::getline(ls, cell, ',') && k < c.cols.size(); ++k) c.cols[k].push_back(std::stod(cell));
  }
  return c;
}

struct TubeResult {
  double worst_tube = 0;    // max excess beyond the window band [min y_j, max y_j], in units of dy (<= 1: inside)
  double worst_strict = 0;  // max |ours - ref| / dy at the same time
  double worst_time = 0;
  int violations = 0;
};

// ours(t) at the unique times `ut`; reference (t, y) with duplicated event rows.
TubeResult CompareTube(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& ut,
                       const std::vector<double>& ours, double tol) {
  const auto [tmin, tmax] = std::minmax_element(t.begin(), t.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  const double base_x = std::max(*tmax - *tmin, std::abs(*tmin));
  const double base_y = std::max({*ymax - *ymin, std::abs(*ymin), 1e-3});
  const double dx = tol * base_x, dy = tol * base_y;
  TubeResult r;
  size_t lo = 0;
  std::map<double, size_t> index;
  for (size_t i = 0; i < ut.size(); ++i) index[ut[i]] = i;
  for (size_t i = 0; i < t.size(); ++i) {
    const double v = ours[index.at(t[i])];
    while (t[lo] < t[i] - dx) ++lo;
    double lower = y[i], upper = y[i];
    for (size_t j = lo; j < t.size() && t[j] <= t[i] + dx; ++j) {
      lower = std::min(lower, y[j]);
      upper = std::max(upper, y[j]);
    }
    // 0 inside the band [lower, upper]; the excess beyond it in units of dy otherwise.
    const double excess = std::max({0.0, lower - v, v - upper}) / dy;
    double strict = std::abs(v - y[i]) / dy;
    if (i > 0 && t[i - 1] == t[i]) strict = std::min(strict, std::abs(v - y[i - 1]) / dy);
    if (i + 1 < t.size() && t[i + 1] == t[i]) strict = std::min(strict, std::abs(v - y[i + 1]) / dy);
    if (excess > 1.0) ++r.violations;
    if (excess > r.worst_tube) r.worst_tube = excess;
    if (strict > r.worst_strict) {
      r.worst_strict = strict;
      r.worst_time = t[i];
    }
  }
  return r;
}

void CheckAgainstReference(const std::string& model_file, const std::string& ref_file) {
  const Model m = LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + model_file);
  const Csv ref = ReadCsv(std::string(TTFIT_SOURCE_DIR) + "/tests/reference/msl/" + ref_file);
  ASSERT_GE(ref.names.size(), 2u);
  std::vector<double> ut = ref.cols[0];
  ut.erase(std::unique(ut.begin(), ut.end()), ut.end());
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  SimulationOptions o;
  o.rtol = 1e-9;
  o.atol_angle = 1e-11;
  o.atol_speed = 1e-9;
  Simulator sim(a, o);
  sim.ResetToInitialConditions();
  const std::vector<std::string> signals(ref.names.begin() + 1, ref.names.end());
  const SimulationResult r = sim.Run(ut, signals, nullptr);
  ASSERT_EQ(r.time_s.size(), ut.size());
  for (size_t k = 0; k < signals.size(); ++k) {
    const TubeResult tr = CompareTube(ref.cols[0], ref.cols[k + 1], ut, r.values[k], 2e-3);
    std::printf("%s %-24s tube excess %.3g, strict |err|/dy %.3g (at t = %.5g s)\n", ref_file.c_str(), signals[k].c_str(),
                tr.worst_tube, tr.worst_strict, tr.worst_time);
    EXPECT_EQ(tr.violations, 0) << signals[k];
    EXPECT_LT(tr.worst_strict, 1.0) << signals[k] << " at t = " << tr.worst_time;
  }
}

TEST(MslReference, FirstStaysInTheTube) { CheckAgainstReference("msl_first.yaml", "First.csv"); }

TEST(MslReference, BacklashStaysInTheTube) { CheckAgainstReference("msl_backlash.yaml", "Backlash.csv"); }

}  // namespace
}  // namespace ttfit::models
