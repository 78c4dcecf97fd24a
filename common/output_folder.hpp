// Result folders that never mix runs (every command that writes a folder: fit, and compare,
// diagnose, batch). An OutputFolder
//   - locks DIR.lock (flock, next to DIR) for as long as it lives: a second writer to the same DIR
//     is refused with OutputFolderBusy ("... is being written by another run (pid N)");
//   - refuses a DIR that already holds files (another run's results) with OutputFolderExists
//     unless `force`, which replaces DIR as a whole (no file of the old run survives) when the
//     first version is published, so the old results stay until the new ones are ready;
//   - builds each version of DIR in a staging folder next to it (DIR.staging-PID, same
//     filesystem) and publishes it by rename (an atomic exchange with the previous version), with
//     DIR/manifest.json written last: {"format": "ttfit-output", "command", "status", "files"};
//     a later version starts from the previous one's files, so a run can publish a first stage
//     ("linear stage only") and later the complete folder ("complete");
//   - removes its staging folder when destroyed unpublished (an error, an interrupt), and
//     removes stale DIR.staging-* / DIR.replaced-* folders of killed runs when it starts.
// Use: OutputFolder f(dir, "fit", force); write into f.Staging(); f.Publish("complete").
// Not thread-safe; one object per DIR and process.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace ttfit {

// DIR holds files of another run and `force` is false (bad input: exit 2 in the CLI).
class OutputFolderExists : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Another process holds DIR.lock.
class OutputFolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputFolder {
 public:
  // Creates DIR's parent folder if needed, takes the lock, checks DIR. Throws OutputFolderBusy,
  // OutputFolderExists, or std::runtime_error (I/O, naming the path).
  OutputFolder(const std::string& dir, std::string command, bool force);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // The folder to write the next version into: created on first use after construction or a
  // Publish, holding the files of the last published version (not its manifest).
  const std::filesystem::path& Staging();
  // Writes staging/manifest.json (status, every file below it) and makes the staging folder DIR
  // (replacing the previous version, or with `force` the old DIR, atomically where the
  // filesystem can exchange names, else by two renames).
  void Publish(const std::string& status);
  // Removes the unpublished staging folder (also done by the destructor).
  void Discard();

  const std::filesystem::path& dir() const { return dir_; }
  bool published() const { return published_; }

 private:
  std::filesystem::path dir_, lock_path_, staging_;
  std::string command_;
  bool force_ = false, published_ = false;
  int lock_fd_ = -1;
};

}  // namespace ttfit
