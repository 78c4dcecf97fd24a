// The report's static assets, embedded into the binary at build time with the assembler's
// .incbin (paths from CMake: report/assets/report.js and report.css, and the charting library
// that scripts/setup installs with npm from third_party/plotly/package-lock.json). CMake passes
// each file's SHA-256 as a definition, so a changed asset recompiles this file (also through
// ccache, which cannot see .incbin).
#include "report/assets.hpp"

#include "report/report.hpp"

#include <string>

#define TTFIT_INCBIN(name, path)                                 \
  asm(".section .rodata\n"                                       \
      ".global " #name "_start\n"                                \
      ".balign 16\n" #name "_start:\n"                           \
      ".incbin \"" path "\"\n"                                   \
      ".global " #name "_end\n" #name "_end:\n"                  \
      ".byte 0\n"                                                \
      ".previous\n");                                            \
  extern "C" const char name##_start[];                          \
  extern "C" const char name##_end[];

TTFIT_INCBIN(ttfit_report_js, TTFIT_REPORT_JS)
TTFIT_INCBIN(ttfit_report_css, TTFIT_REPORT_CSS)
#ifdef TTFIT_CHART_JS
TTFIT_INCBIN(ttfit_chart_js, TTFIT_CHART_JS)
#endif

namespace ttfit::report {

std::string_view ReportJs() { return {ttfit_report_js_start, static_cast<size_t>(ttfit_report_js_end - ttfit_report_js_start)}; }
std::string_view ReportCss() {
  return {ttfit_report_css_start, static_cast<size_t>(ttfit_report_css_end - ttfit_report_css_start)};
}
std::string_view ChartLibrary() {
#ifdef TTFIT_CHART_JS
  return {ttfit_chart_js_start, static_cast<size_t>(ttfit_chart_js_end - ttfit_chart_js_start)};
#else
  return {};
#endif
}
std::string ChartLibraryName() {
#ifdef TTFIT_CHART_VERSION
  return "Plotly.js " TTFIT_CHART_VERSION " (cartesian bundle)";
#else
  return "";
#endif
}

}  // namespace ttfit::report
