// Anchor translation unit of the ttfit_estimation library (its sub-modules add the rest).
namespace ttfit::estimation {
const char* Version() { return "0.1.0"; }
}  // namespace ttfit::estimation
