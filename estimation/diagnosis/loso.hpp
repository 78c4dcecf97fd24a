// Leave-one-speed-out prediction (docs/diagnosis.md "Leave one speed out"): how well a fitted
// model predicts an operating speed it was not fitted on. For each test speed, the CALIB is
// refitted (linear, warm-started from the fitted values) without the points at that speed, and
// its data residuals there are evaluated. A free parameter informed by those points alone (a
// table knot at that speed) cannot be fitted without them: it is held in the refit and then
// predicted from its neighbours, linearly in the table's abscissa (extrapolated linearly from the
// two nearest beyond the ends, within its bounds). A table that follows the noise at every speed
// predicts each speed from the others no better than a model without it; an effect with a law
// over speed predicts what it was not shown; one that changes from speed to speed without a law
// (Table 5.4's CPA damping) is real and still not predicted: diagnosis reports this as a score.
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"

#include <functional>
#include <string>
#include <vector>

namespace ttfit::diagnosis {

struct SpeedPrediction {
  double speed_rpm = 0;
  std::vector<std::string> points;  // the points at that speed (left out together)
  std::vector<std::string> held;    // parameters predicted from their neighbours
  double rss = 0;                   // data residuals' sum of squares at those points
  double rms_db = 0;                // their magnitude error, rms over their fitted tones
};

struct LeaveOneSpeedOut {
  std::vector<SpeedPrediction> speeds;
  double rss = 0;          // over every speed
  double rms_db = 0;       // over every left-out tone
  int refits = 0;
  std::string failure;     // why there is no prediction (one line); empty = computed
  bool ok() const { return failure.empty(); }
};

// `config` (its `initial:` values and initial_from are ignored: the fit starts from `fitted`, a
// model holding the fitted values) over `dataset`, `jobs` refits at a time. Needs two or more
// speeds. Never throws for a refit that fails: `failure` says which speed and why.
// `should_stop` (may be empty) is polled before each refit and by its solver; when it answers
// true, the result is a failure "interrupted".
LeaveOneSpeedOut ComputeLeaveOneSpeedOut(const calibration::CalibConfig& config, const models::Model& fitted,
                                         const data::Dataset& dataset, int jobs,
                                         const std::function<bool()>& should_stop = {});

}  // namespace ttfit::diagnosis
