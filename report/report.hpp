// The report of an output folder (docs/report.md): one self-contained HTML file with
// interactive charts (the charting library is inlined, nothing is fetched when it is opened)
// for what `ttfit fit`, `ttfit compare` and `ttfit diagnose` wrote:
//
//   std::string html = report::BuildReport("out/one_stage_td_locked");
//   WriteFileAtomically("out/one_stage_td_locked/report.html", html);
//
// The report layer reads result files only (manifest.json, fit.json, compare.json,
// diagnosis.json, history.json): it knows no models and computes no physics. Tables are written
// as HTML with each number's full value in a data-value attribute (what the page shows is
// rounded); charts are Plotly figures built here and drawn by report.js. The same folder gives
// the same bytes, apart from the one line that dates the report (id "report-date").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ttfit::report {

struct ReportOptions {
  std::string date;          // the date line's date; "" = now (UTC)
  std::string source_label;  // how the folder is named in the report ("" = the path given)
};

// Reads DIR and returns the report's HTML. Throws std::invalid_argument naming the file (and the
// key) when DIR is not a ttfit output folder of a kind with a report, or a file is missing or does
// not parse; std::runtime_error when this ttfit was built without the charting library.
std::string BuildReport(const std::string& dir, const ReportOptions& options = {});

// The charting library compiled into ttfit ("" when built without it) and its name and version.
std::string_view ChartLibrary();
std::string ChartLibraryName();

// How many figures a report's HTML holds (its div.chart elements).
size_t FigureCount(const std::string& html);

// The figures a page opened with "#svg" exported (report.js writes one element per figure with
// the figure's id and its SVG as a data URL): (id, SVG text) in page order. Reads the DOM text a
// headless browser dumped; throws std::runtime_error when the page reported errors instead.
std::vector<std::pair<std::string, std::string>> ExtractSvgs(const std::string& dom);

}  // namespace ttfit::report
