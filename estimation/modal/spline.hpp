// Natural cubic spline and the extremum / level-crossing searches the modal metrics share.
// Internal to estimation/modal (public for tests).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace ttfit::modal {

class NaturalCubicSpline {
 public:
  // x strictly increasing, x.size() == y.size() >= 2 (not re-checked here).
  NaturalCubicSpline(std::span<const double> x, std::span<const double> y);

  double operator()(double x) const;
  double Derivative(double x) const;
  std::size_t Segment(double x) const;  // i with x_i <= x < x_{i+1}, clamped
  double x_front() const { return x_.front(); }
  double x_back() const { return x_.back(); }
  std::span<const double> knots() const { return x_; }

  // Position of the max (find_max) or min of the spline over [a, b] (a <= b inside the data):
  // among a, b, the knots between and the real roots of S' in each segment.
  double Extremum(double a, double b, bool find_max) const;

 private:
  std::vector<double> x_, y_, m_;  // m_: second derivatives at the knots
};

enum class CrossingKind { Found, OutsideData, NotSeparated };
struct CrossingSearch {
  CrossingKind kind = CrossingKind::OutsideData;
  double x = 0;
};

// From x0 (an extremum) walks in direction dir (-1 / +1) until the spline crosses `level`.
// For a peak (is_peak) the level is below the peak and the walk fails with NotSeparated if
// the spline rises above `extremum_value`; for a valley the mirror image.
CrossingSearch FindCrossing(const NaturalCubicSpline& s, double x0, int dir, double level,
                            double extremum_value, bool is_peak);

}  // namespace ttfit::modal
