#include "models/element_builder.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>

namespace ttfit::models {

double ScalarOrTable::Evaluate(const double* p, double xq) const {
  if (!is_table) return p[scalar_index];
  const size_t n = x.size();
  if (n == 1 || xq <= x.front()) return p[y_indices.front()];
  if (xq >= x.back()) return p[y_indices.back()];
  const auto it = std::upper_bound(x.begin(), x.end(), xq);
  const size_t i = static_cast<size_t>(it - x.begin()) - 1;
  const double u = (xq - x[i]) / (x[i + 1] - x[i]);
  return (1 - u) * p[y_indices[i]] + u * p[y_indices[i + 1]];
}

double ScalarOrTable::Slope(const double* p, double xq) const {
  if (!is_table || x.size() < 2 || xq <= x.front() || xq >= x.back()) return 0.0;
  const auto it = std::upper_bound(x.begin(), x.end(), xq);
  const size_t i = static_cast<size_t>(it - x.begin()) - 1;
  return (p[y_indices[i + 1]] - p[y_indices[i]]) / (x[i + 1] - x[i]);
}

int ElementBuilder::Node(const std::string& key) const {
  const ConfigNode c = spec_.Child(key);
  return lookup_(c, c.Scalar());
}

std::vector<int> ElementBuilder::Nodes(const std::string& key, size_t count) const {
  const ConfigNode c = spec_.Child(key);
  const auto items = c.Items();
  if (items.size() != count) c.Fail(fmt::format("expected {} node names, got {}", count, items.size()));
  std::vector<int> out;
  for (const auto& it : items) out.push_back(lookup_(it, it.Scalar()));
  if (count == 2 && out[0] == out[1]) c.Fail("an element cannot connect a node to itself");
  return out;
}

ParameterInfo ElementBuilder::Info(const std::string& sub_path, Quantity q, Sign sign, const ConfigNode& where,
                                   const std::string& unit, ValueLocation location) const {
  ParameterInfo info;
  info.location = std::move(location);
  info.path = name_ + "." + sub_path;
  info.quantity = q;
  info.user_unit = unit;
  info.source = fmt::format("{}:{}", where.file(), where.line());
  info.positive = sign == Sign::Positive;
  info.non_negative = sign == Sign::NonNegative;
  return info;
}

static void CheckSign(const ConfigNode& where, double v, Sign sign) {
  if (sign == Sign::Positive && !(v > 0)) where.Fail(fmt::format("must be > 0 (got {})", where.Scalar()));
  if (sign == Sign::NonNegative && v < 0) where.Fail(fmt::format("must be >= 0 (got {})", where.Scalar()));
}

int ElementBuilder::Parameter(const std::string& key, Quantity q, Sign sign) {
  const ConfigNode c = spec_.Child(key);
  const double v = c.AsQuantity(q);
  CheckSign(c, v, sign);
  return params_.Add(Info(key, q, sign, c, UnitOf(c.Scalar()), c.ScalarLocation()), v);
}

int ElementBuilder::Parameter(const std::string& key, Quantity q, Sign sign, double default_si) {
  if (spec_.Has(key)) return Parameter(key, q, sign);
  return params_.Add(Info(key, q, sign, spec_, "", spec_.DefaultLocation(key)), default_si);
}

int ElementBuilder::DerivedParameter(const std::string& sub_path, Quantity q, Sign sign, double value_si,
                                     const std::string& user_unit, const ConfigNode& where) {
  return params_.Add(Info(sub_path, q, sign, where, user_unit, ValueLocation{}), value_si);
}

int ElementBuilder::ParameterAt(const std::string& sub_path, Quantity q, Sign sign, double value_si,
                                const ValueLocation& location, const ConfigNode& where) {
  return params_.Add(Info(sub_path, q, sign, where, location.unit, location), value_si);
}

ScalarOrTable ElementBuilder::ParameterOrTable(const std::string& key, Quantity q, Sign sign, const std::string& x_key,
                                               Quantity xq) {
  ScalarOrTable out;
  const ConfigNode c = spec_.Child(key);
  if (c.IsScalar()) {
    out.scalar_index = Parameter(key, q, sign);
    return out;
  }
  c.CheckKeys({"table"});
  const ConfigNode t = c.Child("table");
  t.CheckKeys({x_key, key, "values"});
  const std::string ykey = t.Has(key) ? key : "values";
  const ConfigNode xs = t.Child(x_key);
  const ConfigNode ys = t.Child(ykey);
  out.is_table = true;
  out.x = xs.QuantityList(xq);
  const std::vector<double> y = ys.QuantityList(q);
  if (out.x.empty()) xs.Fail("a table needs at least one knot");
  if (out.x.size() != y.size()) {
    ys.Fail(fmt::format("table has {} {} values but {} {} values", out.x.size(), x_key, y.size(), ykey));
  }
  for (size_t i = 1; i < out.x.size(); ++i) {
    if (!(out.x[i] > out.x[i - 1])) xs.Fail(fmt::format("table abscissae must increase strictly (item {})", i));
  }
  std::string unit;
  if (ys.IsScalar()) {
    const std::string s = ys.Scalar();
    unit = UnitOf(s.substr(s.find(']') == std::string::npos ? 0 : s.find(']') + 1));
  } else if (ys.IsMap()) {
    unit = ys.String("unit", "");
  } else if (!ys.Items().empty() && ys.Items()[0].IsScalar()) {
    unit = UnitOf(ys.Items()[0].Scalar());
  }
  for (size_t i = 0; i < y.size(); ++i) {
    if ((sign == Sign::Positive && !(y[i] > 0)) || (sign == Sign::NonNegative && y[i] < 0)) {
      ys.Fail(fmt::format("table value {} (item {}) must be {}", y[i], i, sign == Sign::Positive ? "> 0" : ">= 0"));
    }
    ParameterInfo info = Info(fmt::format("{}[{}]", key, i), q, sign, ys, unit, ys.ListItemLocation(i));
    if (xq == Quantity::AngularSpeed) info.table_x = out.x[i];  // a knot of a table against speed
    out.y_indices.push_back(params_.Add(std::move(info), y[i]));
  }
  return out;
}

Stiffening ElementBuilder::OptionalStiffening() {
  Stiffening out;
  const auto law = spec_.Optional("stiffening");
  if (!law) return out;
  law->CheckKeys({"a", "ref_speed"});
  const ConfigNode a = law->Child("a");
  const double av = a.AsQuantity(Quantity::Dimensionless);
  CheckSign(a, av, Sign::NonNegative);
  const ConfigNode ref = law->Child("ref_speed");
  const double rv = ref.AsQuantity(Quantity::AngularSpeed);
  CheckSign(ref, rv, Sign::Positive);
  out.a = ParameterAt("stiffening.a", Quantity::Dimensionless, Sign::NonNegative, av, a.ScalarLocation(), a);
  out.ref = ParameterAt("stiffening.ref_speed", Quantity::AngularSpeed, Sign::Positive, rv, ref.ScalarLocation(), ref);
  return out;
}

}  // namespace ttfit::models
