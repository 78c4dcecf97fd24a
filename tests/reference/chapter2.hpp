// Chapter 2's fixed-point tuning ratio of a planetary TVA (the dissertation's eq. 2.12),
// F = 1 / (1 + (J_tva / G^2) / J1), G the gear ratio between the dyno inertia J1 and the
// absorber's carrier J3 from the network's constraint map; header-only, shared by the chapter-2
// test and the regression suite (benchmarks/regression.cpp).
#pragma once

#include "models/assembly.hpp"
#include "models/model_loader.hpp"

#include <stdexcept>
#include <string>

namespace ttfit::reference {

inline double PtvaFixedPointRatio(const models::Model& m) {
  const models::Assembly a(*m.network, m.parameters.values(), {});
  const auto j1 = m.network->FindNode("J1"), j3 = m.network->FindNode("J3");
  if (!j1 || !j3) throw std::runtime_error(m.network->source_file + ": a planetary TVA model needs nodes J1 and J3");
  int col = -1;
  for (int c = 0; c < a.nq(); ++c) {
    if (a.T()(*j3, c) != 0.0) col = c;
  }
  if (col < 0) throw std::runtime_error(m.network->source_file + ": J3 does not move");
  const double G = a.T()(*j1, col) / a.T()(*j3, col);
  return 1.0 / (1.0 + (m.parameters.Get("J4.inertia") / (G * G)) / m.parameters.Get("J1.inertia"));
}

}  // namespace ttfit::reference
