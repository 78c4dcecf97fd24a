// A headless browser for the report (Debian's chromium): the figures' SVG export of
// `ttfit report` and the report's browser tests. Every run has a fresh, temporary profile and
// no network (no proxy is reachable, every host name fails to resolve), so a page that tried to
// fetch anything would fail in the test rather than work by chance.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace ttfit::report {

// The browser to use: `requested` when given (a path or a name on PATH), else $TTFIT_BROWSER,
// else the first of chromium, chromium-browser, google-chrome on PATH; nullopt when none is.
// Throws std::invalid_argument when `requested` is given and is not an executable.
std::optional<std::string> FindBrowser(const std::string& requested = "");

struct BrowserRun {
  int exit_code = 0;
  bool timed_out = false;
  std::string out, err;  // what the browser printed
};

// Runs the browser headless on `file` (a local HTML file; `fragment` is appended as "#...")
// with `args` after the fixed ones, killing it after `timeout_s`. Throws std::runtime_error when
// the browser cannot be started.
BrowserRun RunHeadless(const std::string& browser, const std::string& file, const std::string& fragment,
                       const std::vector<std::string>& args, double timeout_s = 120);

// The page's DOM after its scripts ran (--dump-dom, with virtual time so promises settle), and
// a screenshot of the page `width` x `height` pixels into `png`. Throw std::runtime_error with
// the browser's last message when it fails or times out.
std::string DumpDom(const std::string& browser, const std::string& file, const std::string& fragment = "",
                    int width = 1400, int height = 1000);
void Screenshot(const std::string& browser, const std::string& file, const std::string& png, int width, int height);

}  // namespace ttfit::report
