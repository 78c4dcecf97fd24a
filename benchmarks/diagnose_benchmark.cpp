// Diagnosis of the shipped one_stage_td_locked baseline (calibrate.yaml) over the whole effect
// catalog in linear mode, and the time-mode confirmation of the winner (the virtual test of the
// dataset's plan for the calibrated model and the winner). Goal on 2 cores: the catalog in
// under 10 s. Prints per phase the wall time, the candidates evaluated and the refits, and, as
// same-run baselines, the catalog on one job (ratio = the parallel speed-up) and with the
// CALIB's own 3 starts per candidate instead of one warm start (ratio = what the warm start
// saves).
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"

#include <chrono>
#include <cstdio>
#include <string>

namespace {

using namespace ttfit;

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Timed {
  diagnosis::Round round;
  double seconds = 0;
};

Timed Catalog(const diagnosis::Stage& s, const data::Dataset& ds, int jobs, int multistart, bool confirm) {
  diagnosis::DiagnoseOptions o;
  o.jobs = jobs;
  o.multistart = multistart;
  o.confirm = confirm;
  const auto t0 = std::chrono::steady_clock::now();
  Timed t{diagnosis::DiagnoseStage(s, ds, o), 0};
  t.seconds = Since(t0);
  return t;
}

void Print(const char* label, const Timed& t) {
  int refits = t.round.evaluated;
  for (const auto& c : t.round.candidates) refits += c.held_rss ? 1 : 0;  // the held refits
  const auto& w = t.round.winner >= 0 ? t.round.candidates[static_cast<size_t>(t.round.winner)]
                                      : t.round.candidates.front();
  std::printf("  %-46s %7.2f s  %2zu candidates, %2d fitted, %2d refits (with held variants)  winner %s on %s (dBIC %.1f)\n",
              label, t.seconds, t.round.candidates.size(), t.round.evaluated, refits,
              t.round.winner >= 0 ? w.candidate.effect.c_str() : "none", t.round.winner >= 0 ? w.candidate.target.c_str() : "-",
              t.round.winner >= 0 ? w.delta_bic : 0.0);
}

}  // namespace

int main() {
  const std::string calib = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/calibrate.yaml";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/one_stage_td_locked.h5");
  std::printf("diagnose benchmark: one_stage_td_locked baseline (calibrate.yaml), 4 points, linear mode\n");
  auto t0 = std::chrono::steady_clock::now();
  diagnosis::DiagnoseOptions o;
  const diagnosis::Stage s = diagnosis::LoadStage(calib, ds, o);
  std::printf("  %-46s %7.2f s  cost %.4g, rms %.3f dB\n", "stage fit (the CALIB, 3 starts)", Since(t0), s.figures.cost,
              s.figures.rms_db);
  const Timed two = Catalog(s, ds, 2, 1, false);
  Print("catalog, 2 jobs, 1 warm start (shipped)", two);
  const Timed one = Catalog(s, ds, 1, 1, false);
  Print("catalog, 1 job (baseline)", one);
  const Timed cold = Catalog(s, ds, 2, 3, false);
  Print("catalog, 2 jobs, 3 starts per candidate (baseline)", cold);
  std::printf("  ratio 1 job / 2 jobs: %.2f   3 starts / 1 warm start: %.2f\n", one.seconds / two.seconds,
              cold.seconds / two.seconds);
  const Timed confirmed = Catalog(s, ds, 2, 1, true);
  Print("catalog + virtual-test confirmation", confirmed);
  if (confirmed.round.winner >= 0) {
    const auto& w = confirmed.round.candidates[static_cast<size_t>(confirmed.round.winner)];
    std::printf("  confirmation (virtual tests of the calibrated model and the winner): %.2f s; time-domain cost %.4g -> %.4g\n",
                confirmed.round.confirm_seconds, w.stage_time_cost.value_or(0), w.time_cost.value_or(0));
  }
  t0 = std::chrono::steady_clock::now();
  if (confirmed.round.winner >= 0) {
    const diagnosis::Stage next = diagnosis::ApplyCandidate(
        s, confirmed.round.candidates[static_cast<size_t>(confirmed.round.winner)], ds, "/tmp/ttfit-bench-diagnose", 1, o);
    std::printf("  %-46s %7.2f s  rms %.3f -> %.3f dB\n", "apply + refit (3 starts)", Since(t0), s.figures.rms_db,
                next.figures.rms_db);
  }
  return 0;
}
