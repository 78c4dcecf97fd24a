// Chapter 2 of the dissertation: the 2-DOF dynamometer, the traditional TVA (appendix A.1)
// and the sun/ring planetary TVA (appendix A.2 state space), checked against closed forms
// and against the appendix's own state-space matrices.
//
//   tau -> [J1] --K12,C12-- [J2]                      (2-DOF)
//   tau -> [J1] --K12,C12-- [J2],  [J1] --K13,C13-- [J3]       (traditional TVA)
//   tau -> [J1 = carrier] --K12,C12-- [J2];  carrier -planetary- sun/ring [J3] --K34,C34-- [J4]
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include "tests/reference/chapter2.hpp"

#include <gtest/gtest.h>

#include <complex>
#include <random>

namespace ttfit::models {
namespace {

using cd = std::complex<double>;
const std::string kConfigs = std::string(TTFIT_SOURCE_DIR) + "/configs/models/";

std::vector<double> Freqs200() { return LinearFrequencies(0.25, 60.0, 200); }

// H = C (jw I - A)^-1 B for a single-input single-output system.
std::vector<cd> Frf(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                    const std::vector<double>& f) {
  std::vector<cd> out;
  for (double x : f) {
    Eigen::MatrixXcd M = -A.cast<cd>();
    M.diagonal().array() += cd(0, 2 * kPi * x);
    out.push_back((C.cast<cd>() * M.partialPivLu().solve(B.cast<cd>()))(0));
  }
  return out;
}

double MaxRelError(const std::vector<cd>& a, const std::vector<cd>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]) / std::abs(b[i]));
  return e;
}

std::vector<cd> ModelTtfrf(const Model& m, const std::vector<double>& f) {
  const Assembly a(*m.network, m.parameters.values(), {});
  return ComputeTtfrf(a, f).value;
}

TEST(Dyno2Dof, NaturalFrequencyMatchesClosedForm) {
  const Model m = LoadModel(kConfigs + "dyno_2dof.yaml");
  const double K = 1295.7, J1 = 0.07, J2 = 1.37, C = 0.18;
  const Assembly a(*m.network, m.parameters.values(), {});
  const auto modes = ComputeModes(ComputeStateSpace(a));
  ASSERT_EQ(modes.size(), 2u);
  EXPECT_EQ(modes[0].kind, "rigid");
  const double wn = std::sqrt(K * (J1 + J2) / (J1 * J2));
  // Damped eigenvalues give |lambda| = wn exactly for a 2-DOF chain (one elastic mode).
  EXPECT_NEAR(modes[1].fn_Hz / (wn / (2 * kPi)), 1.0, 1e-6);
  EXPECT_NEAR(modes[1].fn_Hz, 22.2, 0.05);  // the text's ~22 Hz
  const double zeta = C / 2.0 * std::sqrt((J1 + J2) / (K * J1 * J2));
  EXPECT_NEAR(modes[1].zeta / zeta, 1.0, 1e-6);
}

TEST(Dyno2Dof, QuasiStaticTransmissibilityIsInertiaRatio) {
  const Model m = LoadModel(kConfigs + "dyno_2dof.yaml");
  const std::vector<double> f = {0.01};
  const auto t = ModelTtfrf(m, f);
  // At w -> 0 the pair accelerates rigidly: shaft torque = J2/(J1+J2) tau (+ O(w^2)).
  EXPECT_NEAR(std::abs(t[0]), 1.37 / (0.07 + 1.37), 1e-6);
}

// Appendix A.1: the 6-state traditional TVA.
struct TvaValues {
  double J1, J2, J3, K12, C12, K13, C13;
};
void AppendixTva(const TvaValues& v, Eigen::MatrixXd& A, Eigen::VectorXd& B, Eigen::RowVectorXd& C) {
  A.setZero(6, 6);
  A(0, 3) = A(1, 4) = A(2, 5) = 1;
  A.row(3) << (-v.K12 - v.K13) / v.J1, v.K12 / v.J1, v.K13 / v.J1, (-v.C12 - v.C13) / v.J1, v.C12 / v.J1, v.C13 / v.J1;
  A.row(4) << v.K12 / v.J2, -v.K12 / v.J2, 0, v.C12 / v.J2, -v.C12 / v.J2, 0;
  A.row(5) << v.K13 / v.J3, 0, -v.K13 / v.J3, v.C13 / v.J3, 0, -v.C13 / v.J3;
  B.setZero(6);
  B[3] = 1 / v.J1;
  C.setZero(6);
  C << v.K12, -v.K12, 0, v.C12, -v.C12, 0;
}

void SetTva(Model& m, const TvaValues& v) {
  m.parameters.Set("J1.inertia", v.J1);
  m.parameters.Set("J2.inertia", v.J2);
  m.parameters.Set("J3.inertia", v.J3);
  m.parameters.Set("shaft.stiffness", v.K12);
  m.parameters.Set("shaft.damping", v.C12);
  m.parameters.Set("tva.stiffness", v.K13);
  m.parameters.Set("tva.damping", v.C13);
}

TEST(TraditionalTva, MatchesAppendixStateSpace) {
  Model m = LoadModel(kConfigs + "tva_traditional.yaml");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.2, 5.0);
  std::vector<TvaValues> cases = {{0.07, 1.37, 0.0802, 1295.7, 0.48, 456, 2}};
  for (int i = 0; i < 5; ++i) {
    cases.push_back({0.07 * u(rng), 1.37 * u(rng), 0.05 * u(rng), 1295.7 * u(rng), 0.5 * u(rng), 400 * u(rng), 1.0 * u(rng)});
  }
  const auto f = Freqs200();
  for (const auto& v : cases) {
    SetTva(m, v);
    Eigen::MatrixXd A;
    Eigen::VectorXd B;
    Eigen::RowVectorXd C;
    AppendixTva(v, A, B, C);
    EXPECT_LT(MaxRelError(ModelTtfrf(m, f), Frf(A, B, C, f)), 1e-9);
  }
}

// Appendix A.2: the 8-state pTVA formulation with J1eq = J1 + J3/G^2 and J3eq = J3 + J1 G^2.
struct PtvaValues {
  double J1, J2, J3, J4, K12, C12, K34, C34, G;
};
void AppendixPtva(const PtvaValues& v, Eigen::MatrixXd& A, Eigen::VectorXd& B, Eigen::RowVectorXd& C) {
  const double J1eq = v.J1 + v.J3 / (v.G * v.G), J3eq = v.J3 + v.J1 * v.G * v.G, G = v.G;
  A.setZero(8, 8);
  for (int i = 0; i < 4; ++i) A(i, i + 4) = 1;
  A.row(4) << -v.K12 / J1eq, v.K12 / J1eq, -v.K34 / (G * J1eq), v.K34 / (G * J1eq), -v.C12 / J1eq, v.C12 / J1eq,
      -v.C34 / (G * J1eq), v.C34 / (G * J1eq);
  A.row(5) << v.K12 / v.J2, -v.K12 / v.J2, 0, 0, v.C12 / v.J2, -v.C12 / v.J2, 0, 0;
  A.row(6) << -v.K12 * G / J3eq, v.K12 * G / J3eq, -v.K34 / J3eq, v.K34 / J3eq, -v.C12 * G / J3eq, v.C12 * G / J3eq,
      -v.C34 / J3eq, v.C34 / J3eq;
  A.row(7) << 0, 0, v.K34 / v.J4, -v.K34 / v.J4, 0, 0, v.C34 / v.J4, -v.C34 / v.J4;
  B.setZero(8);
  B[4] = 1 / J1eq;
  B[6] = G / J3eq;
  C.setZero(8);
  C << v.K12, -v.K12, 0, 0, v.C12, -v.C12, 0, 0;
}

// Sets the pTVA model's values; G comes from the tooth counts (sun_teeth, ring_teeth).
void SetPtva(Model& m, const PtvaValues& v, bool sun, double zs, double zr) {
  m.parameters.Set("J1.inertia", v.J1);
  m.parameters.Set("J2.inertia", v.J2);
  m.parameters.Set("J3.inertia", v.J3);
  m.parameters.Set("J4.inertia", v.J4);
  m.parameters.Set("shaft.stiffness", v.K12);
  m.parameters.Set("shaft.damping", v.C12);
  m.parameters.Set("rubber.stiffness", v.K34);
  m.parameters.Set("rubber.damping", v.C34);
  m.parameters.Set("gears.sun_teeth", zs);
  m.parameters.Set("gears.ring_teeth", zr);
  (void)sun;
}

TEST(PlanetaryTva, MatchesAppendixStateSpaceForTable22AndRandomValues) {
  const auto f = Freqs200();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.3, 3.0);
  for (bool sun : {true, false}) {
    Model m = LoadModel(kConfigs + (sun ? "ptva_sun.yaml" : "ptva_ring.yaml"));
    std::vector<std::tuple<PtvaValues, double, double>> cases;
    const double G0 = sun ? 39.0 / 120.0 : 81.0 / 120.0;
    cases.push_back({sun ? PtvaValues{0.07, 1.37, 0.002073, 0.008476, 1295.7, 0.480, 47.39, 0.2, G0}
                         : PtvaValues{0.07, 1.37, 0.004735, 0.008476, 1295.7, 1.58, 99, 0.3, G0},
                     39, 81});
    for (int i = 0; i < 5; ++i) {
      const double zs = std::floor(20 + 30 * u(rng)), zr = zs + std::floor(10 + 30 * u(rng));
      const double G = sun ? zs / (zs + zr) : zr / (zs + zr);
      cases.push_back({PtvaValues{0.07 * u(rng), 1.37 * u(rng), 0.003 * u(rng), 0.008 * u(rng), 1300 * u(rng),
                                  0.5 * u(rng), 60 * u(rng), 0.2 * u(rng), G},
                       zs, zr});
    }
    for (const auto& [v, zs, zr] : cases) {
      SetPtva(m, v, sun, zs, zr);
      Eigen::MatrixXd A;
      Eigen::VectorXd B;
      Eigen::RowVectorXd C;
      AppendixPtva(v, A, B, C);
      EXPECT_LT(MaxRelError(ModelTtfrf(m, f), Frf(A, B, C, f)), 1e-9) << (sun ? "sun" : "ring") << " G=" << v.G;
    }
  }
}

// Eqs. 2.9-2.10: seen from J1 the gear set divides the absorber's inertia, stiffness and
// damping by G^2 and adds J3/G^2 to J1; so the pTVA is exactly a traditional TVA with the
// reflected values, whose own frequency sqrt(K34/J4) does not depend on G.
TEST(PlanetaryTva, ReflectedInertiaAndAbsorberFrequencyFollowEq29To210) {
  const auto f = Freqs200();
  for (bool sun : {true, false}) {
    const Model p = LoadModel(kConfigs + (sun ? "ptva_sun.yaml" : "ptva_ring.yaml"));
    const double G = sun ? 39.0 / 120.0 : 81.0 / 120.0;
    const auto& ps = p.parameters;
    const double J1 = ps.Get("J1.inertia"), J3 = ps.Get("J3.inertia"), J4 = ps.Get("J4.inertia");
    const double K34 = ps.Get("rubber.stiffness"), C34 = ps.Get("rubber.damping");
    // The reduced mass matrix holds J3 + G^2 J1 = G^2 (J1 + J3/G^2) on the gear coordinate.
    const Assembly a(*p.network, ps.values(), {});
    const int j3 = *p.network->FindNode("J3");
    const Eigen::VectorXd t3 = a.T().row(j3).transpose();
    const int col = static_cast<int>(std::distance(t3.data(), std::max_element(t3.data(), t3.data() + t3.size())));
    EXPECT_NEAR(a.constant_mass()(col, col), J3 + G * G * J1, 1e-15);
    const int j1 = *p.network->FindNode("J1");
    EXPECT_NEAR(a.T()(j1, col) / a.T()(j3, col), G, 1e-15);

    Model t = LoadModel(kConfigs + "tva_traditional.yaml");
    SetTva(t, {J1 + J3 / (G * G), ps.Get("J2.inertia"), J4 / (G * G), ps.Get("shaft.stiffness"), ps.Get("shaft.damping"),
               K34 / (G * G), C34 / (G * G)});
    EXPECT_LT(MaxRelError(ModelTtfrf(p, f), ModelTtfrf(t, f)), 1e-9);
    EXPECT_NEAR(std::sqrt((K34 / (G * G)) / (J4 / (G * G))), std::sqrt(K34 / J4), 1e-12);
  }
}

// Eq. 2.12: fixed-point tuning ratio F = 1 / (1 + (J_tva/G^2)/J1) from the configs.
TEST(PlanetaryTva, FixedPointTuningRatioEq212) {
  for (auto [file, expected] : {std::pair{"ptva_sun.yaml", 0.466}, std::pair{"ptva_ring.yaml", 0.790}}) {
    EXPECT_NEAR(reference::PtvaFixedPointRatio(LoadModel(kConfigs + file)), expected, 5e-4) << file;
  }
}

TEST(FrequencyResponse, HessenbergPathEqualsDirectSolve) {
  const Model m = LoadModel(kConfigs + "ptva_ring.yaml");
  const Assembly a(*m.network, m.parameters.values(), {});
  const StateSpace ss = ComputeStateSpace(a);
  const auto f = Freqs200();
  const Eigen::MatrixXcd h1 = ComputeFrequencyResponse(ss, f), h2 = ComputeFrequencyResponseDirect(ss, f);
  EXPECT_LT((h1 - h2).cwiseAbs().maxCoeff() / h2.cwiseAbs().maxCoeff(), 1e-11);
}

}  // namespace
}  // namespace ttfit::models
