// Internal: thin RAII wrappers and checked helpers over the HDF5 C API, used by the HDF5 writer,
// reader and the MATLAB v7.3 importer. Every failure throws with a one-line message naming the
// file and object; HDF5's own error stack printing is switched off.
#pragma once

#include <mutex>

#include <hdf5.h>

#include <optional>
#include <string>
#include <vector>

namespace ttfit::data::h5 {

// Switches off HDF5's automatic error printing (once per process).
void SilenceErrors();

// Debian's HDF5 (1.10) can crash on a corrupted file's metadata (a segmentation fault in its
// metadata cache, seen with bytes zeroed or overwritten in a B-tree header), which no return
// code reports. So a user file is read by `read` once in a child process first, with its output
// discarded; a child that does not exit cleanly means the library cannot read the file safely,
// and it is refused (DataError naming the file, exit 2) without this process touching it.
// `read` may throw: that is the ordinary refusal, reported when the parent reads.
// In a process with one thread every read is checked so. With other threads running, a forked
// child may inherit a lock another thread held and never end (it has none of the threads to
// release it): there a file checked before (in any thread) and unchanged since (device, inode,
// size, modification and change times) has its verdict again without a child, and otherwise
// each wait ends after kPreflightWaitS (+1 s per 8 MiB of file; doubled at each try), the child
// is killed and another made; after kPreflightTries the file is refused as one that could not
// be checked. A caller
// that starts threads checks its files first (the batch reads every job's dataset before its
// workers start).
inline constexpr int kPreflightWaitS = 10;
inline constexpr int kPreflightTries = 3;
void PreflightRead(const std::string& path, void (*read)(const std::string&));

// Held by every dataset read and write through the HDF5 library (ReadHdf5, ImportMatPoint,
// WriteHdf5), pre-flight fork included: a child forked while another thread is inside the
// library would inherit its lock held and hang (seen with `ttfit batch --jobs 2`).
std::recursive_mutex& LibraryMutex();

// Owns an hid_t and closes it with the matching H5*close function.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { Reset(); }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  // Closes now and reports whether closing succeeded (a file close flushes data).
  bool Close() {
    bool ok = true;
    if (id_ >= 0 && closer_) ok = closer_(id_) >= 0;
    id_ = H5I_INVALID_HID;
    return ok;
  }

 private:
  void Reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Context for messages: "<file>: <object>: <what>". `reading` marks a user's input file: then
// every HDF5 failure is bad input (DataError), worded as truncated / corrupt.
struct Ctx {
  std::string file;
  bool reading = false;
};

// I/O-level failures while writing (cannot create/write/close) throw std::runtime_error; while
// reading (Ctx::reading) they throw DataError naming what is wrong (truncated file, corrupt
// object). Content problems (missing object, wrong type or shape) throw DataError.
[[noreturn]] void IoFail(const Ctx& c, const std::string& object, const std::string& what);
[[noreturn]] void ContentFail(const Ctx& c, const std::string& object, const std::string& what);

Handle Check(const Ctx& c, hid_t id, Handle::Closer closer, const std::string& object,
             const char* action);
void CheckErr(const Ctx& c, herr_t err, const std::string& object, const char* action);

// ---- writing --------------------------------------------------------------------------
Handle CreateGroup(const Ctx& c, hid_t parent, const std::string& name, const std::string& path,
                   bool track_order);
void WriteStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                     const std::string& value);
void WriteDoubleAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                     double value);
void WriteIntAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                  long long value);
void WriteDoubleArrayAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                          const std::string& name, const std::vector<double>& values);
void WriteDoubleDataset(const Ctx& c, hid_t parent, const std::string& parent_path,
                        const std::string& name, const std::vector<double>& values);

// ---- reading --------------------------------------------------------------------------
bool LinkExists(const Ctx& c, hid_t parent, const std::string& parent_path,
                const std::string& name);
bool AttrExists(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name);
Handle OpenGroup(const Ctx& c, hid_t parent, const std::string& parent_path,
                 const std::string& name);
// Child names of a group: in creation order if the group tracks it, else in natural order
// (numeric runs compared by value, so "2" < "10").
std::vector<std::string> ChildNames(const Ctx& c, hid_t group, const std::string& path);
std::vector<std::string> AttrNames(const Ctx& c, hid_t obj, const std::string& path);

// Attribute readers: a missing attribute or a wrong type/shape is a DataError naming the
// object path and attribute.
std::string ReadStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                           const std::string& name);
double ReadDoubleAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                      const std::string& name);
std::vector<double> ReadDoubleArrayAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                                        const std::string& name);
bool IsStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name);

// Reads a float dataset as doubles. allow_matrix_vector accepts shapes (n,1) and (1,n) besides
// (n) (MATLAB saves vectors as 2-D). Integer or other types are a DataError.
std::vector<double> ReadDoubleDataset(const Ctx& c, hid_t parent, const std::string& parent_path,
                                      const std::string& name, bool allow_matrix_vector);

}  // namespace ttfit::data::h5
