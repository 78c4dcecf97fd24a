// Result folders that never mix runs (every command that writes a folder). An OutputFolder
//   - locks DIR for as long as it lives through the lock file `.NAME.ttfit-lock` beside DIR
//     (NAME = DIR's name; a hidden name no user file has): a second writer to the same DIR is
//     refused with OutputFolderBusy ("... is being written by another run (pid N)"). The lock
//     file is made whole under a private name (`.NAME.ttfit-lock.PID-K`, O_EXCL, flocked,
//     "ttfit-lock pid N\n" written) and then hard-linked to the lock name, which never replaces
//     an existing file. If the lock name exists already, it is opened read-only (never created,
//     truncated or written) and flocked: held -> busy (the pid is shown only when the file is in
//     the format above, nothing of a foreign file is echoed); not held and in the format above
//     -> the lock of a killed run, removed while flocked and made anew; any other file -> used
//     as the lock as it is and never removed. Only a lock file this object made is unlinked,
//     while it is still flocked, so the name always belongs to its holder;
//   - refuses a DIR that already holds files (another run's results) with OutputFolderExists
//     unless `force`, which replaces DIR as a whole (no file of the old run survives) when the
//     first version is published, so the old results stay until the new ones are ready. `force`
//     replaces only a result folder (its manifest.json says "ttfit-output"): a folder of other
//     files (a project folder, the datasets, named by mistake) is refused, `force` or not. Without
//     `force` the first version is published by a rename that never replaces DIR (renameat2
//     RENAME_NOREPLACE, or rename(2) onto DIR only while DIR is an empty folder): a DIR that
//     appears or fills during the run is refused with OutputFolderExists, never deleted; later
//     versions replace only the folder this object published (checked by inode). A DIR that is
//     not a folder (a file, a symbolic link, even to a folder) is refused, `force` or not;
//   - builds each version of DIR in a staging folder next to it (DIR.staging-PID, same
//     filesystem) and publishes it by rename (an atomic exchange with the previous version), with
//     DIR/manifest.json written last: {"format": "ttfit-output", "command", "status", "files",
//     "provenance"} (provenance: version, git commit, command line, date, input hashes);
//     a later version starts from the previous one's files, so a run can publish a first stage
//     ("linear stage only") and later the complete folder ("complete");
//   - removes its staging folder when destroyed unpublished (an error, an interrupt), and, once
//     it holds the lock, removes the folders of killed runs: directories named exactly
//     NAME.staging-PID or NAME.replaced-PID (PID digits only) whose process is gone;
//   - creates nothing before it is used: when DIR's parent folder does not exist, the
//     constructor only checks that it can be created (bad input otherwise) and the parent is
//     created, locked and checked at the first Staging() or Publish().
// Use: OutputFolder f(dir, "fit", force); write into f.Staging(); f.Publish("complete").
// Not thread-safe; one object per DIR and process.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit {

// DIR holds files of another run and `force` is false (bad input: exit 2 in the CLI).
class OutputFolderExists : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Another process holds DIR's lock (exit 1 in the CLI).
class OutputFolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The text of manifest.json: {"format": "ttfit-output", "command", "status", "files",
// "provenance"} (provenance of the command line's files and `inputs`). For folders that are
// written in place rather than published whole (a batch's top folder).
std::string ManifestJson(const std::string& command, const std::string& status, const std::vector<std::string>& files,
                         const std::vector<std::string>& inputs);

class OutputFolder {
 public:
  // Checks the name; if DIR's parent folder exists, takes the lock, removes stale folders of
  // killed runs and checks DIR; else checks that the parent can be created and defers all that
  // to the first Staging(). Throws OutputFolderBusy, OutputFolderExists, std::invalid_argument
  // (a parent that is not a folder or cannot be created/written, naming the path), or
  // std::runtime_error (I/O, naming the path).
  OutputFolder(const std::string& dir, std::string command, bool force);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // The folder to write the next version into: created on first use after construction or a
  // Publish, holding the files of the last published version (not its manifest).
  const std::filesystem::path& Staging();
  // Writes staging/manifest.json (status, every file below it) and makes the staging folder DIR
  // (replacing the previous version, or with `force` the old DIR, atomically where the
  // filesystem can exchange names, else by two renames). Throws OutputFolderExists when DIR
  // holds files this run may not replace (see above); the staging folder is then kept until
  // Discard or destruction.
  void Publish(const std::string& status);
  // Removes the unpublished staging folder (also done by the destructor).
  void Discard();
  // Input files of the run (the CALIB's model, dataset, plan) hashed into manifest.json's
  // "provenance" next to the files named on the command line (common/provenance.hpp).
  void AddInputs(const std::vector<std::string>& paths);

  const std::filesystem::path& dir() const { return dir_; }
  bool published() const { return published_; }

 private:
  void Acquire();     // creates the parent, takes the lock, cleans up, checks DIR
  void TakeLock();
  void RemoveStale() const;
  void CheckDir() const;
  void ReleaseLock();

  std::filesystem::path dir_, parent_, lock_path_, staging_;
  std::string command_;
  std::vector<std::string> inputs_;
  bool force_ = false, published_ = false, acquired_ = false;
  bool own_lock_file_ = false;  // the lock file was made by this object (unlinked when done)
  int lock_fd_ = -1;
  dev_t published_dev_ = 0;     // DIR as this object published it
  ino_t published_ino_ = 0;
};

}  // namespace ttfit
