// ttfit report DIR [--out FILE]: the HTML report of a fit, compare or diagnose output folder
// (docs/report.md), and its figures as SVG files through a headless browser when one is found.
// Parses the arguments, calls report::BuildReport and writes the files atomically. No physics.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/atomic_file.hpp"
#include "report/browser.hpp"
#include "report/report.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

namespace ttfit::cli {
namespace {

namespace fs = std::filesystem;

struct ReportArgs {
  std::string dir;
  std::string out;      // "" = DIR/report.html
  std::string browser;  // "" = found on PATH
  bool no_svg = false;
  bool quiet = false;
};

// The figures as DIR_figures/<id>.svg beside the report, written into a staging folder that then
// replaces the old one as a whole (a failed export leaves the previous figures or none).
int ExportSvgs(const std::string& browser, const fs::path& html, size_t figures, bool quiet) {
  const std::string dom = report::DumpDom(browser, html.string(), "svg");
  const auto svgs = report::ExtractSvgs(dom);  // throws when the page reported errors
  if (dom.find("data-ttfit-ready=\"1\"") == std::string::npos || svgs.size() != figures) {
    throw std::runtime_error(fmt::format("{}: the page exported {} of its {} figures", browser, svgs.size(), figures));
  }
  const fs::path dir = html.parent_path() / (html.stem().string() + "_figures");
  const fs::path staging = dir.string() + fmt::format(".staging-{}", ::getpid());
  std::error_code ec;
  fs::remove_all(staging, ec);
  try {
    fs::create_directories(staging);
    for (const auto& [id, svg] : svgs) WriteFileAtomically((staging / (id + ".svg")).string(), svg);
    fs::remove_all(dir, ec);  // the old set goes only when the new one is whole
    fs::rename(staging, dir);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  if (!quiet) std::fputs(fmt::format("{} figures as SVG in {}/\n", svgs.size(), dir.string()).c_str(), stdout);
  return static_cast<int>(svgs.size());
}

int RunReport(const ReportArgs& a) {
  const fs::path out = a.out.empty() ? fs::path(a.dir) / "report.html" : fs::path(a.out);
  CheckOutputFile("--out", out.string(), {".html", ".htm"}, false);
  // a browser asked for by name must exist before any work
  const std::optional<std::string> browser = a.no_svg ? std::nullopt : report::FindBrowser(a.browser);
  // a batch: each job's own report beside its results first, so the batch page links them
  const fs::path jobs = fs::path(a.dir) / "jobs";
  std::error_code ec;
  if (fs::is_regular_file(fs::path(a.dir) / "batch.json", ec) && fs::is_directory(jobs, ec)) {
    int made = 0;
    for (const auto& e : fs::directory_iterator(jobs)) {
      if (!e.is_directory() || !fs::is_regular_file(e.path() / "fit.json", ec)) continue;  // failed jobs have none
      WriteFileAtomically((e.path() / "report.html").string(), report::BuildReport(e.path().string()));
      ++made;
    }
    if (!a.quiet) std::fputs(fmt::format("report: {} job reports in {}/<id>/report.html\n", made, jobs.string()).c_str(), stdout);
  }
  const std::string html = report::BuildReport(a.dir);
  WriteFileAtomically(out.string(), html);
  if (!a.quiet) std::fputs(fmt::format("report: {} ({:.1f} MB): open it in a browser\n", out.string(), html.size() / 1e6).c_str(), stdout);
  if (a.no_svg) return kExitOk;
  if (!browser) {
    std::fputs("ttfit report: note: no SVG figures: no headless browser found (install Debian's chromium, or pass "
               "--browser PATH)\n",
               stderr);
    return kExitOk;
  }
  try {
    ExportSvgs(*browser, out, report::FigureCount(html), a.quiet);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "ttfit report: error: the report is written, but its SVG figures are not: %s\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}

const RegisterCommand reg("report",
                          "One self-contained HTML report (interactive charts, offline) of a fit, compare, diagnose or "
                          "batch output folder; its figures as SVG",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<ReportArgs>();
                            sub.add_option("dir", o->dir, "Output folder of ttfit fit, compare, diagnose or batch")
                                ->required()
                                ->check(CLI::ExistingDirectory);
                            sub.add_option("--out", o->out, "The report file (.html); default DIR/report.html");
                            sub.add_option("--browser", o->browser,
                                           "Headless browser for the SVG figures (default: $TTFIT_BROWSER, else chromium "
                                           "on PATH)");
                            sub.add_flag("--no-svg", o->no_svg, "Write the HTML report only, no SVG figures");
                            sub.add_flag("--quiet", o->quiet, "Print nothing but errors");
                            return [o] { return RunReport(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
