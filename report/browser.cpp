// Headless browser runs for the report (browser.hpp).
#include "report/browser.hpp"

#include <fmt/format.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace ttfit::report {
namespace {

namespace fs = std::filesystem;

bool Executable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

std::optional<std::string> OnPath(const std::string& name) {
  if (name.find('/') != std::string::npos) return Executable(name) ? std::optional<std::string>(name) : std::nullopt;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    const size_t end = dirs.find(':', start);
    const std::string d = dirs.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!d.empty() && Executable(fs::path(d) / name)) return (fs::path(d) / name).string();
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return std::nullopt;
}

// A temporary folder removed when this goes out of scope.
struct TempDir {
  fs::path path;
  TempDir() {
    std::string t = (fs::temp_directory_path() / "ttfit-browser-XXXXXX").string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("cannot create a temporary browser profile: " + std::string(std::strerror(errno)));
    path = t;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string LastLine(const std::string& s) {
  std::string t = s;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  const size_t nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

std::optional<std::string> FindBrowser(const std::string& requested) {
  if (!requested.empty()) {
    auto found = OnPath(requested);
    if (!found) throw std::invalid_argument(fmt::format("--browser: {}: not an executable (nor a program on PATH)", requested));
    return found;
  }
  if (const char* env = std::getenv("TTFIT_BROWSER"); env && *env) {
    if (auto found = OnPath(env)) return found;
  }
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (auto found = OnPath(name)) return found;
  }
  return std::nullopt;
}

BrowserRun RunHeadless(const std::string& browser, const std::string& file, const std::string& fragment,
                       const std::vector<std::string>& args, double timeout_s) {
  TempDir profile;
  const std::string url = "file://" + fs::absolute(file).lexically_normal().string() + (fragment.empty() ? "" : "#" + fragment);
  std::vector<std::string> argv = {browser,
                                   "--headless",
                                   "--no-sandbox",  // as root in CI; the page is our own file
                                   "--disable-gpu",
                                   "--no-first-run",
                                   "--no-default-browser-check",
                                   "--disable-extensions",
                                   "--disable-background-networking",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--disable-default-apps",
                                   "--disable-dev-shm-usage",
                                   "--mute-audio",
                                   "--proxy-server=127.0.0.1:9",
                                   "--proxy-bypass-list=<-loopback>",
                                   "--host-resolver-rules=MAP * ~NOTFOUND",
                                   "--user-data-dir=" + profile.path.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back(url);
  int out_pipe[2], err_pipe[2];
  if (::pipe(out_pipe) != 0 || ::pipe(err_pipe) != 0) throw std::runtime_error("cannot start the browser: no pipe");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot start the browser: fork failed");
  if (pid == 0) {
    ::setpgid(0, 0);  // its own process group: a timeout kills the browser's helpers too
    ::dup2(out_pipe[1], 1);
    ::dup2(err_pipe[1], 2);
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, 0);
    ::setenv("HOME", profile.path.c_str(), 1);
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(argv[0].c_str(), cargv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  BrowserRun run;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  char buf[65536];
  while (open_fds > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      run.timed_out = true;
      ::kill(-pid, SIGKILL);
      break;
    }
    const int rc = ::poll(fds, 2, static_cast<int>(std::min<long long>(left, 1000)));
    if (rc < 0 && errno != EINTR) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? run.out : run.err).append(buf, static_cast<size_t>(n));
      } else {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::kill(-pid, SIGKILL);  // helpers left behind by the browser
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (run.exit_code == 127 && run.out.empty()) throw std::runtime_error(browser + ": cannot be started");
  return run;
}

std::string DumpDom(const std::string& browser, const std::string& file, const std::string& fragment, int width, int height) {
  const BrowserRun r = RunHeadless(browser, file, fragment,
                                   {fmt::format("--window-size={},{}", width, height), "--virtual-time-budget=60000",
                                    "--run-all-compositor-stages-before-draw", "--dump-dom"});
  if (r.timed_out) throw std::runtime_error(browser + ": timed out loading " + file);
  if (r.exit_code != 0 || r.out.find("<body") == std::string::npos) {
    throw std::runtime_error(fmt::format("{}: failed on {} (exit {}): {}", browser, file, r.exit_code, LastLine(r.err)));
  }
  return r.out;
}

void Screenshot(const std::string& browser, const std::string& file, const std::string& png, int width, int height) {
  std::error_code ec;
  fs::remove(png, ec);
  const BrowserRun r = RunHeadless(browser, file, "",
                                   {fmt::format("--window-size={},{}", width, height), "--virtual-time-budget=60000",
                                    "--run-all-compositor-stages-before-draw", "--hide-scrollbars",
                                    "--screenshot=" + fs::absolute(png).string()});
  if (r.timed_out) throw std::runtime_error(browser + ": timed out taking a screenshot of " + file);
  if (!fs::is_regular_file(png, ec) || fs::file_size(png, ec) == 0) {
    throw std::runtime_error(fmt::format("{}: no screenshot of {} (exit {}): {}", browser, file, r.exit_code, LastLine(r.err)));
  }
}

}  // namespace ttfit::report
