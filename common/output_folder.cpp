#include "common/output_folder.hpp"

#include "common/provenance.hpp"

#include "common/atomic_file.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

namespace ttfit {
namespace fs = std::filesystem;

namespace {

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string Errno(const std::string& what, const fs::path& p, int err = errno) {
  return p.string() + ": " + what + ": " + std::strerror(err);
}

// Every regular file below `root`, relative, sorted.
std::vector<std::string> FilesBelow(const fs::path& root) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), root).generic_string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

constexpr const char* kLockPrefix = "ttfit-lock pid ";

std::string LockText() { return kLockPrefix + std::to_string(::getpid()) + "\n"; }

// The pid a lock file made by ttfit names ("ttfit-lock pid N\n"), "" for any other content.
std::string LockPid(int fd) {
  char buf[64] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return "";
  const std::string text(buf, static_cast<size_t>(n)), prefix = kLockPrefix;
  if (text.size() < prefix.size() + 2 || text.compare(0, prefix.size(), prefix) != 0 || text.back() != '\n') return "";
  const std::string pid = text.substr(prefix.size(), text.size() - prefix.size() - 1);
  if (pid.size() > 9 || !std::all_of(pid.begin(), pid.end(), [](char c) { return c >= '0' && c <= '9'; })) return "";
  return pid;
}

// The value of `s` when it is 1-9 decimal digits, else -1.
long Number(const std::string& s) {
  if (s.empty() || s.size() > 9) return -1;
  long v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return -1;
    v = v * 10 + (c - '0');
  }
  return v;
}

// The pid of `name` when it is exactly `prefix` followed by 1-9 digits, else 0.
pid_t PidSuffix(const std::string& name, const std::string& prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0) return 0;
  const long v = Number(name.substr(prefix.size()));
  return v > 0 ? static_cast<pid_t>(v) : 0;
}

// No process has this pid (ours counts as gone: we hold the lock, so a folder of ours is stale).
bool ProcessGone(pid_t pid) {
  if (pid <= 0) return false;
  if (pid == ::getpid()) return true;
  return ::kill(pid, 0) != 0 && errno == ESRCH;
}

bool SameFile(int fd, const fs::path& p) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::lstat(p.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

std::string ListEntries(const fs::path& dir) {
  std::vector<std::string> entries;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  std::string list;
  for (size_t i = 0; i < entries.size() && i < 4; ++i) list += (i ? ", " : "") + entries[i];
  if (entries.size() > 4) list += ", ...";
  return list;
}

// DIR holds a ttfit result: its manifest.json is a regular file (at most 1 MiB) whose "format"
// is "ttfit-output". What --force may replace.
bool IsResultFolder(const fs::path& dir) {
  std::error_code ec;
  const fs::path m = dir / "manifest.json";
  if (!fs::is_regular_file(fs::symlink_status(m, ec)) || fs::file_size(m, ec) > (1u << 20) || ec) return false;
  std::ifstream in(m);
  const auto j = nlohmann::json::parse(in, nullptr, false);
  return j.is_object() && j.contains("format") && j["format"] == "ttfit-output";
}

// A non-empty DIR that --force may not replace.
OutputFolderExists NotAResultFolder(const fs::path& dir) {
  return OutputFolderExists(dir.string() + ": holds files that are not a ttfit result (" + ListEntries(dir) +
                            "; no manifest.json of a ttfit run): --force replaces only an earlier result folder; "
                            "choose another output folder");
}

OutputFolderExists UsedFolder(const fs::path& dir) {
  if (!IsResultFolder(dir)) return NotAResultFolder(dir);  // --force would not take it either
  return OutputFolderExists(dir.string() + ": already holds results of another run (" + ListEntries(dir) +
                            "); pass --force to replace it as a whole, or choose another output folder");
}

}  // namespace

OutputFolder::OutputFolder(const std::string& dir, std::string command, bool force)
    : command_(std::move(command)), force_(force) {
  fs::path p = fs::path(dir).lexically_normal();
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();  // "out/x/" -> "out/x"
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") {
    throw std::invalid_argument(dir + ": not a folder name for results (name a new folder, e.g. --out fit_out)");
  }
  dir_ = p;
  parent_ = p.has_parent_path() ? p.parent_path() : fs::path(".");
  lock_path_ = parent_ / ("." + name + ".ttfit-lock");
  // the nearest existing folder above DIR must be a writable folder; nothing is created yet
  std::error_code ec;
  fs::path existing = parent_;
  while (!fs::exists(fs::symlink_status(existing, ec)) && existing.has_parent_path() && existing.parent_path() != existing) {
    existing = existing.parent_path();
  }
  if (!fs::exists(existing, ec)) existing = ".";
  if (!fs::is_directory(existing, ec)) {
    throw std::invalid_argument(dir_.string() + ": cannot create the output folder: " + existing.string() + " is not a folder");
  }
  if (::access(existing.c_str(), W_OK | X_OK) != 0) {
    throw std::invalid_argument(dir_.string() + ": cannot create the output folder: folder " + existing.string() +
                                " is not writable");
  }
  if (existing == parent_) Acquire();  // else at the first Staging(), when the parent is created
}

OutputFolder::~OutputFolder() {
  Discard();
  ReleaseLock();
}

void OutputFolder::Acquire() {
  std::error_code ec;
  fs::create_directories(parent_, ec);
  if (ec || !fs::is_directory(parent_)) {
    throw std::invalid_argument(dir_.string() + ": cannot create the folder " + parent_.string() + ": " +
                                (ec ? ec.message() : std::string("not a folder")));
  }
  TakeLock();
  try {
    RemoveStale();
    CheckDir();
  } catch (...) {
    ReleaseLock();
    throw;
  }
  acquired_ = true;
}

void OutputFolder::TakeLock() {
  // the lock file, complete (flocked, our pid in it) before it gets the lock name
  int mine = -1;
  fs::path mine_path;
  for (int k = 0; k < 100 && mine < 0; ++k) {
    mine_path = lock_path_.string() + "." + std::to_string(::getpid()) + "-" + std::to_string(k);
    mine = ::open(mine_path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (mine < 0 && errno != EEXIST) throw std::runtime_error(Errno("cannot create the lock file", mine_path));
  }
  if (mine < 0) throw std::runtime_error(mine_path.string() + ": cannot create the lock file (names taken)");
  const std::string text = LockText();
  if (::flock(mine, LOCK_EX | LOCK_NB) != 0 || ::pwrite(mine, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const int err = errno;
    ::close(mine);
    ::unlink(mine_path.c_str());
    throw std::runtime_error(Errno("cannot write the lock file", mine_path, err));
  }
  const auto fail = [&](const std::string& msg, bool bad_input = false) {
    ::close(mine);
    ::unlink(mine_path.c_str());
    if (bad_input) throw std::invalid_argument(msg);
    throw std::runtime_error(msg);
  };
  for (int attempt = 0; attempt < 100; ++attempt) {
    if (::link(mine_path.c_str(), lock_path_.c_str()) == 0) {
      ::unlink(mine_path.c_str());
      lock_fd_ = mine;
      own_lock_file_ = true;
      return;
    }
    if (errno != EEXIST) fail(Errno("cannot create the lock file", lock_path_));
    // the lock name exists: open it as it is (no create, no truncate, no write)
    const int fd = ::open(lock_path_.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      const int err = errno;
      if (err == ENOENT) continue;  // its holder has just finished
      if (err == ELOOP) {
        fail(lock_path_.string() + ": is a symbolic link, not a lock file; remove it or choose another output folder", true);
      }
      fail(Errno("cannot open the lock file", lock_path_, err));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      fail(lock_path_.string() + ": is not a lock file (not a regular file); remove it or choose another output folder", true);
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string pid = LockPid(fd);
      ::close(fd);
      if (err != EWOULDBLOCK) fail(Errno("cannot lock", lock_path_, err));
      ::close(mine);
      ::unlink(mine_path.c_str());
      throw OutputFolderBusy(dir_.string() + ": is being written by another run (pid " + (pid.empty() ? "?" : pid) +
                             ", lock " + lock_path_.string() + "); wait for it to finish or choose another output folder");
    }
    if (!SameFile(fd, lock_path_)) {  // replaced while we locked it: look again
      ::close(fd);
      continue;
    }
    if (!LockPid(fd).empty()) {
      // the lock of a killed run: nobody holds it and we do, so the name is ours to remove
      ::unlink(lock_path_.c_str());
      ::close(fd);
      continue;
    }
    // a file ttfit did not make: lock it as it is and leave it in place
    ::close(mine);
    ::unlink(mine_path.c_str());
    lock_fd_ = fd;
    own_lock_file_ = false;
    return;
  }
  fail(lock_path_.string() + ": cannot take the lock (it keeps changing)");
}

void OutputFolder::ReleaseLock() {
  if (lock_fd_ < 0) return;
  if (own_lock_file_ && SameFile(lock_fd_, lock_path_)) ::unlink(lock_path_.c_str());  // while still holding it
  ::close(lock_fd_);
  lock_fd_ = -1;
  own_lock_file_ = false;
}

void OutputFolder::RemoveStale() const {
  // folders of killed runs on this DIR: we hold the lock, so no other writer of DIR is alive;
  // only our exact names, only directories, only when their process is gone
  const std::string name = dir_.filename().string();
  const std::string lock_name = lock_path_.filename().string();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent_, ec)) {
    const std::string n = e.path().filename().string();
    const fs::file_status st = fs::symlink_status(e.path(), ec);
    pid_t pid = PidSuffix(n, name + ".staging-");
    if (!pid) pid = PidSuffix(n, name + ".replaced-");
    if (pid) {
      if (fs::is_directory(st) && ProcessGone(pid)) fs::remove_all(e.path(), ec);
      continue;
    }
    // a private lock file of a run killed before it named it (".NAME.ttfit-lock.PID-K")
    if (n.compare(0, lock_name.size() + 1, lock_name + ".") != 0 || !fs::is_regular_file(st)) continue;
    const std::string rest = n.substr(lock_name.size() + 1);
    const size_t dash = rest.find('-');
    if (dash == std::string::npos || Number(rest.substr(dash + 1)) < 0) continue;
    const pid_t owner = PidSuffix(rest.substr(0, dash), "");
    if (!owner || owner == ::getpid() || !ProcessGone(owner)) continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    if (!LockPid(fd).empty()) ::unlink(e.path().c_str());  // made by ttfit (its text)
    ::close(fd);
  }
}

void OutputFolder::CheckDir() const {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir_, ec);
  if (!fs::exists(st) && !fs::is_symlink(st)) return;
  if (fs::is_symlink(st)) {
    throw OutputFolderExists(dir_.string() + ": is a symbolic link; name the folder itself (results are renamed into "
                             "place, which would replace the link)");
  }
  if (!fs::is_directory(st)) throw OutputFolderExists(dir_.string() + ": exists and is not a folder");
  if (fs::is_empty(dir_, ec)) return;
  if (!force_) throw UsedFolder(dir_);
  // --force replaces an earlier result folder, never a folder of the user's own files (a
  // project folder, the datasets) named by mistake
  if (!IsResultFolder(dir_)) throw NotAResultFolder(dir_);
}

const fs::path& OutputFolder::Staging() {
  if (!acquired_) Acquire();
  if (!staging_.empty()) return staging_;
  staging_ = parent_ / (dir_.filename().string() + ".staging-" + std::to_string(::getpid()));
  std::error_code ec;
  if (fs::is_directory(fs::symlink_status(staging_, ec))) fs::remove_all(staging_, ec);  // ours (we hold the lock)
  ec.clear();
  if (published_) {
    // the next version starts from the last published one (its manifest is rewritten)
    fs::copy(dir_, staging_, fs::copy_options::recursive, ec);
    if (!ec) fs::remove(staging_ / "manifest.json", ec);
  } else {
    fs::create_directory(staging_, ec);
  }
  if (ec) {
    const fs::path s = staging_;
    Discard();
    throw std::runtime_error(s.string() + ": cannot create the staging folder: " + ec.message());
  }
  return staging_;
}

void OutputFolder::AddInputs(const std::vector<std::string>& paths) {
  inputs_.insert(inputs_.end(), paths.begin(), paths.end());
}

std::string ManifestJson(const std::string& command, const std::string& status, const std::vector<std::string>& files,
                         const std::vector<std::string>& inputs) {
  std::string m = "{\n  \"format\": \"ttfit-output\",\n  \"command\": " + JsonString(command) +
                  ",\n  \"status\": " + JsonString(status) + ",\n  \"files\": [";
  for (size_t i = 0; i < files.size(); ++i) m += (i ? ", " : "") + JsonString(files[i]);
  std::vector<std::string> all = InvocationFiles();
  all.insert(all.end(), inputs.begin(), inputs.end());
  return m + "],\n  \"provenance\": " + ProvenanceJson(all, "  ") + "\n}\n";
}

void OutputFolder::Publish(const std::string& status) {
  const fs::path staging = Staging();
  WriteFileAtomically((staging / "manifest.json").string(), ManifestJson(command_, status, FilesBelow(staging), inputs_));
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir_, ec);
  // which DIR this run may replace: with --force any folder; else only the version it published
  const auto ours = [this](const fs::path& p) {
    struct stat s {};
    return published_ && ::lstat(p.c_str(), &s) == 0 && s.st_dev == published_dev_ && s.st_ino == published_ino_;
  };
  if (!force_ && !ours(dir_)) {
    // never replaces a folder with files: NOREPLACE, or rename(2), which replaces only an empty folder
    int rc = ::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir_.c_str(), RENAME_NOREPLACE);
    if (rc != 0 && published_ && errno == EEXIST) {
      throw OutputFolderExists(dir_.string() + ": was replaced by another folder during the run; "
                               "its files are kept, choose another output folder");
    }
    if (rc != 0 && (errno == EEXIST || errno == EINVAL || errno == ENOSYS || errno == ENOTSUP)) {
      rc = ::rename(staging.c_str(), dir_.c_str());  // replaces DIR only while it is an empty folder
    }
    if (rc != 0) {
      if (errno == ENOTEMPTY || errno == EEXIST) throw UsedFolder(dir_);
      if (errno == ENOTDIR || errno == EISDIR) throw OutputFolderExists(dir_.string() + ": exists and is not a folder");
      throw std::runtime_error(Errno("cannot rename the staging folder into place", dir_));
    }
  } else if (!fs::exists(st) && !fs::is_symlink(st)) {
    if (::rename(staging.c_str(), dir_.c_str()) != 0) throw std::runtime_error(Errno("cannot rename the staging folder into place", dir_));
  } else {
    if (!fs::is_directory(st)) throw OutputFolderExists(dir_.string() + ": exists and is not a folder");
    // --force, checked again: a DIR that filled with other files during the run is kept
    if (!ours(dir_) && !fs::is_empty(dir_, ec) && !IsResultFolder(dir_)) throw NotAResultFolder(dir_);
    // swap names: DIR is the old version or the new one at every moment
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(staging, ec);  // now the previous version (ours, or the one --force replaces)
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      const fs::path replaced = dir_.string() + ".replaced-" + std::to_string(::getpid());
      if (::rename(dir_.c_str(), replaced.c_str()) != 0) throw std::runtime_error(Errno("cannot move aside", dir_));
      if (::rename(staging.c_str(), dir_.c_str()) != 0) {
        const std::string msg = Errno("cannot rename the staging folder into place", dir_);
        ::rename(replaced.c_str(), dir_.c_str());
        throw std::runtime_error(msg);
      }
      fs::remove_all(replaced, ec);
    } else {
      throw std::runtime_error(Errno("cannot rename the staging folder into place", dir_));
    }
  }
  struct stat s {};
  if (::lstat(dir_.c_str(), &s) == 0) {
    published_dev_ = s.st_dev;
    published_ino_ = s.st_ino;
  }
  staging_.clear();
  published_ = true;
}

void OutputFolder::Discard() {
  if (staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  staging_.clear();
}

}  // namespace ttfit
