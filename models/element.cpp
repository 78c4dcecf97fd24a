#include "models/element.hpp"

#include <cmath>

namespace ttfit::models {

void ElementTangent::Resize(int ndof, int nz) {
  K.setZero(ndof, ndof);
  C.setZero(ndof, ndof);
  M.setZero(ndof, ndof);
  Kz.setZero(ndof, nz);
  Zp.setZero(nz, ndof);
  Zv.setZero(nz, ndof);
  Zz.setZero(nz, nz);
}

void Element::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  const int n = num_local();
  const int nz = NumStates();
  t.Resize(n, nz);
  ElementState x = s;
  LocalVector fp(n), fm(n), zp(nz), zm(nz);
  auto column = [&](LocalVector& v, int j, double scale, LocalMatrix& dfd, LocalMatrix& dzd, bool negate) {
    const double h = 1e-7 * std::max(1.0, std::abs(v[j])) * scale;
    const double v0 = v[j];
    fp.setZero(); fm.setZero(); zp.setZero(); zm.setZero();
    v[j] = v0 + h;
    AddForces(x, fp, zp);
    v[j] = v0 - h;
    AddForces(x, fm, zm);
    v[j] = v0;
    for (int i = 0; i < n; ++i) dfd(i, j) = (negate ? -1.0 : 1.0) * (fp[i] - fm[i]) / (2 * h);
    for (int i = 0; i < nz; ++i) dzd(i, j) = (zp[i] - zm[i]) / (2 * h);
  };
  for (int j = 0; j < n; ++j) column(x.phi, j, 1.0, t.K, t.Zp, true);
  for (int j = 0; j < n; ++j) column(x.w, j, 1.0, t.C, t.Zv, true);
  for (int j = 0; j < nz; ++j) column(x.z, j, 1.0, t.Kz, t.Zz, true);
}

void Element::Linearize(const ElementState& s, const LinearizationContext&, ElementTangent& t) const {
  ComputeTangent(s, t);
  if (HasMass()) AddMass(s, t.M);
}

double Element::CarriedTorque(const ElementState& s) const {
  LocalVector f = LocalVector::Zero(num_local());
  LocalVector zd = LocalVector::Zero(NumStates());
  AddForces(s, f, zd);
  return num_ports() >= 2 ? f[1] : -f[0];
}

}  // namespace ttfit::models
