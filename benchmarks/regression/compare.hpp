// The regression suite's comparison of a run's figures with the committed baseline
// (benchmarks/regression/baseline.json, docs/regression.md). Header-only: the suite's program
// (benchmarks/regression.cpp) and its unit test share it.
//
// A run and a baseline are {"format": "ttfit-regression", "cases": [{"id", "figures": {name:
// value}, "seconds"}]}. Each figure is compared by its kind, from its name:
//   *_rank            the rank of a true hidden effect: any rise is a lost rank (fails);
//   *_holds           a property that holds (1) or not (0), e.g. a control campaign's "no false
//                     finding": a 1 that becomes anything else is broken (fails);
//   *_pct, *_db       accuracy figures (magnitudes of errors): worse when the run's value exceeds
//                     the baseline's by more than max(relative x |baseline|, the kind's floor);
//   anything else     printed with its change, never fails.
// Time is printed as the run's seconds over the baseline's (a ratio; never a failure).
#pragma once

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace ttfit::regression {

struct Tolerance {
  double relative = 0.10;     // 10 % of the baseline's value
  double floor_pct = 0.10;    // percentage points, for *_pct figures
  double floor_db = 0.005;    // dB, for *_db figures
};

struct Change {
  std::string id, figure;
  double baseline = NAN, run = NAN;
  std::string verdict;        // "ok", "better", "WORSE", "LOST RANK", "BROKEN", "new", "missing"
  bool fails = false;
};

inline bool EndsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// Every figure of every case in `run` against `baseline` (cases the run did not include are
// not compared: the reduced suite runs a subset).
inline std::vector<Change> Compare(const nlohmann::json& baseline, const nlohmann::json& run, const Tolerance& tol = {}) {
  std::vector<Change> out;
  for (const auto& c : run.at("cases")) {
    const std::string id = c.at("id");
    const nlohmann::json* b = nullptr;
    for (const auto& bc : baseline.at("cases")) {
      if (bc.at("id") == id) b = &bc;
    }
    for (const auto& [name, value] : c.at("figures").items()) {
      Change ch;
      ch.id = id;
      ch.figure = name;
      ch.run = value.is_number() ? value.get<double>() : NAN;
      if (!b || !b->at("figures").contains(name) || !(*b)["figures"][name].is_number()) {
        ch.verdict = "new";
        out.push_back(ch);
        continue;
      }
      ch.baseline = (*b)["figures"][name].get<double>();
      if (EndsWith(name, "_rank")) {
        const bool lost = !(ch.run <= ch.baseline);  // NaN (the effect not found at all) is lost too
        ch.verdict = lost ? "LOST RANK" : (ch.run < ch.baseline ? "better" : "ok");
        ch.fails = lost;
      } else if (EndsWith(name, "_holds")) {
        const bool broken = ch.baseline == 1 && !(ch.run == 1);
        ch.verdict = broken ? "BROKEN" : (ch.run == 1 && ch.baseline != 1 ? "better" : "ok");
        ch.fails = broken;
      } else if (EndsWith(name, "_pct") || EndsWith(name, "_db")) {
        const double floor = EndsWith(name, "_pct") ? tol.floor_pct : tol.floor_db;
        const double allowed = std::max(tol.relative * std::abs(ch.baseline), floor);
        const bool worse = !(std::abs(ch.run) <= std::abs(ch.baseline) + allowed);
        ch.verdict = worse ? "WORSE" : (std::abs(ch.run) < std::abs(ch.baseline) - allowed ? "better" : "ok");
        ch.fails = worse;
      } else {
        ch.verdict = "ok";
      }
      out.push_back(ch);
    }
    if (b) {
      for (const auto& [name, value] : (*b)["figures"].items()) {
        if (!c.at("figures").contains(name)) {
          Change ch;
          ch.id = id;
          ch.figure = name;
          ch.baseline = value.is_number() ? value.get<double>() : NAN;
          ch.verdict = "missing";
          // a true effect that is no longer ranked at all, a property no longer checked
          ch.fails = EndsWith(name, "_rank") || (EndsWith(name, "_holds") && ch.baseline == 1);
          out.push_back(ch);
        }
      }
    }
  }
  return out;
}

// The table the suite prints: one line per figure, then one per case with its time ratio.
inline std::string FormatChanges(const std::vector<Change>& changes, const nlohmann::json& baseline, const nlohmann::json& run) {
  std::string s = fmt::format("{:<50} {:<34} {:>12} {:>12} {:>10}  {}\n", "case", "figure", "baseline", "run", "change", "verdict");
  for (const Change& c : changes) {
    const std::string delta = std::isfinite(c.run) && std::isfinite(c.baseline) ? fmt::format("{:+.3g}", c.run - c.baseline) : "";
    s += fmt::format("{:<50} {:<34} {:>12.5g} {:>12.5g} {:>10}  {}\n", c.id, c.figure, c.baseline, c.run, delta, c.verdict);
  }
  s += fmt::format("\n{:<50} {:>10} {:>10} {:>8}\n", "case", "base s", "run s", "ratio");
  for (const auto& c : run.at("cases")) {
    double base = NAN;
    for (const auto& bc : baseline.at("cases")) {
      if (bc.at("id") == c.at("id") && bc.contains("seconds")) base = bc["seconds"].get<double>();
    }
    const double t = c.value("seconds", NAN);
    s += fmt::format("{:<50} {:>10.2f} {:>10.2f} {:>8}\n", c.at("id").get<std::string>(), base, t,
                     std::isfinite(base) && base > 0 ? fmt::format("{:.2f}x", t / base) : "");
  }
  return s;
}

}  // namespace ttfit::regression
