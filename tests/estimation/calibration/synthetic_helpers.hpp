// Measurements made from a model for the calibration tests: its linear (describing-function)
// TTFRF at given tones and operating points, a perfect measurement (coherence 1).
#pragma once

#include "estimation/data/dataset.hpp"
#include "models/network.hpp"

#include <vector>

namespace ttfit::calibration::testing {

// f0, f0 + df, ... up to f1 (inclusive within 1e-9).
std::vector<double> Tones(double f0, double f1, double df);

// One point per speed ("<speed>rpm"), no mean torque, `amplitude_Nm` per tone, at tones f.
data::Dataset PerfectDataset(const models::Model& m, const std::vector<double>& speeds_rpm, const std::vector<double>& f,
                             double amplitude_Nm = 10);

// Every point's TTFRF and phase replaced by the model's at the same tones and operating point
// (coherence and everything else kept).
data::Dataset WithModelTtfrf(data::Dataset ds, const models::Model& m);

}  // namespace ttfit::calibration::testing
