// Leave-one-speed-out prediction of a fitted model (loso.hpp).
#include "estimation/diagnosis/loso.hpp"

#include "common/parallel_for.hpp"
#include "estimation/calibration/fit.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

namespace ttfit::diagnosis {
namespace {

using calibration::FreeParameter;

// A held parameter's value from its table neighbours (the same prefix, other knots the refit
// fitted): linear between the nearest below and above; beyond the ends linear from the two
// nearest; one neighbour: its value. Within the parameter's bounds. nullopt: no neighbour.
std::optional<double> FromNeighbours(const FreeParameter& q, const std::vector<FreeParameter>& all,
                                     const std::vector<std::string>& held, const std::vector<double>& full_si) {
  if (!q.table_x) return std::nullopt;
  const std::string prefix = q.name.substr(0, q.name.rfind('['));
  std::vector<std::pair<double, double>> known;  // (abscissa, value)
  for (const auto& fp : all) {
    if (!fp.table_x || fp.name == q.name || std::find(held.begin(), held.end(), fp.name) != held.end()) continue;
    if (fp.name.substr(0, fp.name.rfind('[')) != prefix) continue;
    known.emplace_back(*fp.table_x, full_si[static_cast<size_t>(fp.index)]);
  }
  if (known.empty()) return std::nullopt;
  std::sort(known.begin(), known.end());
  const double x = *q.table_x;
  double v = known.front().second;
  if (known.size() >= 2) {
    size_t hi = 1;
    while (hi + 1 < known.size() && known[hi].first < x) ++hi;  // the segment [hi-1, hi] holding x, or the end one
    const auto& [x0, y0] = known[hi - 1];
    const auto& [x1, y1] = known[hi];
    v = x1 > x0 ? y0 + (y1 - y0) * (x - x0) / (x1 - x0) : y0;
  }
  return std::clamp(v, q.lower_si, q.upper_si);
}

// Stops a refit's solver when asked to.
class StopWhen final : public calibration::FitObserver {
 public:
  explicit StopWhen(const std::function<bool()>& stop) : stop_(stop) {}
  bool ShouldStop() override { return stop_ && stop_(); }

 private:
  const std::function<bool()>& stop_;
};

}  // namespace

LeaveOneSpeedOut ComputeLeaveOneSpeedOut(const calibration::CalibConfig& config, const models::Model& fitted,
                                         const data::Dataset& dataset, int jobs, const std::function<bool()>& should_stop) {
  LeaveOneSpeedOut out;
  calibration::CalibConfig base = config;
  base.initial_from.clear();
  base.initial_si.clear();
  for (auto& pc : base.parameters) pc.initial.clear();  // start at the fitted values the model holds
  base.mode = calibration::EvalMode::Linear;
  base.polish.enabled = false;
  base.solver.progress = false;
  base.solver.multistart = 1;
  base.solver.global = calibration::GlobalAlgorithm::None;
  base.solver.include_initial = true;
  base.solver.threads = 1;
  std::optional<calibration::Problem> problem;
  try {
    problem.emplace(base, fitted, dataset);
  } catch (const std::exception& e) {
    out.failure = e.what();
    return out;
  }
  const calibration::Problem& full = *problem;
  const auto& points = full.points();
  // the speeds, each with its points
  std::map<double, std::vector<int>> by_speed;
  for (size_t p = 0; p < points.size(); ++p) {
    bool placed = false;
    for (auto& [s, list] : by_speed) {
      if (std::abs(s - points[p].speed_rpm) <= 1e-9 * std::max(1.0, std::abs(s))) {
        list.push_back(static_cast<int>(p));
        placed = true;
        break;
      }
    }
    if (!placed) by_speed[points[p].speed_rpm] = {static_cast<int>(p)};
  }
  if (by_speed.size() < 2) {
    out.failure = "one test speed only: nothing to leave out";
    return out;
  }
  std::vector<std::pair<double, std::vector<int>>> groups(by_speed.begin(), by_speed.end());
  std::vector<SpeedPrediction> predictions(groups.size());
  std::vector<std::string> failures(groups.size());
  std::vector<double> sq_db(groups.size(), 0);
  std::vector<size_t> tones(groups.size(), 0);
  ParallelFor(groups.size(), jobs, [&](size_t g) {
    const auto& [speed, left] = groups[g];
    SpeedPrediction& sp = predictions[g];
    sp.speed_rpm = speed;
    if (should_stop && should_stop()) {
      failures[g] = "interrupted";
      return;
    }
    try {
      calibration::CalibConfig c = base;
      c.points.clear();
      for (size_t p = 0; p < points.size(); ++p) {
        if (std::find(left.begin(), left.end(), static_cast<int>(p)) == left.end()) c.points.push_back(points[p].id);
      }
      for (int p : left) sp.points.push_back(points[static_cast<size_t>(p)].id);
      // parameters only the left-out points inform: held in the refit, predicted afterwards
      std::vector<std::string> hold;
      for (const auto& fp : full.parameters()) {
        const bool only_left = !fp.points.empty() && std::all_of(fp.points.begin(), fp.points.end(), [&](int p) {
          return std::find(left.begin(), left.end(), p) != left.end();
        });
        if (only_left) hold.push_back(fp.name);
      }
      sp.held = hold;
      // held in the setup itself (a knot as a fixed knot, by its abscissa; a parameter out of the
      // free list): a problem with them free cannot be built without their points
      for (const auto& fp : full.parameters()) {
        if (std::find(hold.begin(), hold.end(), fp.name) != hold.end()) calibration::HoldInConfig(c, fp);
      }
      // a table whose every free knot is held leaves the free set
      std::erase_if(c.tables, [&](const calibration::TableConfig& tc) {
        const auto in_table = [&](const std::string& name) { return name.rfind(tc.prefix + "[", 0) == 0; };
        const auto free = std::count_if(full.parameters().begin(), full.parameters().end(),
                                        [&](const FreeParameter& fp) { return fp.table_x && in_table(fp.name); });
        const auto held = std::count_if(hold.begin(), hold.end(), in_table);
        return free > 0 && held == free;
      });
      StopWhen stop(should_stop);
      calibration::FitOutcome fit = calibration::Fit(c, fitted, dataset, {}, &stop);
      const auto t = fit.summary.termination;
      if (t == calibration::Termination::kBadStart || t == calibration::Termination::kCostFunctionFailed ||
          t == calibration::Termination::kSolverFailure || t == calibration::Termination::kUserInterrupt) {
        failures[g] = fmt::format("without {:g} rpm the refit failed: {}", speed, fit.summary.BriefReport());
        return;
      }
      std::vector<double> vec = fit.result.full_params_si;
      for (const auto& name : hold) {
        const auto q = std::find_if(full.parameters().begin(), full.parameters().end(), [&](const FreeParameter& fp) { return fp.name == name; });
        const auto v = FromNeighbours(*q, full.parameters(), hold, vec);
        if (!v) {
          failures[g] = fmt::format("{} is informed by the points at {:g} rpm alone and has no neighbour to predict it from", name, speed);
          return;
        }
        vec[static_cast<size_t>(q->index)] = *v;
      }
      std::vector<double> r(static_cast<size_t>(full.num_residuals()), 0.0);
      for (int p : left) {
        const auto& pt = points[static_cast<size_t>(p)];
        if (!full.PointResiduals(vec, p, r.data())) {
          failures[g] = fmt::format("the model refitted without {:g} rpm cannot be evaluated at point {}", speed, pt.id);
          return;
        }
        for (int k = pt.offset; k < pt.offset + pt.count; ++k) sp.rss += r[static_cast<size_t>(k)] * r[static_cast<size_t>(k)];
        const models::Ttfrf h = full.ModelTtfrf(vec, p);
        for (size_t k = 0; k < pt.frequency_Hz.size(); ++k) {
          const double e = 20 * std::log10(h.magnitude[k]) - pt.measured_db[k];
          sp.rms_db += e * e;  // summed here, normalised below
          sq_db[g] += e * e;
        }
        tones[g] += pt.frequency_Hz.size();
      }
      sp.rms_db = tones[g] > 0 ? std::sqrt(sp.rms_db / static_cast<double>(tones[g])) : 0;
    } catch (const std::exception& e) {
      failures[g] = fmt::format("without {:g} rpm: {}", speed, e.what());
    }
  });
  out.refits = static_cast<int>(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    if (!failures[g].empty()) {
      out.failure = failures[g];
      return out;
    }
  }
  double sq = 0;
  size_t n = 0;
  for (size_t g = 0; g < groups.size(); ++g) {
    out.rss += predictions[g].rss;
    sq += sq_db[g];
    n += tones[g];
  }
  out.rms_db = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0;
  out.speeds = std::move(predictions);
  return out;
}

}  // namespace ttfit::diagnosis
