// The HDF5 reader's pre-flight check (estimation/data/h5_util.hpp): a file is read in a forked
// child first, so a file that crashes the HDF5 library is refused instead of ending the process.
// A fork while other threads run can leave the child a lock another thread held; these tests
// read while three threads allocate, as a batch's workers do, and check what the check remembers.
#include "tests/estimation/data/data_test_util.hpp"

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace ttfit::data::test {
namespace {

const std::string kSource = TTFIT_SOURCE_DIR;

// Three threads that allocate and free until destroyed.
class Allocators {
 public:
  Allocators() {
    for (int t = 0; t < 3; ++t) {
      threads_.emplace_back([this] {
        while (!stop_) {
          std::vector<std::string> v;
          for (int i = 0; i < 200; ++i) v.emplace_back(std::string(64 + i, 'x'));
        }
      });
    }
  }
  ~Allocators() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

// Each read sees a file written at another time, so each is checked in a new child. Forked
// while the others allocate, a child hung on the sanitizers' allocator lock in 2 of 300 forks
// (a standalone program, GCC 12's AddressSanitizer), and in about 1 of 60 reads here; the check
// then waited for ever, and so did `ttfit batch --jobs 2`. Now every read returns the file's
// dataset (a hung child costs kPreflightWaitS).
TEST(Hdf5Preflight, ReadsWhileOtherThreadsAllocate) {
  TempDir dir;
  const std::string path = dir.File("data.h5");
  fs::copy_file(kSource + "/datasets/one_stage_td_locked.h5", path);
  const Dataset expected = ReadDataset(path);
  Allocators busy;
  const auto t0 = fs::last_write_time(path);
  for (int k = 1; k <= 40; ++k) {
    fs::last_write_time(path, t0 + std::chrono::seconds(k));
    ExpectSameDataset(ReadDataset(path), expected);
  }
}

// Alone, every read is checked: a file that passed, replaced by one that crashes the library,
// is refused, and a good file in its place reads again.
TEST(Hdf5Preflight, AloneEveryReadIsChecked) {
  TempDir dir;
  const std::string path = dir.File("data.h5");
  const std::string good = kSource + "/datasets/one_stage_td_locked.h5";
  fs::copy_file(good, path);
  const Dataset expected = ReadDataset(path);
  fs::copy_file(kSource + "/tests/bad_inputs/data/hdf5_library_crash_zeroed.h5", path,
                fs::copy_options::overwrite_existing);
  try {
    (void)ReadDataset(path);
    ADD_FAILURE() << "the crashing file was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt HDF5 file: the HDF5 library fails on its metadata"), std::string::npos)
        << e.what();
  }
  fs::copy_file(good, path, fs::copy_options::overwrite_existing);
  ExpectSameDataset(ReadDataset(path), expected);
}

// With threads running a checked file keeps its verdict while it is the same file. Rewritten in
// place with a file of the same size that crashes the library (the crash fixture padded with
// zeros) and its modification time set back, it is not the same file (its change time moved):
// checked again and refused, where a verdict kept by path, size and time would have let this
// process read it and crash.
TEST(Hdf5Preflight, WithThreadsAFileRewrittenInPlaceIsCheckedAgain) {
  TempDir dir;
  const std::string path = dir.File("data.h5");
  const std::string good = kSource + "/datasets/one_stage_td_locked.h5";
  const std::string crash = dir.File("crash.h5");
  fs::copy_file(kSource + "/tests/bad_inputs/data/hdf5_library_crash_zeroed.h5", crash);
  fs::resize_file(crash, fs::file_size(good));
  fs::copy_file(good, path);
  Allocators busy;
  const auto t = fs::last_write_time(path);
  const Dataset expected = ReadDataset(path);
  ExpectSameDataset(ReadDataset(path), expected);  // its verdict again
  const auto changed = [&path] {
    struct stat st {};
    EXPECT_EQ(stat(path.c_str(), &st), 0);
    return std::pair(st.st_ctim.tv_sec, st.st_ctim.tv_nsec);
  };
  const auto before = changed();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // past the change time's tick
  {
    std::ofstream out(path, std::ios::binary | std::ios::in | std::ios::out);
    out << ReadText(crash);
  }
  fs::last_write_time(path, t);
  ASSERT_EQ(fs::file_size(path), fs::file_size(good));
  if (changed() == before) GTEST_SKIP() << "this file system's change times did not move in 50 ms";
  for (int k = 0; k < 2; ++k) {  // the refusal is kept too
    try {
      (void)ReadDataset(path);
      ADD_FAILURE() << "the crashing file was read";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("corrupt HDF5 file"), std::string::npos) << e.what();
    }
  }
}

// The same refusal with other threads running: the child still dies by the library's crash,
// and this process does not.
TEST(Hdf5Preflight, ACrashingFileIsRefusedWhileOtherThreadsRun) {
  Allocators busy;
  for (const char* name : {"hdf5_library_crash_zeroed.h5", "hdf5_library_crash_overwritten.h5"}) {
    try {
      (void)ReadDataset(kSource + "/tests/bad_inputs/data/" + name);
      ADD_FAILURE() << name << " was read";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("corrupt HDF5 file"), std::string::npos) << name << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace ttfit::data::test
