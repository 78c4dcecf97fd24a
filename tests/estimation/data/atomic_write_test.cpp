// Writes are atomic: FILE.tmp then rename; nothing is left behind on failure and an existing
// file is only replaced by a complete, valid one.
#include "data_test_util.hpp"

namespace ttfit::data::test {
namespace {

Dataset Bad() {
  Dataset d = SampleDataset();
  d.points[1].ttfrf[3] = -1;
  return d;
}

TEST(AtomicWrite, ValidationFailureLeavesNoFile) {
  TempDir dir;
  for (const char* name : {"x.h5", "x.csv"}) {
    const std::string path = dir.File(name);
    EXPECT_EQ(DataErrorOf([&] { WriteDataset(Bad(), path); }),
              path + ": /points/a 750rpm/ttfrf[3]: value -1 must be > 0");
    EXPECT_FALSE(fs::exists(path)) << name;
    EXPECT_FALSE(fs::exists(path + ".tmp")) << name;
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(AtomicWrite, FailedWriteKeepsTheExistingFile) {
  TempDir dir;
  const std::string path = dir.File("keep.h5");
  WriteDataset(SampleDataset(), path);
  const std::string before = ReadText(path);
  EXPECT_THROW(WriteDataset(Bad(), path), DataError);
  EXPECT_EQ(ReadText(path), before);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  ExpectSameDataset(SampleDataset(), ReadDataset(path));
}

TEST(AtomicWrite, SuccessfulWriteReplacesAndLeavesNoTmp) {
  TempDir dir;
  const std::string path = dir.File("d.csv");
  WriteText(path, "old content");
  WriteDataset(SampleDataset(), path);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  ExpectSameDataset(SampleDataset(), ReadDataset(path));
}

TEST(AtomicWrite, IoFailureIsRuntimeErrorAndLeavesNoTmp) {
  TempDir dir;
  const std::string path = dir.File("no_such_dir/d.h5");
  EXPECT_THROW(WriteDataset(SampleDataset(), path), std::runtime_error);
  try {
    WriteDataset(SampleDataset(), path);
  } catch (const DataError&) {
    ADD_FAILURE() << "an I/O failure is not bad input";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": /: cannot create file", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(AtomicWrite, MatAndUnknownExtensionsAreRejectedBeforeWriting) {
  TempDir dir;
  EXPECT_EQ(DataErrorOf([&] { WriteDataset(SampleDataset(), dir.File("o.mat")); }),
            dir.File("o.mat") + ": writing .mat is not supported (write .h5, .csv or .uff)");
  EXPECT_EQ(DataErrorOf([&] { WriteDataset(SampleDataset(), dir.File("o.txt")); }),
            dir.File("o.txt") + ": unknown dataset extension \".txt\" (use .h5, .hdf5, .csv, .mat, .uff or .unv)");
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace ttfit::data::test
