// The effect catalog: one line per effect (its factory is defined in its own file here).
#include "estimation/diagnosis/effect.hpp"

namespace ttfit::diagnosis {

std::unique_ptr<Effect> MakeAddedInertia();
std::unique_ptr<Effect> MakeViscousDamping();
std::unique_ptr<Effect> MakeSpeedFriction();
std::unique_ptr<Effect> MakeSpeedStiffness();
std::unique_ptr<Effect> MakeCoulombFriction();
std::unique_ptr<Effect> MakeCpaDamping();
std::unique_ptr<Effect> MakeCpaFriction();
std::unique_ptr<Effect> MakeSpeedController();
std::unique_ptr<Effect> MakeFlowInertia();
std::unique_ptr<Effect> MakeConverterCurves();
std::unique_ptr<Effect> MakeRigDof();
std::unique_ptr<Effect> MakeStiffeningLaw();
std::unique_ptr<Effect> MakeStickingCoils();
std::unique_ptr<Effect> MakeLash();

const std::vector<std::unique_ptr<Effect>>& EffectCatalog() {
  static const std::vector<std::unique_ptr<Effect>> catalog = [] {
    std::vector<std::unique_ptr<Effect>> c;
    c.push_back(MakeAddedInertia());
    c.push_back(MakeViscousDamping());
    c.push_back(MakeSpeedFriction());
    c.push_back(MakeSpeedStiffness());
    c.push_back(MakeStiffeningLaw());
    c.push_back(MakeStickingCoils());
    c.push_back(MakeCoulombFriction());
    c.push_back(MakeCpaDamping());
    c.push_back(MakeCpaFriction());
    c.push_back(MakeSpeedController());
    c.push_back(MakeFlowInertia());
    c.push_back(MakeConverterCurves());
    c.push_back(MakeRigDof());
    c.push_back(MakeLash());
    return c;
  }();
  return catalog;
}

}  // namespace ttfit::diagnosis
