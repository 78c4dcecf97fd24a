#include "estimation/modal/spline.hpp"

#include <algorithm>
#include <cmath>

namespace ttfit::modal {

NaturalCubicSpline::NaturalCubicSpline(std::span<const double> x, std::span<const double> y)
    : x_(x.begin(), x.end()), y_(y.begin(), y.end()), m_(x.size(), 0.0) {
  const std::size_t n = x_.size();
  if (n < 3) return;  // a line: all second derivatives zero
  // Tridiagonal system for the interior second derivatives (Thomas algorithm), M_0 = M_n-1 = 0.
  std::vector<double> a(n, 0.0), b(n, 0.0), c(n, 0.0), d(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = x_[i] - x_[i - 1], h1 = x_[i + 1] - x_[i];
    a[i] = h0 / 6.0;
    b[i] = (h0 + h1) / 3.0;
    c[i] = h1 / 6.0;
    d[i] = (y_[i + 1] - y_[i]) / h1 - (y_[i] - y_[i - 1]) / h0;
  }
  for (std::size_t i = 2; i + 1 < n; ++i) {
    const double w = a[i] / b[i - 1];
    b[i] -= w * c[i - 1];
    d[i] -= w * d[i - 1];
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    m_[i] = (d[i] - c[i] * m_[i + 1]) / b[i];
    if (i == 1) break;
  }
}

std::size_t NaturalCubicSpline::Segment(double x) const {
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  std::size_t i = it == x_.begin() ? 0 : static_cast<std::size_t>(it - x_.begin()) - 1;
  return std::min(i, x_.size() - 2);
}

double NaturalCubicSpline::operator()(double x) const {
  const std::size_t i = Segment(x);
  const double h = x_[i + 1] - x_[i];
  const double A = (x_[i + 1] - x) / h, B = (x - x_[i]) / h;
  return A * y_[i] + B * y_[i + 1] +
         ((A * A * A - A) * m_[i] + (B * B * B - B) * m_[i + 1]) * h * h / 6.0;
}

double NaturalCubicSpline::Derivative(double x) const {
  const std::size_t i = Segment(x);
  const double h = x_[i + 1] - x_[i];
  const double A = (x_[i + 1] - x) / h, B = (x - x_[i]) / h;
  return (y_[i + 1] - y_[i]) / h - (3 * A * A - 1) / 6.0 * h * m_[i] +
         (3 * B * B - 1) / 6.0 * h * m_[i + 1];
}

double NaturalCubicSpline::Extremum(double a, double b, bool find_max) const {
  double best_x = a, best_v = (*this)(a);
  auto consider = [&](double x) {
    if (x < a || x > b) return;
    const double v = (*this)(x);
    if (find_max ? v > best_v : v < best_v) {
      best_v = v;
      best_x = x;
    }
  };
  consider(b);
  const std::size_t i0 = Segment(a), i1 = Segment(b);
  for (std::size_t i = i0; i <= i1; ++i) {
    consider(x_[i]);
    consider(x_[i + 1]);
    // S'(t) on the segment, t = x - x_i:  S' = p + q t + r t^2
    const double h = x_[i + 1] - x_[i];
    const double p = (y_[i + 1] - y_[i]) / h - h * (2 * m_[i] + m_[i + 1]) / 6.0;
    const double q = m_[i];
    const double r = (m_[i + 1] - m_[i]) / (2 * h);
    if (std::abs(r) < 1e-300 * (1 + std::abs(q))) {
      if (q != 0) consider(x_[i] - p / q);
      continue;
    }
    const double disc = q * q - 4 * r * p;
    if (disc < 0) continue;
    const double sq = std::sqrt(disc);
    // numerically stable quadratic roots
    const double qq = -0.5 * (q + (q >= 0 ? sq : -sq));
    if (qq != 0) consider(x_[i] + p / qq);
    consider(x_[i] + qq / r);
  }
  return best_x;
}

CrossingSearch FindCrossing(const NaturalCubicSpline& s, double x0, int dir, double level,
                            double extremum_value, bool is_peak) {
  // g > 0 on the extremum's side of the level
  auto g = [&](double x) { return is_peak ? s(x) - level : level - s(x); };
  const double guard = std::abs(extremum_value) * 1e-9;
  auto beyond = [&](double v) {
    return is_peak ? v > extremum_value + guard : v < extremum_value - guard;
  };
  const auto knots = s.knots();
  const double end = dir > 0 ? knots.back() : knots.front();
  constexpr int kSub = 32;  // sub-samples per knot interval to bracket the crossing
  double xa = x0;
  while (dir > 0 ? xa < end : xa > end) {
    // next knot strictly beyond xa
    double xb;
    if (dir > 0) {
      xb = *std::upper_bound(knots.begin(), knots.end(), xa);
    } else {
      auto it = std::lower_bound(knots.begin(), knots.end(), xa);
      xb = *(it - 1);
    }
    double prev_x = xa;
    for (int k = 1; k <= kSub; ++k) {
      const double x = xa + (xb - xa) * k / kSub;
      const double v = s(x);
      if (beyond(v)) return {CrossingKind::NotSeparated, x};
      if (g(x) <= 0) {
        double lo = prev_x, hi = x;  // g(lo) > 0 >= g(hi)
        for (int it = 0; it < 100 && std::abs(hi - lo) > 1e-13 * (1 + std::abs(hi)); ++it) {
          const double mid = 0.5 * (lo + hi);
          (g(mid) > 0 ? lo : hi) = mid;
        }
        return {CrossingKind::Found, 0.5 * (lo + hi)};
      }
      prev_x = x;
    }
    xa = xb;
  }
  return {CrossingKind::OutsideData, end};
}

}  // namespace ttfit::modal
