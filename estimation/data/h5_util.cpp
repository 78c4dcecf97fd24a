#include "estimation/data/h5_util.hpp"

#include "common/yaml_text.hpp"
#include "estimation/data/dataset.hpp"

#include <fmt/core.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ttfit::data::h5 {

namespace {

// The number of threads of this process (/proc/self/task), or -1 when it cannot be read.
int ThreadCount() {
  std::error_code ec;
  int n = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/task", ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec)) {
    ++n;
  }
  return ec || n == 0 ? -1 : n;
}

// A file as a pre-flight read found it, and the verdict. The same file is the same device,
// inode, size, modification and change times (the change time moves on every write and no tool
// sets it back).
struct Checked {
  dev_t dev = 0;
  ino_t ino = 0;
  off_t size = 0;
  timespec written{}, changed{};
  void (*read)(const std::string&) = nullptr;
  std::string refusal;  // "" when the file passed
  bool Same(const Checked& o) const {
    const auto eq = [](const timespec& a, const timespec& b) { return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec; };
    return dev == o.dev && ino == o.ino && size == o.size && eq(written, o.written) && eq(changed, o.changed) &&
           read == o.read;
  }
};

std::optional<Checked> StampOf(const std::string& path, void (*read)(const std::string&)) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return std::nullopt;
  Checked c;
  c.dev = st.st_dev;
  c.ino = st.st_ino;
  c.size = st.st_size;
  c.written = st.st_mtim;
  c.changed = st.st_ctim;
  c.read = read;
  return c;
}

std::mutex checked_mu;
std::vector<Checked>& CheckedFiles() {
  static std::vector<Checked> files;
  return files;
}

std::optional<Checked> Known(const std::optional<Checked>& stamp) {
  if (!stamp) return std::nullopt;
  const std::lock_guard<std::mutex> lock(checked_mu);
  for (const Checked& c : CheckedFiles()) {
    if (c.Same(*stamp)) return c;
  }
  return std::nullopt;
}

// Remembers the verdict when the file did not change while it was checked.
void Remember(const std::optional<Checked>& before, const std::string& path, const std::string& refusal) {
  const std::optional<Checked> after = StampOf(path, before ? before->read : nullptr);
  if (!before || !after || !before->Same(*after)) return;
  const std::lock_guard<std::mutex> lock(checked_mu);
  auto& files = CheckedFiles();
  // one verdict per file and read: an earlier one of a file since rewritten goes
  files.erase(std::remove_if(files.begin(), files.end(),
                             [&](const Checked& c) { return c.dev == before->dev && c.ino == before->ino && c.read == before->read; }),
              files.end());
  files.push_back(*before);
  files.back().refusal = refusal;
}

// One pre-flight child: how it ended, and its wait status when it did.
struct ChildEnd {
  enum class Kind { NoChild, Hung, Ended } kind = Kind::NoChild;
  int status = 0;
};

// `wait`: none = until the child ends; else the child is killed when it has not ended by then.
ChildEnd ReadInChild(const std::string& path, void (*read)(const std::string&), std::optional<std::chrono::seconds> wait) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return {};
  if (pid == 0) {
    // the default action for a crash: the child dies by the signal, and no handler inherited
    // from the parent (a sanitizer's, a fuzzer's) reports or saves anything
    for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
      dup2(null, 1);
      dup2(null, 2);
    }
    try {
      read(path);
    } catch (...) {
    }
    _exit(0);
  }
  ChildEnd end;
  const auto deadline = std::chrono::steady_clock::now() + wait.value_or(std::chrono::seconds(0));
  for (;;) {
    const pid_t w = waitpid(pid, &end.status, wait ? WNOHANG : 0);
    if (w == pid) {
      end.kind = ChildEnd::Kind::Ended;
      return end;
    }
    if (w < 0 && errno != EINTR) return {};  // reaped elsewhere (SIGCHLD ignored): no verdict
    if (wait && std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      while (waitpid(pid, &end.status, 0) < 0 && errno == EINTR) {
      }
      end.kind = ChildEnd::Kind::Hung;
      return end;
    }
    if (wait) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace

void PreflightRead(const std::string& path, void (*read)(const std::string&)) {
  const std::optional<Checked> stamp = StampOf(path, read);
  const bool alone = ThreadCount() == 1;
  // Alone, the child inherits no lock another thread held at the fork, and every read is checked.
  // With other threads it may (an allocator's: the sanitizers' allocator deadlocked a child in 2
  // of 300 forks while three threads allocated): a file checked before, unchanged, has its
  // verdict again; else each wait is bounded, a child that hangs is killed and another tried.
  if (!alone) {
    if (const auto known = Known(stamp)) {
      if (!known->refusal.empty()) throw DataError(known->refusal);
      return;
    }
  }
  ChildEnd end;
  const int tries = alone ? 1 : kPreflightTries;
  // +1 s per 8 MiB, doubled at each try: a slow read on a loaded machine is not taken for a hang
  auto limit = std::chrono::seconds(kPreflightWaitS + (stamp ? stamp->size >> 23 : 0));
  auto waited = std::chrono::seconds(0);
  for (int t = 0; t < tries; ++t, limit *= 2) {
    end = ReadInChild(path, read, alone ? std::nullopt : std::optional(limit));
    if (end.kind != ChildEnd::Kind::Hung) break;
    waited += limit;
  }
  if (end.kind == ChildEnd::Kind::NoChild) return;  // no child to spare: read in this process, as without the check
  if (end.kind == ChildEnd::Kind::Hung) {  // the same file every time: as likely the library looping on it
    throw DataError(fmt::format("{}: the HDF5 file could not be checked: the library's read of it in a child process "
                                "did not end in {} tries ({} s in all)",
                                path, tries, waited.count()));
  }
  std::string refusal;
  if (!(WIFEXITED(end.status) && WEXITSTATUS(end.status) == 0)) {
    refusal = fmt::format("{}: corrupt HDF5 file: the HDF5 library fails on its metadata ({})", path,
                          WIFSIGNALED(end.status) ? fmt::format("signal {}", WTERMSIG(end.status))
                                                  : fmt::format("exit {}", WEXITSTATUS(end.status)));
  }
  Remember(stamp, path, refusal);
  if (!refusal.empty()) throw DataError(refusal);
}

std::recursive_mutex& LibraryMutex() {
  static std::recursive_mutex mu;
  return mu;
}

void SilenceErrors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

namespace {

// The HDF5 error descriptions of the current stack, API level first, then clears the stack.
std::vector<std::string> Hdf5ErrorStack() {
  std::vector<std::string> descs;
  auto walker = [](unsigned, const H5E_error2_t* err, void* data) -> herr_t {
    auto* out = static_cast<std::vector<std::string>*>(data);
    if (err && err->desc && err->desc[0]) out->emplace_back(err->desc);
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walker, &descs);
  H5Eclear2(H5E_DEFAULT);
  return descs;
}

// One line: control characters of HDF5's text replaced by blanks.
std::string Clean(std::string s) {
  for (char& ch : s) {
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ch = ' ';
  }
  return s;
}

std::string Join(const std::string& parent, const std::string& name) {
  if (parent.empty() || parent == "/") return "/" + name;
  return parent + "/" + name;
}

}  // namespace

void IoFail(const Ctx& c, const std::string& object, const std::string& what) {
  const std::vector<std::string> stack = Hdf5ErrorStack();
  if (c.reading) {
    for (const std::string& d : stack) {
      if (d.find("truncated") != std::string::npos) {
        throw DataError(fmt::format("{}: {}: {}: truncated HDF5 file (shorter than its superblock says; "
                                    "an incomplete copy or download?)", c.file, object, what));
      }
    }
    const std::string inner = stack.empty() ? std::string("no detail") : Clean(stack.back());
    throw DataError(fmt::format("{}: {}: {}: corrupt or unreadable HDF5 file (HDF5: {})", c.file, object, what, inner));
  }
  const std::string detail = stack.empty() ? std::string() : " (HDF5: " + Clean(stack.front()) + ")";
  throw std::runtime_error(fmt::format("{}: {}: {}{}", c.file, object, what, detail));
}

namespace {

// Why an existing link cannot be opened: a dangling soft or external link, or a corrupt object.
[[noreturn]] void ObjectFail(const Ctx& c, hid_t parent, const std::string& name, const std::string& path) {
  H5Eclear2(H5E_DEFAULT);
  H5L_info_t li;
  if (H5Lget_info(parent, name.c_str(), &li, H5P_DEFAULT) >= 0 && li.type != H5L_TYPE_HARD) {
    std::string target;
    std::vector<char> buf(li.u.val_size + 1, '\0');
    if (H5Lget_val(parent, name.c_str(), buf.data(), buf.size(), H5P_DEFAULT) >= 0) {
      if (li.type == H5L_TYPE_EXTERNAL) {
        const char* file = nullptr;
        const char* obj = nullptr;
        if (H5Lunpack_elink_val(buf.data(), buf.size(), nullptr, &file, &obj) >= 0 && file && obj) {
          target = std::string(file) + ":" + obj;
        }
      } else {
        target = buf.data();
      }
    }
    H5Eclear2(H5E_DEFAULT);
    ContentFail(c, path, fmt::format("dangling {} link to '{}' (its target cannot be opened; a dataset "
                                     "must be one self-contained file)",
                                     li.type == H5L_TYPE_EXTERNAL ? "external" : "soft", Clean(target)));
  }
  IoFail(c, path, "cannot open object");
}

}  // namespace

void ContentFail(const Ctx& c, const std::string& object, const std::string& what) {
  H5Eclear2(H5E_DEFAULT);
  throw DataError(EscapeControl(fmt::format("{}: {}: {}", c.file, object, what)));
}

Handle Check(const Ctx& c, hid_t id, Handle::Closer closer, const std::string& object,
             const char* action) {
  if (id < 0) IoFail(c, object, std::string("cannot ") + action);
  return Handle(id, closer);
}

void CheckErr(const Ctx& c, herr_t err, const std::string& object, const char* action) {
  if (err < 0) IoFail(c, object, std::string("cannot ") + action);
}

// ---- writing --------------------------------------------------------------------------

Handle CreateGroup(const Ctx& c, hid_t parent, const std::string& name, const std::string& path,
                   bool track_order) {
  Handle gcpl = Check(c, H5Pcreate(H5P_GROUP_CREATE), H5Pclose, path, "create group property list");
  if (track_order) {
    CheckErr(c, H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
             path, "set link creation order");
  }
  // No modification times in the file: the same data gives the same bytes (synth determinism).
  CheckErr(c, H5Pset_obj_track_times(gcpl, 0), path, "switch off time tracking");
  return Check(c, H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose, path,
               "create group");
}

void WriteStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                     const std::string& value) {
  const std::string where = obj_path + " attribute " + name;
  Handle type = Check(c, H5Tcopy(H5T_C_S1), H5Tclose, where, "copy string type");
  CheckErr(c, H5Tset_size(type, std::max<size_t>(value.size(), 1)), where, "set string size");
  CheckErr(c, H5Tset_strpad(type, H5T_STR_NULLTERM), where, "set string padding");
  CheckErr(c, H5Tset_cset(type, H5T_CSET_UTF8), where, "set string charset");
  Handle space = Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
  Handle attr = Check(c, H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                      H5Aclose, where, "create attribute");
  std::string buf = value;
  buf.resize(std::max<size_t>(value.size(), 1), '\0');
  CheckErr(c, H5Awrite(attr, type, buf.data()), where, "write attribute");
}

void WriteDoubleAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                     double value) {
  const std::string where = obj_path + " attribute " + name;
  Handle space = Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
  Handle attr = Check(c, H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                    H5P_DEFAULT),
                      H5Aclose, where, "create attribute");
  CheckErr(c, H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), where, "write attribute");
}

void WriteIntAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                  long long value) {
  const std::string where = obj_path + " attribute " + name;
  Handle space = Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
  Handle attr = Check(c, H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT,
                                    H5P_DEFAULT),
                      H5Aclose, where, "create attribute");
  CheckErr(c, H5Awrite(attr, H5T_NATIVE_LLONG, &value), where, "write attribute");
}

void WriteDoubleArrayAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                          const std::string& name, const std::vector<double>& values) {
  const std::string where = obj_path + " attribute " + name;
  hsize_t dims[1] = {values.size()};
  Handle space = values.empty()
                     ? Check(c, H5Screate(H5S_NULL), H5Sclose, where, "create dataspace")
                     : Check(c, H5Screate_simple(1, dims, nullptr), H5Sclose, where,
                             "create dataspace");
  Handle attr = Check(c, H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                    H5P_DEFAULT),
                      H5Aclose, where, "create attribute");
  if (!values.empty()) {
    CheckErr(c, H5Awrite(attr, H5T_NATIVE_DOUBLE, values.data()), where, "write attribute");
  }
}

void WriteDoubleDataset(const Ctx& c, hid_t parent, const std::string& parent_path,
                        const std::string& name, const std::vector<double>& values) {
  const std::string where = Join(parent_path, name);
  hsize_t dims[1] = {values.size()};
  Handle space = Check(c, H5Screate_simple(1, dims, nullptr), H5Sclose, where, "create dataspace");
  Handle dcpl = Check(c, H5Pcreate(H5P_DATASET_CREATE), H5Pclose, where, "create dataset property list");
  CheckErr(c, H5Pset_obj_track_times(dcpl, 0), where, "switch off time tracking");
  Handle dset = Check(c, H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                    dcpl, H5P_DEFAULT),
                      H5Dclose, where, "create dataset");
  if (!values.empty()) {
    CheckErr(c, H5Dwrite(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
             where, "write dataset");
  }
}

// ---- reading --------------------------------------------------------------------------

bool LinkExists(const Ctx& c, hid_t parent, const std::string& parent_path,
                const std::string& name) {
  htri_t r = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
  if (r < 0) IoFail(c, Join(parent_path, name), "cannot query link");
  return r > 0;
}

bool AttrExists(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name) {
  htri_t r = H5Aexists(obj, name.c_str());
  if (r < 0) IoFail(c, obj_path, "cannot query attribute " + name);
  return r > 0;
}

Handle OpenGroup(const Ctx& c, hid_t parent, const std::string& parent_path,
                 const std::string& name) {
  const std::string path = Join(parent_path, name);
  if (!LinkExists(c, parent, parent_path, name)) {
    ContentFail(c, path, "missing group");
  }
  H5O_info_t info;
  if (H5Oget_info_by_name2(parent, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
    ObjectFail(c, parent, name, path);
  }
  if (info.type != H5O_TYPE_GROUP) ContentFail(c, path, "must be a group");
  return Check(c, H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, path, "open group");
}

namespace {

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
  return a < b;
}

}  // namespace

std::vector<std::string> ChildNames(const Ctx& c, hid_t group, const std::string& path) {
  Handle gcpl = Check(c, H5Gget_create_plist(group), H5Pclose, path, "get group property list");
  unsigned flags = 0;
  CheckErr(c, H5Pget_link_creation_order(gcpl, &flags), path, "get link creation order");
  const bool by_order = (flags & H5P_CRT_ORDER_TRACKED) && (flags & H5P_CRT_ORDER_INDEXED);
  H5G_info_t info;
  CheckErr(c, H5Gget_info(group, &info), path, "query group");
  std::vector<std::string> names;
  const H5_index_t index = by_order ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    ssize_t len = H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (len < 0) IoFail(c, path, "cannot read link name");
    std::string name(static_cast<size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, k, name.data(), name.size(),
                           H5P_DEFAULT) < 0) {
      IoFail(c, path, "cannot read link name");
    }
    name.resize(static_cast<size_t>(len));
    names.push_back(std::move(name));
  }
  if (!by_order) std::sort(names.begin(), names.end(), NaturalLess);
  return names;
}

std::vector<std::string> AttrNames(const Ctx& c, hid_t obj, const std::string& path) {
  H5O_info_t info;
  CheckErr(c, H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS), path, "query object");
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.num_attrs; ++k) {
    ssize_t len = H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0,
                                     H5P_DEFAULT);
    if (len < 0) IoFail(c, path, "cannot read attribute name");
    std::string name(static_cast<size_t>(len) + 1, '\0');
    if (H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(),
                           H5P_DEFAULT) < 0) {
      IoFail(c, path, "cannot read attribute name");
    }
    name.resize(static_cast<size_t>(len));
    names.push_back(std::move(name));
  }
  return names;
}

namespace {

Handle OpenAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name) {
  if (!AttrExists(c, obj, obj_path, name)) ContentFail(c, obj_path, "missing attribute " + name);
  return Check(c, H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose,
               obj_path + " attribute " + name, "open attribute");
}

hssize_t NumPoints(const Ctx& c, hid_t space, const std::string& where, int* rank_out,
                   std::vector<hsize_t>* dims_out) {
  H5S_class_t cls = H5Sget_simple_extent_type(space);
  if (cls == H5S_NO_CLASS) IoFail(c, where, "cannot query dataspace");
  if (cls == H5S_NULL) {
    if (rank_out) *rank_out = -1;
    return 0;
  }
  int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) IoFail(c, where, "cannot query dataspace rank");
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0) {
    IoFail(c, where, "cannot query dataspace dims");
  }
  if (rank_out) *rank_out = rank;
  if (dims_out) *dims_out = dims;
  hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) IoFail(c, where, "cannot query dataspace size");
  return n;
}

std::string ClassName(H5T_class_t cls) {
  switch (cls) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "float";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound (complex?)";
    case H5T_ARRAY: return "array";
    case H5T_ENUM: return "enum";
    default: return "non-numeric";
  }
}

}  // namespace

bool IsStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name) {
  Handle attr = OpenAttr(c, obj, obj_path, name);
  Handle type = Check(c, H5Aget_type(attr), H5Tclose, obj_path + " attribute " + name, "get type");
  return H5Tget_class(type) == H5T_STRING;
}

std::string ReadStringAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                           const std::string& name) {
  const std::string where = obj_path + " attribute " + name;
  Handle attr = OpenAttr(c, obj, obj_path, name);
  Handle type = Check(c, H5Aget_type(attr), H5Tclose, where, "get attribute type");
  H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_STRING) {
    ContentFail(c, obj_path, fmt::format("attribute {} must be a string, not {}", name,
                                         ClassName(cls)));
  }
  Handle space = Check(c, H5Aget_space(attr), H5Sclose, where, "get attribute dataspace");
  if (NumPoints(c, space, where, nullptr, nullptr) != 1) {
    ContentFail(c, obj_path, fmt::format("attribute {} must be a single string", name));
  }
  htri_t vlen = H5Tis_variable_str(type);
  if (vlen < 0) IoFail(c, where, "cannot query string type");
  if (vlen > 0) {
    Handle mem = Check(c, H5Tcopy(H5T_C_S1), H5Tclose, where, "copy string type");
    CheckErr(c, H5Tset_size(mem, H5T_VARIABLE), where, "set string size");
    CheckErr(c, H5Tset_cset(mem, H5Tget_cset(type)), where, "set string charset");
    char* ptr = nullptr;
    CheckErr(c, H5Aread(attr, mem, &ptr), where, "read attribute");
    std::string out = ptr ? ptr : "";
    H5free_memory(ptr);
    return out;
  }
  size_t size = H5Tget_size(type);
  if (size == 0) IoFail(c, where, "cannot query string size");
  std::string buf(size, '\0');
  Handle mem = Check(c, H5Tcopy(type), H5Tclose, where, "copy string type");
  CheckErr(c, H5Aread(attr, mem, buf.data()), where, "read attribute");
  size_t end = buf.find('\0');
  if (end != std::string::npos) buf.resize(end);
  // space-padded strings (Fortran style): strip trailing blanks only for H5T_STR_SPACEPAD
  if (H5Tget_strpad(type) == H5T_STR_SPACEPAD) {
    while (!buf.empty() && buf.back() == ' ') buf.pop_back();
  }
  return buf;
}

namespace {

// Opens a numeric attribute (float or integer class) and its dataspace; `what` words the
// class error ("a number", "numeric").
struct NumericAttr {
  Handle attr, space;
};
NumericAttr OpenNumericAttr(const Ctx& c, hid_t obj, const std::string& obj_path, const std::string& name,
                            const char* what) {
  const std::string where = obj_path + " attribute " + name;
  NumericAttr a;
  a.attr = OpenAttr(c, obj, obj_path, name);
  Handle type = Check(c, H5Aget_type(a.attr), H5Tclose, where, "get attribute type");
  H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
    ContentFail(c, obj_path, fmt::format("attribute {} must be {}, not {}", name, what, ClassName(cls)));
  }
  a.space = Check(c, H5Aget_space(a.attr), H5Sclose, where, "get attribute dataspace");
  return a;
}

}  // namespace

double ReadDoubleAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                      const std::string& name) {
  const std::string where = obj_path + " attribute " + name;
  NumericAttr a = OpenNumericAttr(c, obj, obj_path, name, "a number");
  if (NumPoints(c, a.space, where, nullptr, nullptr) != 1) {
    ContentFail(c, obj_path, fmt::format("attribute {} must be a single number", name));
  }
  double v = 0;
  CheckErr(c, H5Aread(a.attr, H5T_NATIVE_DOUBLE, &v), where, "read attribute");
  return v;
}

std::vector<double> ReadDoubleArrayAttr(const Ctx& c, hid_t obj, const std::string& obj_path,
                                        const std::string& name) {
  const std::string where = obj_path + " attribute " + name;
  NumericAttr a = OpenNumericAttr(c, obj, obj_path, name, "numeric");
  int rank = 0;
  hssize_t n = NumPoints(c, a.space, where, &rank, nullptr);
  if (rank > 1) ContentFail(c, obj_path, fmt::format("attribute {} must be 1-D", name));
  std::vector<double> v(static_cast<size_t>(n));
  if (n > 0) CheckErr(c, H5Aread(a.attr, H5T_NATIVE_DOUBLE, v.data()), where, "read attribute");
  return v;
}

std::vector<double> ReadDoubleDataset(const Ctx& c, hid_t parent, const std::string& parent_path,
                                      const std::string& name, bool allow_matrix_vector) {
  const std::string where = Join(parent_path, name);
  if (!LinkExists(c, parent, parent_path, name)) ContentFail(c, where, "missing dataset");
  H5O_info_t info;
  if (H5Oget_info_by_name2(parent, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
    ObjectFail(c, parent, name, where);
  }
  if (info.type != H5O_TYPE_DATASET) ContentFail(c, where, "must be a dataset");
  Handle dset = Check(c, H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, where,
                      "open dataset");
  Handle type = Check(c, H5Dget_type(dset), H5Tclose, where, "get dataset type");
  H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_FLOAT) {
    ContentFail(c, where, fmt::format("must be a float64 array, not {}", ClassName(cls)));
  }
  Handle space = Check(c, H5Dget_space(dset), H5Sclose, where, "get dataset dataspace");
  int rank = 0;
  std::vector<hsize_t> dims;
  hssize_t n = NumPoints(c, space, where, &rank, &dims);
  bool ok = rank == 1 || (rank == -1);
  if (allow_matrix_vector && rank == 2 && (dims[0] == 1 || dims[1] == 1)) ok = true;
  if (!ok) {
    std::string shape;
    for (size_t k = 0; k < dims.size(); ++k) {
      if (k) shape += 'x';
      shape += std::to_string(dims[k]);
    }
    ContentFail(c, where, fmt::format("must be a 1-D array{}, not of shape {}",
                                      allow_matrix_vector ? " (or 1xn / nx1)" : "",
                                      rank == 0 ? "scalar" : shape));
  }
  std::vector<double> v(static_cast<size_t>(n));
  if (n > 0) {
    CheckErr(c, H5Dread(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), where,
             "read dataset");
  }
  return v;
}

}  // namespace ttfit::data::h5
