// The validated calibration problem: free parameters, cached point data, residuals.
#include "estimation/calibration/calibration.hpp"

#include "common/parallel_for.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <set>

namespace ttfit::calibration {
namespace {

[[noreturn]] void Bad(const std::string& msg) { throw std::invalid_argument(msg); }

// Weight of the ordering penalties (monotone, at_most) per table scale: a violation of 1 % of the
// table's largest knot costs as much as a 0.3 dB residual.
constexpr double kOrderWeight = 30.0;

double Quantity(const std::string& text, models::Quantity q, const std::string& where, const char* key) {
  try {
    return models::ParseQuantity(text, q);
  } catch (const std::invalid_argument& e) {
    Bad(fmt::format("{}: {}: {}", where, key, e.what()));
  }
}

std::string UserText(double si, const std::string& unit, models::Quantity q) {
  return unit.empty() ? fmt::format("{:.6g}", si) : fmt::format("{:.6g} {}", models::FromSi(si, unit, q), unit);
}

double WrapDeg(double d) {
  d = std::fmod(d + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}

std::string BandsText(const std::vector<modal::FrequencyBand>& bands) {
  std::string s;
  for (const auto& b : bands) s += fmt::format("{}[{:g}, {:g}] Hz", s.empty() ? "" : ", ", b.lo_Hz, b.hi_Hz);
  return s;
}

class LinearEvaluator final : public PointEvaluator {
 public:
  models::Ttfrf Evaluate(const models::Model& model, const std::vector<double>& params_si, const PointData& point,
                         const models::MultiToneState* from, models::MultiToneState* solved,
                         EvaluationTimes*) const override {
    const models::Assembly a(*model.network, params_si, point.op);
    return models::ComputeTtfrf(a, point.frequency_Hz, point.records, from, solved);
  }
};

bool Near(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max({1.0, std::abs(a), std::abs(b)}); }

class TimeEvaluator final : public PointEvaluator {
 public:
  TimeEvaluator(const signal::TestPlan& plan, const std::vector<PointData>& points, bool periodic,
                const std::string& where)
      : periodic_(periodic) {
    tol_Hz_ = std::max(plan.spectral.tone_tolerance_Hz, 1e-9);
    for (const auto& pt : points) {
      if (pt.plan_point < 0 || pt.plan_point >= static_cast<int>(plan.points.size())) {
        Bad(fmt::format("{}: point '{}' has no plan point", where, pt.id));
      }
      signal::TestPlan rp = plan;
      rp.points = {plan.points[static_cast<size_t>(pt.plan_point)]};
      rp.per_point_phases = false;
      rp.point_records.clear();  // rp.records: the records of this point only
      rp.records.clear();
      std::set<double> tones;
      for (const auto& rec : plan.RecordsAt(static_cast<size_t>(pt.plan_point))) {
        bool keep = false;
        for (double f : rec.tones_Hz) {
          for (double g : pt.frequency_Hz) keep = keep || std::abs(f - g) <= tol_Hz_;
        }
        if (!keep) continue;
        rp.records.push_back(rec);
        tones.insert(rec.tones_Hz.begin(), rec.tones_Hz.end());
      }
      rp.frequencies_Hz.assign(tones.begin(), tones.end());
      for (double g : pt.frequency_Hz) {
        bool played = false;
        for (double f : tones) played = played || std::abs(f - g) <= tol_Hz_;
        if (!played) {
          Bad(fmt::format("{}: point '{}': tone {:g} Hz of the dataset is not played at plan point '{}' of {}", where,
                          pt.id, g, rp.points[0].label, plan.source));
        }
      }
      plans_.emplace(pt.data_id, std::move(rp));
      warm_.emplace(pt.data_id, std::make_shared<estimation::PeriodicWarmStarts>());
    }
  }

  models::Ttfrf Evaluate(const models::Model& model, const std::vector<double>& params_si, const PointData& point,
                         const models::MultiToneState*, models::MultiToneState*, EvaluationTimes* stages) const override {
    estimation::VirtualTestOptions o;
    o.threads = 1;  // the Problem runs points (and finite-difference columns) in parallel
    // Successive evaluations differ by small parameter steps: each record's periodic search
    // starts from the state the last evaluation of the point found.
    o.warm_starts = warm_.at(point.data_id);
    o.periodic = periodic_;
    estimation::PointInfo info;
    const data::MeasuredPoint m = estimation::SimulateDatasetPoint(model, params_si, plans_.at(point.data_id), 0, o, &info);
    if (stages) {
      stages->setup_s += info.setup_s;
      stages->search_s += info.search_s;
      stages->orbit_s += info.orbit_s;
      stages->settle_run_s += info.settle_run_s;
      stages->processing_s += info.processing_s;
      stages->periodic_records += info.periodic_records;
      stages->periods += info.periods;
      stages->settled_records += info.settled_records;
    }
    if (periodic_ && info.settled_records > 0) {
      std::lock_guard<std::mutex> lock(told_mu_);
      if (told_.insert(point.id).second) {  // once per point and fit
        std::fprintf(stderr, "time mode: point '%s': %d of %d records settle for %.3g s instead of starting at their "
                     "periodic state (%s)\n", point.id.c_str(), info.settled_records,
                     info.settled_records + info.periodic_records, info.settle_s, info.settle_reason.c_str());
      }
    }
    models::Ttfrf t;
    t.frequency_Hz = point.frequency_Hz;
    size_t k = 0;
    for (double f : point.frequency_Hz) {
      while (k < m.frequency_Hz.size() && m.frequency_Hz[k] < f - tol_Hz_) ++k;
      if (k >= m.frequency_Hz.size() || std::abs(m.frequency_Hz[k] - f) > tol_Hz_) {
        throw std::runtime_error(fmt::format("time mode: point '{}': no simulated tone at {:g} Hz", point.id, f));
      }
      const double mag = m.ttfrf[k];
      const double ph = m.phase_deg.empty() ? 0.0 : m.phase_deg[k];
      t.magnitude.push_back(mag);
      t.phase_deg.push_back(ph);
      t.value.push_back(std::polar(mag, ph * M_PI / 180.0));
    }
    return t;
  }

 private:
  bool periodic_ = true;
  double tol_Hz_ = 0.01;
  std::map<std::string, signal::TestPlan> plans_;
  std::map<std::string, std::shared_ptr<estimation::PeriodicWarmStarts>> warm_;
  mutable std::mutex told_mu_;
  mutable std::set<std::string> told_;
};

}  // namespace

std::unique_ptr<PointEvaluator> MakeLinearEvaluator() { return std::make_unique<LinearEvaluator>(); }

std::unique_ptr<PointEvaluator> MakeTimeEvaluator(const signal::TestPlan& plan, const std::vector<PointData>& points,
                                                  bool periodic, const std::string& where) {
  return std::make_unique<TimeEvaluator>(plan, points, periodic, where);
}

int MatchPlanPoint(const signal::TestPlan& plan, const std::string& id, double speed_rpm, double mean_torque_Nm,
                   double amplitude_Nm, const std::string& where) {
  for (size_t i = 0; i < plan.points.size(); ++i) {
    if (plan.points[i].label == id) return static_cast<int>(i);
  }
  for (size_t i = 0; i < plan.points.size(); ++i) {
    const auto& q = plan.points[i];
    if (Near(q.speed_rpm, speed_rpm) && Near(q.mean_torque_Nm, mean_torque_Nm) && Near(q.amplitude_Nm, amplitude_Nm)) {
      return static_cast<int>(i);
    }
  }
  std::vector<std::string> labels;
  for (const auto& q : plan.points) {
    labels.push_back(fmt::format("{} ({:g} rpm, {:g} Nm, {:g} Nm)", q.label, q.speed_rpm, q.mean_torque_Nm, q.amplitude_Nm));
  }
  Bad(fmt::format("{}: plan: dataset point '{}' ({:g} rpm, mean {:g} Nm, amplitude {:g} Nm) matches no point of {} "
                  "by label or by speed/mean torque/amplitude (plan points: {})",
                  where, id, speed_rpm, mean_torque_Nm, amplitude_Nm, plan.source, fmt::join(labels, ", ")));
}

namespace {

// From the dataset's per-tone record column (all tones of the point, also those outside the
// fitted bands, since they were played). Phases from tone_phase_deg, else 0 (*phases_missing).
std::vector<models::ToneRecord> ToneRecordsOf(const data::MeasuredPoint& mp, bool* phases_missing) {
  std::map<int, models::ToneRecord> by_number;
  for (size_t i = 0; i < mp.record.size() && i < mp.frequency_Hz.size(); ++i) {
    auto& t = by_number[mp.record[i]];
    t.frequency_Hz.push_back(mp.frequency_Hz[i]);
    t.phase_rad.push_back(mp.tone_phase_deg.empty() ? 0.0 : mp.tone_phase_deg[i] * M_PI / 180.0);
  }
  if (!mp.record.empty() && mp.tone_phase_deg.empty()) *phases_missing = true;
  std::vector<models::ToneRecord> out;
  for (auto& [n, t] : by_number) out.push_back(std::move(t));
  return out;
}

}  // namespace

Problem::Problem(const CalibConfig& config, models::Model model, data::Dataset dataset,
                 std::optional<signal::TestPlan> plan)
    : config_(config), model_(std::move(model)) {
  const std::string& src = config_.source;
  RequireSingleBuild(config_, "this problem");
  // The CALIB's plan, unless one was given: time mode needs it; linear mode reads its records
  // when the model has amplitude-dependent elements (below).
  auto load_plan = [&] {
    if (plan || config_.plan_path.empty()) return;
    RejectTruthFile(config_.plan_path, src + ": plan");
    plan = signal::LoadTestPlan(config_.plan_path);
  };
  if (config_.mode == EvalMode::Time && !plan && config_.plan_path.empty()) {
    Bad(fmt::format("{}: mode: mode 'time' needs 'plan:' (the dataset's own test plan, relative to the CALIB file)", src));
  }
  if (config_.mode == EvalMode::Time) load_plan();
  const models::ParameterSet& ps = model_.parameters;
  std::set<int> used;
  auto all_paths = [&] {
    std::vector<std::string> v;
    for (int i = 0; i < ps.size(); ++i) v.push_back(ps.info(i).path);
    return fmt::format("{}", fmt::join(v, ", "));
  };
  // ---- scalar parameters
  for (const auto& pc : config_.parameters) {
    const auto idx = ps.Find(pc.path);
    if (!idx) Bad(fmt::format("{}: path: unknown parameter '{}' (the model has: {})", pc.where, pc.path, all_paths()));
    if (!used.insert(*idx).second) Bad(fmt::format("{}: path: parameter '{}' is listed twice", pc.where, pc.path));
    const auto& info = ps.info(*idx);
    FreeParameter fp;
    fp.name = pc.path;
    fp.index = *idx;
    fp.scale = pc.scale;
    fp.quantity = info.quantity;
    fp.table_x = info.table_x;
    fp.user_unit = pc.initial.empty() ? info.user_unit : models::UnitOf(pc.initial);
    if (fp.user_unit.empty()) fp.user_unit = info.user_unit;
    fp.initial_si = pc.initial.empty() ? ps[*idx] : Quantity(pc.initial, info.quantity, pc.where, "initial");
    fp.lower_si = Quantity(pc.lower, info.quantity, pc.where, "lower");
    fp.upper_si = Quantity(pc.upper, info.quantity, pc.where, "upper");
    if (!(fp.lower_si < fp.upper_si)) {
      Bad(fmt::format("{}: lower: bounds of '{}' are inverted or empty (lower {} >= upper {})", pc.where, pc.path,
                      pc.lower, pc.upper));
    }
    if (!(fp.initial_si >= fp.lower_si && fp.initial_si <= fp.upper_si)) {
      Bad(fmt::format("{}: initial: initial value {} of '{}' is outside the bounds [{}, {}]", pc.where,
                      UserText(fp.initial_si, fp.user_unit, fp.quantity), pc.path, pc.lower, pc.upper));
    }
    if (fp.scale == Scale::Log && !(fp.lower_si > 0)) {
      Bad(fmt::format("{}: scale: log scale of '{}' needs lower > 0 (got {})", pc.where, pc.path, pc.lower));
    }
    if ((info.positive && fp.lower_si <= 0) || (info.non_negative && fp.lower_si < 0)) {
      Bad(fmt::format("{}: lower: '{}' must be {} (lower bound {})", pc.where, pc.path, info.positive ? "> 0" : ">= 0",
                      pc.lower));
    }
    if (pc.prior_mean) {
      fp.prior_mean_si = Quantity(*pc.prior_mean, info.quantity, pc.where, "prior.mean");
      fp.prior_sigma_si = Quantity(*pc.prior_sigma, info.quantity, pc.where, "prior.sigma");
      if (!(*fp.prior_sigma_si > 0)) Bad(fmt::format("{}: prior: sigma of '{}' must be > 0", pc.where, pc.path));
    }
    params_.push_back(std::move(fp));
  }
  // ---- tables
  for (const auto& tc : config_.tables) {
    const std::vector<int> knots = ps.TableKnots(tc.prefix);
    if (knots.empty()) {
      std::vector<std::string> tables;
      for (int i = 0; i < ps.size(); ++i) {
        const auto& p = ps.info(i).path;
        if (p.size() > 3 && p.substr(p.size() - 3) == "[0]") tables.push_back(p.substr(0, p.size() - 3));
      }
      Bad(fmt::format("{}: path: '{}' is not a table of the model (tables: {})", tc.where, tc.prefix,
                      tables.empty() ? "none" : fmt::format("{}", fmt::join(tables, ", "))));
    }
    double vmax = 0;
    for (int k : knots) vmax = std::max(vmax, std::abs(ps[k]));
    std::vector<char> fixed(knots.size(), 0);
    for (const auto& text : tc.fixed_knots) {
      const double x = Quantity(text, models::Quantity::AngularSpeed, tc.where, "fixed_knots");
      bool found = false;
      for (size_t ki = 0; ki < knots.size(); ++ki) {
        const auto& tx = ps.info(knots[ki]).table_x;
        if (tx && std::abs(*tx - x) <= 1e-9 * std::max(1.0, std::abs(x))) fixed[ki] = found = true;
      }
      if (!found) {
        std::vector<std::string> xs;
        for (int k : knots) {
          const auto& tx = ps.info(k).table_x;
          xs.push_back(tx ? fmt::format("{:g} rpm", *tx / models::kRpmToRadPerS) : "?");
        }
        Bad(fmt::format("{}: fixed_knots: '{}' is not a knot of '{}' (knots: {})", tc.where, text, tc.prefix,
                        fmt::join(xs, ", ")));
      }
    }
    std::vector<int> group;
    for (size_t ki = 0; ki < knots.size(); ++ki) {
      if (fixed[ki]) continue;
      const int k = knots[ki];
      const auto& info = ps.info(k);
      if (!used.insert(k).second) Bad(fmt::format("{}: path: knot '{}' is also listed under parameters", tc.where, info.path));
      FreeParameter fp;
      fp.name = info.path;
      fp.index = k;
      fp.scale = tc.scale;
      fp.quantity = info.quantity;
      fp.table_x = info.table_x;
      // the knot's neighbours in the whole table (fixed knots included) bound its influence
      if (ki > 0) fp.table_lo = ps.info(knots[ki - 1]).table_x;
      if (ki + 1 < knots.size()) fp.table_hi = ps.info(knots[ki + 1]).table_x;
      fp.user_unit = info.user_unit;
      fp.initial_si = ps[k];
      fp.lower_si = tc.lower ? Quantity(*tc.lower, info.quantity, tc.where, "lower")
                             : (tc.scale == Scale::Log ? std::max(fp.initial_si, 1e-12) / 100 : 0.0);
      fp.upper_si = tc.upper ? Quantity(*tc.upper, info.quantity, tc.where, "upper") : 10 * std::max(vmax, 1e-9);
      if (!(fp.lower_si < fp.upper_si)) {
        Bad(fmt::format("{}: lower: bounds of '{}' are inverted or empty", tc.where, fp.name));
      }
      if (fp.scale == Scale::Log && !(fp.lower_si > 0)) Bad(fmt::format("{}: scale: log scale needs lower > 0", tc.where));
      if (!(fp.initial_si >= fp.lower_si && fp.initial_si <= fp.upper_si)) {
        Bad(fmt::format("{}: knot '{}' = {} of the model is outside the table bounds", tc.where, fp.name,
                        UserText(fp.initial_si, fp.user_unit, fp.quantity)));
      }
      group.push_back(static_cast<int>(params_.size()));
      params_.push_back(std::move(fp));
    }
    if (group.empty()) Bad(fmt::format("{}: fixed_knots: every knot of '{}' is fixed; nothing to fit", tc.where, tc.prefix));
    table_groups_.push_back({group, vmax > 0 ? vmax : 1.0, tc.smoothness, tc.monotone});
  }
  // knot ordering between tables (at_most): pairs of fitted knots at the same speed
  for (size_t t = 0; t < config_.tables.size(); ++t) {
    const auto& tc = config_.tables[t];
    if (tc.at_most.empty()) continue;
    size_t u = 0;
    while (u < config_.tables.size() && config_.tables[u].prefix != tc.at_most) ++u;
    if (u == config_.tables.size() || u == t) {
      Bad(fmt::format("{}: at_most: '{}' is not another table under 'tables:'", tc.where, tc.at_most));
    }
    if (params_[static_cast<size_t>(table_groups_[t].knots.front())].quantity !=
        params_[static_cast<size_t>(table_groups_[u].knots.front())].quantity) {
      Bad(fmt::format("{}: at_most: '{}' and '{}' hold different quantities", tc.where, tc.prefix, tc.at_most));
    }
    const size_t before = knot_orders_.size();
    for (int a : table_groups_[t].knots) {
      for (int b : table_groups_[u].knots) {
        const auto& xa = params_[static_cast<size_t>(a)].table_x;
        const auto& xb = params_[static_cast<size_t>(b)].table_x;
        if (xa && xb && std::abs(*xa - *xb) <= 1e-9 * std::max(1.0, std::abs(*xa))) {
          knot_orders_.push_back({a, b, std::max(table_groups_[t].scale, table_groups_[u].scale)});
        }
      }
    }
    if (knot_orders_.size() == before) {
      Bad(fmt::format("{}: at_most: '{}' and '{}' have no fitted knot at a common speed", tc.where, tc.prefix, tc.at_most));
    }
  }
  ApplyInitialValues();
  // ---- points
  std::vector<const data::MeasuredPoint*> chosen;
  if (config_.points.empty()) {
    for (const auto& p : dataset.points) chosen.push_back(&p);
  } else {
    for (const auto& id : config_.points) {
      const auto* p = dataset.FindPoint(id);
      if (!p) {
        std::vector<std::string> ids;
        for (const auto& q : dataset.points) ids.push_back(q.id);
        Bad(fmt::format("{}: points: no point '{}' in {} (points: {})", src, id, config_.dataset_path, fmt::join(ids, ", ")));
      }
      chosen.push_back(p);
    }
  }
  if (chosen.empty()) Bad(fmt::format("{}: points: the dataset {} has no points", src, config_.dataset_path));
  std::sort(chosen.begin(), chosen.end(),
            [](const auto* a, const auto* b) { return a->output_speed_rpm < b->output_speed_rpm; });
  const auto& ob = config_.objective;
  for (const auto* mp : chosen) {
    PointData pd;
    pd.id = mp->id;
    pd.data_id = mp->id;
    pd.speed_rpm = mp->output_speed_rpm;
    pd.op = models::OperatingPoint{mp->output_speed_rpm * models::kRpmToRadPerS, mp->mean_torque_Nm, mp->dynamic_torque_Nm,
                                   mp->clutch == "open"};
    pd.speed_ratio_test = mp->speed_ratio;
    if (!pd.speed_ratio_test && mp->input_speed_rpm && *mp->input_speed_rpm != 0) {
      pd.speed_ratio_test = mp->output_speed_rpm / *mp->input_speed_rpm;
    }
    pd.has_phase = !mp->phase_deg.empty();
    pd.has_coherence = !mp->coherence.empty();
    double coh_sum = 0;
    for (size_t i = 0; i < mp->frequency_Hz.size(); ++i) {
      const double f = mp->frequency_Hz[i];
      bool in = config_.bands.empty();
      for (const auto& b : config_.bands) in = in || (f >= b.lo_Hz && f <= b.hi_Hz);
      if (!in) continue;
      pd.frequency_Hz.push_back(f);
      pd.measured_mag.push_back(mp->ttfrf[i]);
      pd.measured_db.push_back(20 * std::log10(mp->ttfrf[i]));
      if (pd.has_phase) pd.phase_deg.push_back(mp->phase_deg[i]);
      const double coh = mp->coherence.empty() ? 1.0 : std::clamp(mp->coherence[i], 0.0, 1.0);
      coh_sum += coh;
      pd.sqrt_coherence.push_back(std::sqrt(coh));
    }
    if (pd.frequency_Hz.empty()) {
      Bad(fmt::format("{}: bands: point '{}' has no tones in {} (its tones span {:g}..{:g} Hz)", src, pd.id,
                      BandsText(config_.bands), mp->frequency_Hz.empty() ? 0.0 : mp->frequency_Hz.front(),
                      mp->frequency_Hz.empty() ? 0.0 : mp->frequency_Hz.back()));
    }
    if (!(coh_sum > 0)) {
      Bad(fmt::format("{}: point '{}': coherence is zero at every tone in the band(s), nothing to fit", src, pd.id));
    }
    if (ob.phase_deg > 0 && !pd.has_phase) {
      Bad(fmt::format("{}: objective.phase_deg: point '{}' has no phase_deg", src, pd.id));
    }
    points_.push_back(std::move(pd));
  }
  // ---- tone grouping of the linear (describing-function) evaluator: the records of the plan
  // point, else the dataset's record column; only amplitude-dependent elements need it
  bool amplitude_dependent = false;
  for (const auto& el : model_.network->elements) amplitude_dependent = amplitude_dependent || el->IsAmplitudeDependent();
  if (amplitude_dependent) {
    load_plan();
    bool multi = false, phases_missing = false, grouping_known = plan.has_value();
    for (auto& pt : points_) {
      const auto* mp = dataset.FindPoint(pt.data_id);
      if (plan) {
        const int pp = MatchPlanPoint(*plan, pt.id, pt.speed_rpm, mp->mean_torque_Nm, mp->dynamic_torque_Nm, src);
        pt.records = estimation::PlanToneRecords(*plan, static_cast<size_t>(pp));
      } else {
        pt.records = ToneRecordsOf(*mp, &phases_missing);
        grouping_known = grouping_known || !mp->record.empty();
      }
      for (const auto& r : pt.records) multi = multi || r.frequency_Hz.size() > 1;
    }
    if (!grouping_known) {
      warnings_.push_back(
          "the model has amplitude-dependent elements (friction, a lash: describing-function linearisation) but neither a 'plan:' nor the dataset's record "
          "column says which tones were played together: every tone is taken as played alone (a stepped-sine test); "
          "for a multi-tone test add 'plan:' (the test plan) or the dataset's record and tone_phase_deg columns "
          "(ttfit simulate, synth and data convert --process write them)");
    }
    if (phases_missing && multi) {
      warnings_.push_back(
          "the dataset groups tones into records but gives no tone_phase_deg: the tones of each record are taken with "
          "zero excitation phase; the multi-tone describing function depends on the phases where tones are "
          "harmonically related (add the column, or 'plan:' with the test's phases)");
    }
  }
  // ---- evaluator (time mode: each data point mapped to its plan point)
  if (config_.mode == EvalMode::Time) {
    for (auto& pt : points_) {
      const auto* mp = dataset.FindPoint(pt.data_id);
      pt.plan_point = MatchPlanPoint(*plan, pt.id, pt.speed_rpm, mp->mean_torque_Nm, mp->dynamic_torque_Nm, src);
    }
    evaluator_ = MakeTimeEvaluator(*plan, points_, config_.polish.periodic, src + ": plan");
    estimation::ValidatePlanForModel(*model_.network, *plan);
  } else {
    evaluator_ = MakeLinearEvaluator();
  }
  linear_evaluator_ = MakeLinearEvaluator();
  // ---- table knots need data near them; affected points per parameter
  std::set<int> knots_without_data;  // a build of a joint problem: the joint checks them
  for (size_t t = 0; t < table_groups_.size(); ++t) {
    for (int gi : table_groups_[t].knots) {
      auto& fp = params_[static_cast<size_t>(gi)];
      if (!fp.table_x) continue;
      const double lo = fp.table_lo ? *fp.table_lo : -std::numeric_limits<double>::infinity();
      const double hi = fp.table_hi ? *fp.table_hi : std::numeric_limits<double>::infinity();
      for (size_t p = 0; p < points_.size(); ++p) {
        const double sp = points_[p].op.speed_rad_s;
        if (sp > lo && sp < hi) fp.points.push_back(static_cast<int>(p));
      }
      if (fp.points.empty() && config_.part_of_joint) {
        knots_without_data.insert(gi);
      } else if (fp.points.empty()) {
        Bad(fmt::format("{}: tables: knot '{}' at {:g} rpm has no operating point between its neighbours ({:g}..{:g} rpm); "
                        "remove the knot, hold it with fixed_knots, or add data",
                        config_.tables[t].where, fp.name, *fp.table_x / models::kRpmToRadPerS,
                        std::isfinite(lo) ? lo / models::kRpmToRadPerS : -INFINITY,
                        std::isfinite(hi) ? hi / models::kRpmToRadPerS : INFINITY));
      }
    }
  }
  for (size_t j = 0; j < params_.size(); ++j) {
    auto& fp = params_[j];
    if (fp.points.empty() && !knots_without_data.contains(static_cast<int>(j))) {
      fp.points.resize(points_.size());
      std::iota(fp.points.begin(), fp.points.end(), 0);
    }
  }
  // ---- tracked modes of the data: the fitted one, then objective.track's
  {
    std::vector<modal::PointPeaks> pk;
    for (const auto& p : points_) {
      modal::PointPeaks pp;
      pp.speed_rpm = p.speed_rpm;
      try {
        pp.peaks = modal::FindPeaks(modal::FrfView{p.frequency_Hz, p.measured_mag});
      } catch (const std::exception&) {
      }
      pk.push_back(std::move(pp));
    }
    // per point, the band about the mode tracked from the lowest speed (in `band` if given, else
    // the most prominent peak of the first point): +-30 % of its peak, within `band`
    auto track = [&](const std::optional<modal::FrequencyBand>& band, double gate) {
      std::vector<std::optional<modal::TrackedPeak>> tracked(points_.size());
      try {
        modal::ModeTarget target;
        target.band = band;
        if (!band && !pk[0].peaks.empty()) {
          const auto it = std::max_element(pk[0].peaks.begin(), pk[0].peaks.end(), [](const auto& a, const auto& b) {
            return a.prominence_dB < b.prominence_dB;
          });
          target.frequency_Hz = it->frequency_Hz;
        }
        modal::TrackOptions topt;
        topt.max_relative_frequency_change = gate;
        tracked = modal::TrackMode(pk, target, topt);
      } catch (const std::exception&) {
      }
      std::vector<std::optional<modal::FrequencyBand>> bands(points_.size());
      for (size_t p = 0; p < points_.size(); ++p) {
        if (!tracked[p]) continue;
        const double fp = tracked[p]->peak.frequency_Hz;
        modal::FrequencyBand b{fp / 1.3, fp * 1.3};
        if (band) b = {std::max(b.lo_Hz, band->lo_Hz), std::min(b.hi_Hz, band->hi_Hz)};
        if (b.lo_Hz < b.hi_Hz) bands[p] = b;
      }
      return bands;
    };
    const auto primary = track(ob.mode_band, ob.mode_gate);
    for (size_t p = 0; p < points_.size(); ++p) points_[p].modal_band = primary[p];
    for (const auto& tb : ob.track) {
      if (!modal::OverlapsAny(tb.band, config_.bands)) {
        Bad(fmt::format("{}: objective.track.{}: [{:g}, {:g}] Hz lies outside the CALIB's bands (no tone to track it on)", src,
                        tb.name, tb.band.lo_Hz, tb.band.hi_Hz));
      }
      const auto bands = track(tb.band, tb.gate.value_or(ob.mode_gate));
      for (size_t p = 0; p < points_.size(); ++p) points_[p].tracked_bands.push_back(bands[p]);
    }
    for (size_t p = 0; p < points_.size(); ++p) {
      auto& pt = points_[p];
      const PointModal m = ModalOf(pt, pt.measured_mag);
      pt.fn_test_Hz = m.fn_Hz;
      pt.zeta_test = m.zeta;
      pt.ar_order_test = m.ar_order;
      pt.ar_depth_db_test = m.ar_depth_db;
      pt.cutoff_test_Hz = m.cutoff_Hz;
      pt.lf_gain_db_test = m.lf_gain_db;
      pt.lowpass_why_test = m.lowpass_why;
      if (ob.fn > 0 && !pt.fn_test_Hz) Bad(fmt::format("{}: objective.fn: no resonance found in point '{}'", src, pt.id));
      if (ob.zeta > 0 && !pt.zeta_test) {
        Bad(fmt::format("{}: objective.zeta: no half-power zeta in point '{}' (peak not resolved)", src, pt.id));
      }
      if ((ob.antiresonance_order > 0 || ob.antiresonance_depth > 0) && !pt.ar_order_test) {
        Bad(fmt::format("{}: objective.{}: no anti-resonance found in point '{}'", src,
                        ob.antiresonance_in_orders ? "antiresonance_orders" : "antiresonance_band", pt.id));
      }
      // the low-pass terms count at the open-clutch points only (a locked point has no roll-off)
      if (pt.op.clutch_open && ((ob.cutoff > 0 && !pt.cutoff_test_Hz) || (ob.low_frequency_gain > 0 && !pt.lf_gain_db_test))) {
        Bad(fmt::format("{}: objective.{}: no {} in point '{}': {}", src, ob.cutoff > 0 && !pt.cutoff_test_Hz ? "cutoff" : "low_frequency_gain",
                        ob.cutoff > 0 && !pt.cutoff_test_Hz ? "-3 dB cut-off" : "low-frequency gain", pt.id, m.lowpass_why));
      }
    }
  }
  // ---- residual layout
  int off = 0;
  for (auto& pt : points_) {
    pt.offset = off;
    const int n = static_cast<int>(pt.frequency_Hz.size());
    pt.count = (ob.magnitude_db > 0 ? n : 0) + (ob.phase_deg > 0 ? n : 0) + (ob.fn > 0 ? 1 : 0) + (ob.zeta > 0 ? 1 : 0) +
               (ob.antiresonance_order > 0 ? 1 : 0) + (ob.antiresonance_depth > 0 ? 1 : 0) +
               (pt.op.clutch_open && ob.cutoff > 0 ? 1 : 0) + (pt.op.clutch_open && ob.low_frequency_gain > 0 ? 1 : 0);
    off += pt.count;
  }
  n_data_residuals_ = off;
  LayOutRegularization();
  if (n_data_residuals_ < num_parameters() && !config_.part_of_joint) {
    Bad(fmt::format("{}: {} residuals cannot determine {} parameters; widen the bands or add points", src,
                    n_data_residuals_, num_parameters()));
  }
  if (!config_.part_of_joint) CheckInitialValuesEvaluate();  // a joint problem checks its own start
}

std::vector<BuildInput> LoadBuilds(const CalibConfig& config) {
  std::vector<BuildInput> v;
  for (const auto& b : config.builds) v.push_back({models::LoadModel(b.model_path), data::ReadDataset(b.dataset_path), std::nullopt});
  return v;
}

Problem::Problem(const CalibConfig& config, std::vector<BuildInput> inputs) : config_(config) {
  const std::string& src = config_.source;
  if (config_.builds.empty()) Bad(fmt::format("{}: builds: a joint calibration needs at least one build", src));
  if (inputs.size() != config_.builds.size()) {
    Bad(fmt::format("{}: builds: {} builds but {} models and datasets given", src, config_.builds.size(), inputs.size()));
  }
  // Is the free parameter `name` of a build (a path, or a knot "prefix[i]") one value per build?
  auto per_build = [](const CalibConfig& c, const std::string& name) {
    for (const auto& pc : c.parameters) {
      if (pc.path == name) return pc.per_build;
    }
    const std::string prefix = name.substr(0, name.rfind('['));
    for (const auto& tc : c.tables) {
      if (tc.prefix == prefix) return tc.per_build;
    }
    return false;
  };
  std::map<std::string, int> by_name;  // joint parameter of each name
  std::set<int> knots;                 // joint parameters that are table knots
  std::vector<std::string> first_build;  // the build each joint parameter was first found in
  std::vector<std::pair<int, std::string>> differing;  // shared parameters whose builds' models differ
  int offset = 0;
  for (size_t b = 0; b < config_.builds.size(); ++b) {
    const BuildConfig& bc = config_.builds[b];
    CalibConfig sc = BuildCalibConfig(config_, b);
    Problem sub(sc, std::move(inputs[b].model), std::move(inputs[b].dataset), std::move(inputs[b].plan));
    Build build;
    build.config = std::move(sc);
    build.model = sub.model_;
    build.evaluator = std::move(sub.evaluator_);
    build.linear_evaluator = std::move(sub.linear_evaluator_);
    build.offset = offset;
    offset += build.model.parameters.size();
    const int point_base = static_cast<int>(points_.size());
    // the build's parameters in the joint set
    std::vector<int> to_joint;
    std::set<int> sub_knots;
    for (const auto& g : sub.table_groups_) sub_knots.insert(g.knots.begin(), g.knots.end());
    for (size_t j = 0; j < sub.params_.size(); ++j) {
      FreeParameter fp = sub.params_[j];
      fp.index += build.offset;
      for (int& p : fp.points) p += point_base;
      if (per_build(build.config, fp.name)) fp.name += "@" + bc.name;
      const auto it = by_name.find(fp.name);
      if (it == by_name.end()) {
        const int k = static_cast<int>(params_.size());
        by_name.emplace(fp.name, k);
        if (sub_knots.contains(static_cast<int>(j))) knots.insert(k);
        first_build.push_back(bc.name);
        to_joint.push_back(k);
        params_.push_back(std::move(fp));
        continue;
      }
      FreeParameter& jp = params_[static_cast<size_t>(it->second)];
      const std::string& first = first_build[static_cast<size_t>(it->second)];
      const bool same_x = jp.table_x.has_value() == fp.table_x.has_value() && (!jp.table_x || Near(*jp.table_x, *fp.table_x));
      if (jp.quantity != fp.quantity || !same_x) {
        Bad(fmt::format("{}: builds: '{}' is not the same parameter in builds '{}' and '{}' (different {}); share it only "
                        "where it is (builds: [...]) or fit it per build (per_build: true)",
                        src, fp.name, first, bc.name, jp.quantity != fp.quantity ? "quantity" : "knot speed"));
      }
      if (std::abs(jp.initial_si - fp.initial_si) > 1e-12 * std::max(std::abs(jp.initial_si), std::abs(fp.initial_si))) {
        differing.push_back({it->second, fmt::format("'{}' is shared by builds '{}' and '{}', whose models differ ({} and {}): "
                                                     "the fit starts from the value of build '{}'",
                                                     fp.name, first, bc.name, UserText(jp.initial_si, jp.user_unit, jp.quantity),
                                                     UserText(fp.initial_si, fp.user_unit, fp.quantity), first)});
      }
      jp.shared_indices.push_back(fp.index);
      jp.points.insert(jp.points.end(), fp.points.begin(), fp.points.end());
      to_joint.push_back(it->second);
    }
    // a shared table's penalties count once
    auto mapped = [&](std::vector<int> v) {
      for (int& x : v) x = to_joint[static_cast<size_t>(x)];
      return v;
    };
    for (const auto& g : sub.table_groups_) {
      TableGroup jg = g;
      jg.knots = mapped(g.knots);
      bool known = false;
      for (const TableGroup& t : table_groups_) {
        const bool overlap = std::any_of(jg.knots.begin(), jg.knots.end(), [&](int k) {
          return std::find(t.knots.begin(), t.knots.end(), k) != t.knots.end();
        });
        if (overlap && t.knots != jg.knots) {  // a shared table must be the same table in every build
          const auto& fp = params_[static_cast<size_t>(jg.knots.front())];
          Bad(fmt::format("{}: builds: the table '{}' has other free knots in build '{}' than in build '{}'; share it only "
                          "where the tables agree (builds: [...]) or fit it per build (per_build: true)",
                          src, fp.name.substr(0, fp.name.rfind('[')), bc.name, first_build[static_cast<size_t>(jg.knots.front())]));
        }
        known = known || overlap;
      }
      if (!known) table_groups_.push_back(std::move(jg));
    }
    for (const auto& o : sub.knot_orders_) {
      const KnotOrder jo{to_joint[static_cast<size_t>(o.lower_knot)], to_joint[static_cast<size_t>(o.upper_knot)], o.scale};
      const bool known = std::any_of(knot_orders_.begin(), knot_orders_.end(), [&](const KnotOrder& k) {
        return k.lower_knot == jo.lower_knot && k.upper_knot == jo.upper_knot;
      });
      if (!known) knot_orders_.push_back(jo);
    }
    for (auto pt : sub.points_) {
      pt.id = bc.name + "/" + pt.data_id;
      pt.build = static_cast<int>(b);
      pt.offset += n_data_residuals_;
      points_.push_back(std::move(pt));
    }
    n_data_residuals_ += sub.n_data_residuals_;
    for (const auto& w : sub.warnings_) warnings_.push_back(fmt::format("build '{}': {}", bc.name, w));
    builds_.push_back(std::move(build));
  }
  for (int k : knots) {
    const auto& fp = params_[static_cast<size_t>(k)];
    if (!fp.points.empty()) continue;
    Bad(fmt::format("{}: tables: knot '{}' at {:g} rpm has no operating point between its neighbours in any build; "
                    "remove the knot, hold it with fixed_knots, or add data",
                    src, fp.name, fp.table_x ? *fp.table_x / models::kRpmToRadPerS : 0.0));
  }
  for (auto& fp : params_) {
    std::sort(fp.points.begin(), fp.points.end());
    fp.points.erase(std::unique(fp.points.begin(), fp.points.end()), fp.points.end());
  }
  std::vector<double> first_initial;
  for (const auto& fp : params_) first_initial.push_back(fp.initial_si);
  ApplyInitialValues();
  for (const auto& [j, text] : differing) {  // unless initial_from or a start value replaced it
    if (params_[static_cast<size_t>(j)].initial_si == first_initial[static_cast<size_t>(j)]) warnings_.push_back(text);
  }
  LayOutRegularization();
  if (n_data_residuals_ < num_parameters()) {
    Bad(fmt::format("{}: {} residuals of all builds cannot determine {} parameters; widen the bands or add points", src,
                    n_data_residuals_, num_parameters()));
  }
  CheckInitialValuesEvaluate();
}

void Problem::CheckInitialValuesEvaluate() const {
  const std::string& src = config_.source;
  // the model must evaluate at the initial values (linear mode; a time-mode evaluation costs a
  // whole virtual test, so there only the plan is validated against the model)
  if (config_.mode == EvalMode::Linear) {
    const std::vector<double> u0 = InitialScaled();
    const std::vector<double> full = FullParams(u0.data());
    for (size_t p = 0; p < points_.size(); ++p) {
      try {
        (void)ModelTtfrf(full, static_cast<int>(p));
      } catch (const std::invalid_argument&) {
        throw;  // bad parameter values: the model's own one-line message
      } catch (const std::exception& e) {
        RecordFailure(static_cast<int>(p), full, e.what());
        throw models::ComputationError(
            fmt::format("{}: the model cannot be evaluated at the initial values: {}", src, first_failure()->ToString()));
      }
    }
    clear_failures();
  } else if (config_.solver.jacobian == JacobianKind::Linear) {
    const std::vector<double> u0 = InitialScaled();
    const std::vector<double> full = FullParams(u0.data());
    for (size_t p = 0; p < points_.size(); ++p) {
      try {
        (void)ModelTtfrf(full, static_cast<int>(p), /*linear=*/true);
      } catch (const std::exception& e) {
        Bad(fmt::format("{}: solver.jacobian: 'linear' takes the Jacobian from the describing-function model, which "
                        "cannot be evaluated at the initial values ({}); use jacobian: parallel",
                        src, e.what()));
      }
    }
  }
}

void Problem::ApplyInitialValues() {
  const std::string& src = config_.source;
  if (!config_.initial_from.empty()) {
    std::ifstream in(config_.initial_from);
    if (!in) Bad(fmt::format("{}: initial_from: cannot open '{}'", src, config_.initial_from));
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      Bad(fmt::format("{}: initial_from: '{}' is not a fit.json ({})", src, config_.initial_from, e.what()));
    }
    if (!j.contains("parameters") || !j["parameters"].is_object()) {
      Bad(fmt::format("{}: initial_from: '{}' has no 'parameters' object (not a fit.json)", src, config_.initial_from));
    }
    for (auto& fp : params_) {
      const auto& jp = j["parameters"];
      if (!jp.contains(fp.name) || !jp[fp.name].contains("si") || !jp[fp.name]["si"]["value"].is_number()) continue;
      const double v = jp[fp.name]["si"]["value"].get<double>();
      if (!(v >= fp.lower_si && v <= fp.upper_si)) {
        Bad(fmt::format("{}: initial_from: value {} of '{}' in '{}' is outside its bounds [{}, {}]", src,
                        UserText(v, fp.user_unit, fp.quantity), fp.name, config_.initial_from,
                        UserText(fp.lower_si, fp.user_unit, fp.quantity), UserText(fp.upper_si, fp.user_unit, fp.quantity)));
      }
      fp.initial_si = v;
    }
  }
  for (const auto& initial : config_.initial_si) {
    const std::string& name = initial.first;  // a plain reference: clang 14 cannot capture a structured binding
    const double v = initial.second;
    auto it = std::find_if(params_.begin(), params_.end(), [&](const FreeParameter& fp) { return fp.name == name; });
    if (it == params_.end()) Bad(fmt::format("{}: initial value for '{}', which is not a free parameter", src, name));
    if (!(v >= it->lower_si && v <= it->upper_si)) {
      Bad(fmt::format("{}: initial value {} of '{}' is outside its bounds [{}, {}]", src,
                      UserText(v, it->user_unit, it->quantity), name, UserText(it->lower_si, it->user_unit, it->quantity),
                      UserText(it->upper_si, it->user_unit, it->quantity)));
    }
    it->initial_si = v;
  }
  for (auto& fp : params_) {
    fp.ref_si = std::abs(fp.initial_si) > 0 ? std::abs(fp.initial_si) : std::max(std::abs(fp.lower_si), std::abs(fp.upper_si));
    if (!(fp.ref_si > 0)) fp.ref_si = 1;
  }
}

double Problem::ToScaled(int j, double si) const {
  const auto& fp = params_[static_cast<size_t>(j)];
  return fp.scale == Scale::Log ? std::log(si) : si / fp.ref_si;
}
double Problem::ToSi(int j, double u) const {
  const auto& fp = params_[static_cast<size_t>(j)];
  return fp.scale == Scale::Log ? std::exp(u) : u * fp.ref_si;
}
double Problem::DsiDu(int j, double u) const {
  const auto& fp = params_[static_cast<size_t>(j)];
  return fp.scale == Scale::Log ? std::exp(u) : fp.ref_si;
}
std::vector<double> Problem::InitialScaled() const {
  std::vector<double> u;
  for (int j = 0; j < num_parameters(); ++j) u.push_back(ToScaled(j, params_[static_cast<size_t>(j)].initial_si));
  return u;
}
std::vector<double> Problem::LowerScaled() const {
  std::vector<double> u;
  for (int j = 0; j < num_parameters(); ++j) u.push_back(ToScaled(j, params_[static_cast<size_t>(j)].lower_si));
  return u;
}
std::vector<double> Problem::UpperScaled() const {
  std::vector<double> u;
  for (int j = 0; j < num_parameters(); ++j) u.push_back(ToScaled(j, params_[static_cast<size_t>(j)].upper_si));
  return u;
}
void Problem::LayOutRegularization() {
  int off = n_data_residuals_;
  for (const auto& fp : params_) off += fp.prior_mean_si ? 1 : 0;
  for (const auto& g : table_groups_) {
    const int m = static_cast<int>(g.knots.size()) - 1;
    off += (g.smoothness > 0 ? m : 0) + (g.monotone ? m : 0);
  }
  off += static_cast<int>(knot_orders_.size());
  n_residuals_ = off;
}

std::vector<double> Problem::FullParams(const double* u) const {
  std::vector<double> full;
  if (joint()) {
    for (const auto& b : builds_) {
      const auto& v = b.model.parameters.values();
      full.insert(full.end(), v.begin(), v.end());
    }
  } else {
    full = model_.parameters.values();
  }
  for (int j = 0; j < num_parameters(); ++j) {
    const auto& fp = params_[static_cast<size_t>(j)];
    const double v = ToSi(j, u[j]);
    full[static_cast<size_t>(fp.index)] = v;
    for (int k : fp.shared_indices) full[static_cast<size_t>(k)] = v;
  }
  return full;
}

const models::Model& Problem::model() const {
  if (joint()) throw std::logic_error(fmt::format("{}: a joint calibration has one model per build", config_.source));
  return model_;
}
const models::Model& Problem::build_model(int b) const { return joint() ? builds_.at(static_cast<size_t>(b)).model : model_; }
const CalibConfig& Problem::build_config(int b) const { return joint() ? builds_.at(static_cast<size_t>(b)).config : config_; }
bool Problem::BuildHolds(int b, const FreeParameter& fp) const {
  if (!joint()) return true;
  const Build& bl = builds_.at(static_cast<size_t>(b));
  auto in = [&](int k) { return k >= bl.offset && k < bl.offset + bl.model.parameters.size(); };
  return in(fp.index) || std::any_of(fp.shared_indices.begin(), fp.shared_indices.end(), in);
}

std::vector<double> Problem::BuildParams(const std::vector<double>& full_si, int b) const {
  if (!joint()) return full_si;
  const Build& bl = builds_.at(static_cast<size_t>(b));
  const auto first = full_si.begin() + bl.offset;
  return std::vector<double>(first, first + bl.model.parameters.size());
}

models::Ttfrf Problem::ModelTtfrf(const std::vector<double>& full_si, int p, bool linear, const models::MultiToneState* from,
                                  models::MultiToneState* solved) const {
  const bool use_linear = linear && config_.mode != EvalMode::Linear;
  ++(use_linear ? linear_evaluations_ : evaluations_);
  EvaluationTimes t;
  const auto t0 = std::chrono::steady_clock::now();
  struct AddTimes {  // also when the evaluation throws: its time was spent
    const Problem& p;
    EvaluationTimes& t;
    std::chrono::steady_clock::time_point t0;
    bool linear;
    ~AddTimes() {
      (linear ? t.linear_s : t.mode_s) = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(p.times_mutex_);
      p.times_ += t;
    }
  } add{*this, t, t0, use_linear};
  const PointData& point = points_[static_cast<size_t>(p)];
  if (joint()) {
    const Build& b = builds_[static_cast<size_t>(point.build)];
    return (use_linear ? *b.linear_evaluator : *b.evaluator).Evaluate(b.model, BuildParams(full_si, point.build), point, from,
                                                                       solved, &t);
  }
  return (use_linear ? *linear_evaluator_ : *evaluator_).Evaluate(model_, full_si, point, from, solved, &t);
}

EvaluationTimes& EvaluationTimes::operator+=(const EvaluationTimes& o) {
  mode_s += o.mode_s;
  linear_s += o.linear_s;
  setup_s += o.setup_s;
  search_s += o.search_s;
  orbit_s += o.orbit_s;
  settle_run_s += o.settle_run_s;
  processing_s += o.processing_s;
  periodic_records += o.periodic_records;
  periods += o.periods;
  settled_records += o.settled_records;
  return *this;
}

EvaluationTimes Problem::evaluation_times() const {
  std::lock_guard<std::mutex> lock(times_mutex_);
  return times_;
}

void Problem::reset_evaluations() const {
  evaluations_ = 0, linear_evaluations_ = 0;
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_ = EvaluationTimes{};
}

const ObjectiveConfig& Problem::ObjectiveOf(const PointData& pt) const {
  return joint() ? builds_[static_cast<size_t>(pt.build)].config.objective : config_.objective;
}

PointModal Problem::ModalOf(const PointData& pt, std::span<const double> magnitude) const {
  PointModal m;
  const ObjectiveConfig& ob = ObjectiveOf(pt);
  const modal::FrfView frf{pt.frequency_Hz, magnitude};
  if (pt.modal_band) {
    try {
      modal::HalfPowerOptions o;
      o.band = pt.modal_band;
      const auto hp = modal::ComputeHalfPower(frf, o);
      m.fn_Hz = hp.fn_Hz;
      if (hp.status == modal::ModalStatus::Ok && hp.zeta) m.zeta = hp.zeta;
    } catch (const std::exception&) {
    }
  }
  if (ob.antiresonance_band) {
    try {
      modal::AntiResonanceOptions o;
      (ob.antiresonance_in_orders ? o.order_band : o.band) = ob.antiresonance_band;
      const auto ar = modal::ComputeAntiResonance(frf, pt.speed_rpm, o);
      m.ar_order = pt.speed_rpm > 0 ? ar.tuning_order : ar.valley_Hz;
      m.ar_depth_db = 20 * std::log10(ar.valley_magnitude);
      if (ar.status == modal::ModalStatus::Ok && ar.zeta) m.ar_zeta = ar.zeta;
    } catch (const std::exception&) {
    }
  }
  if (ob.lowpass_gain_below_Hz && pt.op.clutch_open) {
    try {
      modal::CutoffOptions o;
      o.gain_mode = modal::LowFrequencyGainMode::ZeroHzExtrapolation;
      o.gain_band_max_Hz = *ob.lowpass_gain_below_Hz;
      const auto co = modal::ComputeCutoff(frf, o);
      if (co.low_frequency_gain > 0) m.lf_gain_db = 20 * std::log10(co.low_frequency_gain);
      m.cutoff_Hz = co.cutoff_Hz;
      m.lowpass_why = co.message;
    } catch (const std::exception& e) {
      m.lowpass_why = e.what();
    }
  }
  return m;
}

std::string EvaluationFailure::ToString() const {
  std::string s = fmt::format("point '{}' ({:g} rpm){}: ", point_id, speed_rpm,
                              linear_model ? " in the describing-function model" : "");
  s += what;
  if (frequency_Hz) s += fmt::format(" at {:g} Hz", *frequency_Hz);
  if (!parameters.empty()) s += " (at " + parameters + ")";
  // one line
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

std::optional<EvaluationFailure> Problem::first_failure() const {
  const std::lock_guard<std::mutex> lock(failure_mutex_);
  return first_failure_;
}

void Problem::clear_failures() const {
  const std::lock_guard<std::mutex> lock(failure_mutex_);
  first_failure_.reset();
  failed_evaluations_ = 0;
}

void Problem::RecordFailure(int p, const std::vector<double>& full_si, const std::string& what,
                            std::optional<double> frequency_Hz, bool linear) const {
  ++failed_evaluations_;
  const std::lock_guard<std::mutex> lock(failure_mutex_);
  if (first_failure_) return;
  EvaluationFailure f;
  const auto& pt = points_[static_cast<size_t>(p)];
  f.point_id = pt.id;
  f.speed_rpm = pt.speed_rpm;
  f.frequency_Hz = frequency_Hz;
  f.what = what;
  f.linear_model = linear && config_.mode != EvalMode::Linear;
  for (const auto& fp : params_) {
    if (static_cast<size_t>(fp.index) >= full_si.size()) continue;
    f.parameters += fmt::format("{}{} = {}", f.parameters.empty() ? "" : ", ", fp.name,
                                UserText(full_si[static_cast<size_t>(fp.index)], fp.user_unit, fp.quantity));
  }
  first_failure_ = std::move(f);
}

bool Problem::PointResiduals(const std::vector<double>& full_si, int p, double* r, bool linear,
                             const models::MultiToneState* from, models::MultiToneState* solved) const {
  models::Ttfrf t;
  try {
    t = ModelTtfrf(full_si, p, linear, from, solved);
  } catch (const std::exception& e) {
    RecordFailure(p, full_si, e.what(), std::nullopt, linear);
    return false;
  }
  const auto& pt = points_[static_cast<size_t>(p)];
  for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) {
    if (!(t.magnitude[i] > 0) || !std::isfinite(t.magnitude[i])) {
      RecordFailure(p, full_si, fmt::format("TTFRF magnitude {:g}", t.magnitude[i]), pt.frequency_Hz[i], linear);
      return false;
    }
  }
  return PointResidualsFrom(t, p, r);
}

bool Problem::PointResidualsFrom(const models::Ttfrf& t, int p, double* r) const {
  const auto& pt = points_[static_cast<size_t>(p)];
  const ObjectiveConfig& ob = ObjectiveOf(pt);
  double* out = r + pt.offset;
  const size_t n = pt.frequency_Hz.size();
  for (size_t i = 0; i < n; ++i) {
    if (!(t.magnitude[i] > 0) || !std::isfinite(t.magnitude[i])) return false;
  }
  if (ob.magnitude_db > 0) {
    const double w = std::sqrt(ob.magnitude_db);
    for (size_t i = 0; i < n; ++i) *out++ = w * pt.sqrt_coherence[i] * (20 * std::log10(t.magnitude[i]) - pt.measured_db[i]);
  }
  if (ob.phase_deg > 0) {
    const double w = std::sqrt(ob.phase_deg);
    for (size_t i = 0; i < n; ++i) *out++ = w * pt.sqrt_coherence[i] * WrapDeg(t.phase_deg[i] - pt.phase_deg[i]);
  }
  if (ob.fn > 0 || ob.zeta > 0 || ob.antiresonance_order > 0 || ob.antiresonance_depth > 0 || ob.cutoff > 0 ||
      ob.low_frequency_gain > 0) {
    const PointModal m = ModalOf(pt, t.magnitude);
    auto rel = [](const std::optional<double>& model, const std::optional<double>& test) {
      return model && test && *test != 0 ? *model / *test - 1.0 : 1.0;
    };
    if (ob.fn > 0) *out++ = std::sqrt(ob.fn) * rel(m.fn_Hz, pt.fn_test_Hz);
    if (ob.zeta > 0) *out++ = std::sqrt(ob.zeta) * rel(m.zeta, pt.zeta_test);
    if (ob.antiresonance_order > 0) *out++ = std::sqrt(ob.antiresonance_order) * rel(m.ar_order, pt.ar_order_test);
    if (ob.antiresonance_depth > 0) {
      *out++ = std::sqrt(ob.antiresonance_depth) *
               (m.ar_depth_db && pt.ar_depth_db_test ? *m.ar_depth_db - *pt.ar_depth_db_test : 20.0);
    }
    if (pt.op.clutch_open && ob.cutoff > 0) *out++ = std::sqrt(ob.cutoff) * rel(m.cutoff_Hz, pt.cutoff_test_Hz);
    if (pt.op.clutch_open && ob.low_frequency_gain > 0) {
      *out++ = std::sqrt(ob.low_frequency_gain) * (m.lf_gain_db && pt.lf_gain_db_test ? *m.lf_gain_db - *pt.lf_gain_db_test : 20.0);
    }
  }
  return true;
}

bool Problem::LinearResiduals(const double* u, double* r) const {
  const std::vector<double> full = FullParams(u);
  for (int p = 0; p < static_cast<int>(points_.size()); ++p) {
    if (!PointResiduals(full, p, r, /*linear=*/true)) return false;
  }
  RegularizationResiduals(u, r);
  return true;
}

void Problem::RegularizationResiduals(const double* u, double* r) const {
  double* out = r + n_data_residuals_;
  for (int j = 0; j < num_parameters(); ++j) {
    const auto& fp = params_[static_cast<size_t>(j)];
    if (fp.prior_mean_si) *out++ = (ToSi(j, u[j]) - *fp.prior_mean_si) / *fp.prior_sigma_si;
  }
  for (const auto& tg : table_groups_) {
    const auto& g = tg.knots;
    const double s = tg.scale;
    if (tg.smoothness > 0) {
      const double w = std::sqrt(tg.smoothness);
      for (size_t i = 0; i + 1 < g.size(); ++i) *out++ = w * (ToSi(g[i + 1], u[g[i + 1]]) - ToSi(g[i], u[g[i]])) / s;
    }
    if (tg.monotone) {
      for (size_t i = 0; i + 1 < g.size(); ++i) {
        *out++ = kOrderWeight * std::max(0.0, ToSi(g[i], u[g[i]]) - ToSi(g[i + 1], u[g[i + 1]])) / s;
      }
    }
  }
  for (const auto& o : knot_orders_) {
    *out++ = kOrderWeight * std::max(0.0, ToSi(o.lower_knot, u[o.lower_knot]) - ToSi(o.upper_knot, u[o.upper_knot])) / o.scale;
  }
}

double Problem::fd_step() const {
  if (config_.solver.fd_step > 0) return config_.solver.fd_step;
  return config_.mode == EvalMode::Time ? 1e-4 : 1e-6;
}

bool Problem::Residuals(const double* u, double* r, bool parallel, std::vector<models::MultiToneState>* solved) const {
  const std::vector<double> full = FullParams(u);
  const int np = static_cast<int>(points_.size());
  if (solved) solved->assign(static_cast<size_t>(np), {});
  // a failed point cancels the points not yet started; each point writes only its own block
  const bool ok = ParallelFor(static_cast<size_t>(np), parallel ? config_.solver.threads : 1, [&](size_t p) {
    return PointResiduals(full, static_cast<int>(p), r, false, nullptr, solved ? &(*solved)[p] : nullptr);
  });
  if (!ok) return false;
  RegularizationResiduals(u, r);
  return true;
}

}  // namespace ttfit::calibration
