// Headless browser runs for the report (browser.hpp).
#include "report/browser.hpp"

#include <fmt/format.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

extern char** environ;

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
  // everything the child needs is made before fork (a child of a threaded process may only
  // call async-signal-safe functions)
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  std::vector<std::string> env_text = {"HOME=" + profile.path.string()};
  for (char** e = environ; e && *e; ++e) {
    if (std::strncmp(*e, "HOME=", 5) != 0) env_text.emplace_back(*e);
  }
  std::vector<char*> cenv;
  for (auto& e : env_text) cenv.push_back(e.data());
  cenv.push_back(nullptr);
  int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1};
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0) {
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) {
      if (fd >= 0) ::close(fd);
    }
    throw std::runtime_error("cannot start the browser: no pipe");
  }
  const int devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  // the browser stays in ttfit's process group: a Ctrl-C in the terminal stops it too
  const pid_t pid = ::fork();
  if (pid < 0) {
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1], devnull}) {
      if (fd >= 0) ::close(fd);
    }
    throw std::runtime_error("cannot start the browser: fork failed");
  }
  if (pid == 0) {
    ::dup2(out_pipe[1], 1);
    ::dup2(err_pipe[1], 2);
    if (devnull >= 0) ::dup2(devnull, 0);
    ::execve(cargv[0], cargv.data(), cenv.data());
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (devnull >= 0) ::close(devnull);
  BrowserRun run;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  char buf[65536];
  int status = 0;
  bool exited = false;
  // read until the browser exits (a helper it left behind may keep the pipes open), then drain
  // what is buffered; kill it at the deadline
  for (;;) {
    if (!exited && ::waitpid(pid, &status, WNOHANG) == pid) exited = true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (!exited && left <= 0) {
      run.timed_out = true;
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      exited = true;
    }
    const int rc = ::poll(fds, 2, exited ? 0 : static_cast<int>(std::clamp<long long>(left, 1, 100)));
    bool read_any = false;
    if (rc > 0) {
      for (auto& f : fds) {
        if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const ssize_t n = ::read(f.fd, buf, sizeof buf);
        if (n > 0) {
          (&f == &fds[0] ? run.out : run.err).append(buf, static_cast<size_t>(n));
          read_any = true;
        } else {
          ::close(f.fd);
          f.fd = -1;
        }
      }
    } else if (rc < 0 && errno != EINTR) {
      break;
    }
    if (fds[0].fd < 0 && fds[1].fd < 0 && exited) break;
    if (exited && !read_any) break;  // exited and nothing more buffered
  }
  for (auto& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  if (!exited) ::waitpid(pid, &status, 0);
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
