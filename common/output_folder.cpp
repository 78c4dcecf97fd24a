#include "common/output_folder.hpp"

#include "common/atomic_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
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

std::string Errno(const std::string& what, const fs::path& p) {
  return p.string() + ": " + what + ": " + std::strerror(errno);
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
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error(parent.string() + ": cannot create the folder: " + ec.message());
  lock_path_ = parent / (name + ".lock");
  // flock on DIR.lock; the holder unlinks it when done, so after locking, check that the path
  // still names the file we locked (else another run has finished and removed it: retry)
  for (int attempt = 0; attempt < 100 && lock_fd_ < 0; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error(Errno("cannot open the lock file", lock_path_));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char buf[32] = {};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      if (err != EWOULDBLOCK) {
        errno = err;
        throw std::runtime_error(Errno("cannot lock", lock_path_));
      }
      std::string pid = n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("?");
      pid.erase(std::remove_if(pid.begin(), pid.end(), [](char c) { return c == '\n' || c == ' '; }), pid.end());
      throw OutputFolderBusy(dir_.string() + ": is being written by another run (pid " + (pid.empty() ? "?" : pid) +
                             ", lock " + lock_path_.string() + "); wait for it to finish or choose another output folder");
    }
    struct stat a {}, b {};
    if (::fstat(fd, &a) == 0 && ::stat(lock_path_.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino) {
      lock_fd_ = fd;
    } else {
      ::close(fd);
    }
  }
  if (lock_fd_ < 0) throw std::runtime_error(lock_path_.string() + ": cannot take the lock (it keeps changing)");
  try {
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(lock_fd_, 0) != 0 || ::pwrite(lock_fd_, pid.data(), pid.size(), 0) < 0) {
      throw std::runtime_error(Errno("cannot write the lock file", lock_path_));
    }
    // staging and replaced folders of runs that were killed: nobody holds the lock, so they are stale
    for (const auto& e : fs::directory_iterator(parent)) {
      const std::string n = e.path().filename().string();
      if (n.rfind(name + ".staging-", 0) == 0 || n.rfind(name + ".replaced-", 0) == 0) fs::remove_all(e.path());
    }
    if (fs::exists(dir_) || fs::is_symlink(dir_)) {
      if (!fs::is_directory(dir_)) throw OutputFolderExists(dir_.string() + ": exists and is not a folder");
      std::vector<std::string> entries;
      for (const auto& e : fs::directory_iterator(dir_)) entries.push_back(e.path().filename().string());
      std::sort(entries.begin(), entries.end());
      if (!entries.empty() && !force_) {
        std::string list;
        for (size_t i = 0; i < entries.size() && i < 4; ++i) list += (i ? ", " : "") + entries[i];
        if (entries.size() > 4) list += ", ...";
        throw OutputFolderExists(dir_.string() + ": already holds results of another run (" + list +
                                 "); pass --force to replace it as a whole, or choose another output folder");
      }
    }
  } catch (...) {
    ::unlink(lock_path_.c_str());
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw;
  }
}

OutputFolder::~OutputFolder() {
  Discard();
  if (lock_fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // while still holding it (see the constructor's check)
    ::close(lock_fd_);
  }
}

const fs::path& OutputFolder::Staging() {
  if (!staging_.empty()) return staging_;
  const fs::path parent = dir_.has_parent_path() ? dir_.parent_path() : fs::path(".");
  staging_ = parent / (dir_.filename().string() + ".staging-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging_, ec);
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

void OutputFolder::Publish(const std::string& status) {
  const fs::path staging = Staging();
  std::string m = "{\n  \"format\": \"ttfit-output\",\n  \"command\": " + JsonString(command_) +
                  ",\n  \"status\": " + JsonString(status) + ",\n  \"files\": [";
  const auto files = FilesBelow(staging);
  for (size_t i = 0; i < files.size(); ++i) m += (i ? ", " : "") + JsonString(files[i]);
  m += "]\n}\n";
  WriteFileAtomically((staging / "manifest.json").string(), m);
  if (fs::exists(dir_) || fs::is_symlink(dir_)) {
    // swap names: DIR is the old version or the new one at every moment
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
      std::error_code ec;
      fs::remove_all(staging, ec);  // now the previous version
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      const fs::path replaced = dir_.string() + ".replaced-" + std::to_string(::getpid());
      if (::rename(dir_.c_str(), replaced.c_str()) != 0) throw std::runtime_error(Errno("cannot move aside", dir_));
      if (::rename(staging.c_str(), dir_.c_str()) != 0) {
        const std::string msg = Errno("cannot rename the staging folder into place", dir_);
        ::rename(replaced.c_str(), dir_.c_str());
        throw std::runtime_error(msg);
      }
      std::error_code ec;
      fs::remove_all(replaced, ec);
    } else {
      throw std::runtime_error(Errno("cannot rename the staging folder into place", dir_));
    }
  } else if (::rename(staging.c_str(), dir_.c_str()) != 0) {
    throw std::runtime_error(Errno("cannot rename the staging folder into place", dir_));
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
