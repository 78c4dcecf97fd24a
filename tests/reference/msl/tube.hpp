// The Modelica regression tube (CSV-compare's "former" base, see msl_reference_test.cpp) for
// results against the reference CSVs in this folder; header-only, shared by the reference
// test and the regression suite (benchmarks/regression.cpp).
#pragma once

#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::reference {

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;  // cols[0] = time
};

inline Csv ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in.good()) throw std::runtime_error(path + ": cannot read the reference results");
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
  // worst_strict over the rows more than 1e-6 s from an event (a time the reference lists
  // twice): a mode flag's value at the event instant depends on the solver's intermediate
  // modes (Modelica's startForward phase lasts ~1e-10 s), away from it not.
  double worst_strict_away = 0;
  int violations = 0;
};

// ours(t) at the unique times `ut`; reference (t, y) with duplicated event rows.
inline TubeResult CompareTube(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& ut,
                       const std::vector<double>& ours, double tol) {
  const auto [tmin, tmax] = std::minmax_element(t.begin(), t.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  const double base_x = std::max(*tmax - *tmin, std::abs(*tmin));
  const double base_y = std::max({*ymax - *ymin, std::abs(*ymin), 1e-3});
  const double dx = tol * base_x, dy = tol * base_y;
  TubeResult r;
  std::vector<double> event_times;
  for (size_t i = 1; i < t.size(); ++i)
    if (t[i] == t[i - 1]) event_times.push_back(t[i]);
  const auto near_event = [&](double ti) {
    for (double te : event_times)
      if (std::abs(ti - te) <= 1e-6) return true;
    return false;
  };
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
    if (!near_event(t[i])) r.worst_strict_away = std::max(r.worst_strict_away, strict);
    if (excess > r.worst_tube) r.worst_tube = excess;
    if (strict > r.worst_strict) {
      r.worst_strict = strict;
      r.worst_time = t[i];
    }
  }
  return r;
}

struct SignalTube {
  std::string signal;
  TubeResult tube;
};

// The pointwise error a signal is judged by, in units of the tube's half-height: a clutch's
// mode code (".mode") away from the reference's event instants (worst_strict_away), any other
// signal everywhere (worst_strict).
inline double JudgedError(const std::string& signal, const TubeResult& t) {
  return signal.size() > 5 && signal.compare(signal.size() - 5, 5, ".mode") == 0 ? t.worst_strict_away : t.worst_strict;
}

// Modelica's flags of an event instant (a clutch's startForward / startBackward: true for the
// ~1e-10 s of its start phase), which no sampled run shows.
inline bool IsEventInstantFlag(const std::string& name) {
  for (const char* f : {".startForward", ".startBackward"}) {
    const std::string s = f;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) return true;
  }
  return false;
}

// The times the reference lists twice (its events).
inline std::vector<double> EventTimes(const Csv& ref) {
  std::vector<double> out;
  for (size_t i = 1; i < ref.cols[0].size(); ++i)
    if (ref.cols[0][i] == ref.cols[0][i - 1]) out.push_back(ref.cols[0][i]);
  return out;
}

// The model simulated with CVODE at the reference's time points (rtol 1e-9, tight absolute
// tolerances) and every reference signal compared in the 2e-3 tube, except the event-instant
// flags. `event_times` (optional) receives the simulation's state events.
inline std::vector<SignalTube> CompareWithReference(const std::string& model_path, const std::string& ref_path,
                                                    std::vector<double>* event_times = nullptr) {
  const models::Model m = models::LoadModel(model_path);
  Csv ref = ReadCsv(ref_path);
  for (size_t k = ref.names.size(); k-- > 1;) {
    if (IsEventInstantFlag(ref.names[k])) {
      ref.names.erase(ref.names.begin() + static_cast<long>(k));
      ref.cols.erase(ref.cols.begin() + static_cast<long>(k));
    }
  }
  if (ref.names.size() < 2) throw std::runtime_error(ref_path + ": no signal columns");
  std::vector<double> ut = ref.cols[0];
  ut.erase(std::unique(ut.begin(), ut.end()), ut.end());
  const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{});
  models::SimulationOptions o;
  o.rtol = 1e-9;
  o.atol_angle = 1e-11;
  o.atol_speed = 1e-9;
  models::Simulator sim(a, o);
  sim.ResetToInitialConditions();
  const std::vector<std::string> signals(ref.names.begin() + 1, ref.names.end());
  const models::SimulationResult r = sim.Run(ut, signals, nullptr);
  if (r.time_s.size() != ut.size()) throw std::runtime_error(model_path + ": the simulation stopped early");
  if (event_times) *event_times = r.event_times;
  std::vector<SignalTube> out;
  for (size_t k = 0; k < signals.size(); ++k) {
    out.push_back({signals[k], CompareTube(ref.cols[0], ref.cols[k + 1], ut, r.values[k], 2e-3)});
  }
  return out;
}

}  // namespace ttfit::reference
