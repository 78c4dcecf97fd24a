#include "models/elements/staged_spring.hpp"

#include <fmt/core.h>

#include <cmath>

namespace ttfit::models {

StagedSpring::StagedSpring(std::string name, std::vector<int> ports, std::vector<int> stiffness, std::vector<int> knees,
                           int stop_angle, int stop_stiffness, Stiffening stiffening)
    : Element(std::move(name), std::move(ports)), k_(std::move(stiffness)), knees_(std::move(knees)),
      stop_angle_(stop_angle), stop_k_(stop_stiffness), law_(stiffening) {
  for (int i : k_) UseParameter(i);
  for (int i : knees_) UseParameter(i);
  if (stop_angle_ >= 0) UseParameter(stop_angle_);
  if (stop_k_ >= 0) UseParameter(stop_k_);
  if (law_.present()) {
    UseParameter(law_.a);
    UseParameter(law_.ref);
  }
}

double StagedSpring::Torque(const double* p, double delta) const {
  const double d = std::abs(delta);
  double T = 0, from = 0;
  for (size_t i = 0; i < k_.size(); ++i) {
    const double to = i < knees_.size() ? std::max(from, p[knees_[i]]) : INFINITY;
    T += p[k_[i]] * (std::min(d, to) - from);
    if (d <= to) break;
    from = to;
  }
  if (stop_angle_ >= 0 && d > p[stop_angle_]) T += p[stop_k_] * (d - p[stop_angle_]);
  return delta < 0 ? -T : T;
}

double StagedSpring::Slope(const double* p, double delta) const {
  const double d = std::abs(delta);
  double k = p[k_.back()];
  double from = 0;
  for (size_t i = 0; i < knees_.size(); ++i) {
    const double to = std::max(from, p[knees_[i]]);
    if (d < to) {
      k = p[k_[i]];
      break;
    }
    from = to;
  }
  if (stop_angle_ >= 0 && d >= p[stop_angle_]) k += p[stop_k_];
  return k;
}

void StagedSpring::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const double tau = Torque(s.p, s.phi[0] - s.phi[1]) * law_.Factor(s.p, 0.5 * (s.mean_w[0] + s.mean_w[1]));
  f[0] -= tau;
  f[1] += tau;
}

void StagedSpring::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  // the mean speed is a property of the operating point, not of the state: no extra term
  const double k = Slope(s.p, s.phi[0] - s.phi[1]) * law_.Factor(s.p, 0.5 * (s.mean_w[0] + s.mean_w[1]));
  t.K << k, -k, -k, k;
}

namespace {

// The items of a list key with their values in SI (for per-item error locations and units).
struct ListItems {
  std::vector<ConfigNode> nodes;
  std::vector<double> values;
};

ListItems Items(const ConfigNode& c, Quantity q) {
  ListItems out;
  out.values = c.QuantityList(q);
  if (c.IsSequence()) {
    out.nodes = c.Items();
  } else {
    out.nodes.assign(out.values.size(), c);
  }
  return out;
}

}  // namespace

void BuildStagedSpring(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const ConfigNode ks = b.spec().Child("stiffness");
  const ListItems k = Items(ks, Quantity::Stiffness);
  if (k.values.empty()) ks.Fail("a staged spring needs at least one stiffness");
  std::vector<int> k_idx, knee_idx;
  for (size_t i = 0; i < k.values.size(); ++i) {
    if (!(k.values[i] > 0)) k.nodes[i].Fail(fmt::format("must be > 0 (got {})", k.nodes[i].Scalar()));
    k_idx.push_back(b.ParameterAt(fmt::format("stiffness[{}]", i), Quantity::Stiffness, Sign::Positive, k.values[i],
                                  ks.ListItemLocation(i), k.nodes[i]));
  }
  std::vector<double> knees;
  if (k.values.size() > 1) {
    const ConfigNode kn = b.spec().Child("knees");
    const ListItems kv = Items(kn, Quantity::Angle);
    if (kv.values.size() != k.values.size() - 1) {
      kn.Fail(fmt::format("{} stiffness stages need {} knees, got {}", k.values.size(), k.values.size() - 1,
                          kv.values.size()));
    }
    for (size_t i = 0; i < kv.values.size(); ++i) {
      if (!(kv.values[i] > 0)) kv.nodes[i].Fail(fmt::format("must be > 0 (got {})", kv.nodes[i].Scalar()));
      if (i > 0 && !(kv.values[i] > kv.values[i - 1])) {
        kv.nodes[i].Fail(fmt::format("knees must increase strictly ({} is not above knee {}, {})", kv.nodes[i].Scalar(),
                                     i - 1, kv.nodes[i - 1].Scalar()));
      }
      knees.push_back(kv.values[i]);
      knee_idx.push_back(b.ParameterAt(fmt::format("knees[{}]", i), Quantity::Angle, Sign::Positive, kv.values[i],
                                       kn.ListItemLocation(i), kv.nodes[i]));
    }
  } else if (b.spec().Has("knees") && !b.spec().Child("knees").Items().empty()) {
    b.spec().Child("knees").Fail("a single-stage spring has no knees");
  }
  int stop_angle = -1, stop_k = -1;
  if (auto stop = b.spec().Optional("stop")) {
    stop->CheckKeys({"angle", "stiffness"});
    const ConfigNode a = stop->Child("angle");
    const double angle = a.AsQuantity(Quantity::Angle);
    if (!(angle > 0)) a.Fail(fmt::format("must be > 0 (got {})", a.Scalar()));
    if (!knees.empty() && !(angle > knees.back())) {
      a.Fail(fmt::format("the stop angle ({}) must lie beyond the last knee ({:.6g} deg)", a.Scalar(), knees.back() / kDegToRad));
    }
    const ConfigNode ksn = stop->Child("stiffness");
    const double kstop = ksn.AsQuantity(Quantity::Stiffness);
    if (!(kstop > 0)) ksn.Fail(fmt::format("must be > 0 (got {})", ksn.Scalar()));
    stop_angle = b.ParameterAt("stop.angle", Quantity::Angle, Sign::Positive, angle, a.ScalarLocation(), a);
    stop_k = b.ParameterAt("stop.stiffness", Quantity::Stiffness, Sign::Positive, kstop, ksn.ScalarLocation(), ksn);
  }
  const Stiffening law = b.OptionalStiffening();
  b.Emit(std::make_unique<StagedSpring>(b.name(), ports, std::move(k_idx), std::move(knee_idx), stop_angle, stop_k, law));
}

}  // namespace ttfit::models
