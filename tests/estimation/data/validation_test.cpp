// One test per validation rule: a malformed file written here, and the one-line message pinned
// (HDF5 places are 0-based array indices, CSV places are 1-based file lines).
#include "data_test_util.hpp"

#include <limits>

namespace ttfit::data::test {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

Dataset Small() {
  Dataset d;
  d.hardware = "hw";
  MeasuredPoint p;
  p.id = "750rpm";
  p.output_speed_rpm = 750;
  p.mean_torque_Nm = 150;
  p.dynamic_torque_Nm = 10;
  p.frequency_Hz = {0.2, 0.4, 0.6, 0.8};
  p.ttfrf = {1.0, 1.1, 1.2, 1.3};
  p.phase_deg = {-1, -2, -3, -4};
  p.coherence = {0.9, 0.95, 0.99, 1.0};
  d.points.push_back(p);
  return d;
}

class Hdf5Validation : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.File("d.h5");
    WriteDataset(Small(), path_);
  }
  std::string Error() {
    return DataErrorOf([&] { ReadDataset(path_); });
  }
  std::string P(const std::string& rest) { return path_ + ": " + rest; }
  TempDir dir_;
  std::string path_;
};

TEST_F(Hdf5Validation, ValidFileReads) { ExpectSameDataset(Small(), ReadDataset(path_)); }

TEST_F(Hdf5Validation, MissingAttribute) {
  DeleteAttr(path_, "/points/750rpm", "clutch");
  EXPECT_EQ(Error(), P("/points/750rpm: missing attribute clutch"));
}

TEST_F(Hdf5Validation, MissingRootAttribute) {
  DeleteAttr(path_, "/", "hardware");
  EXPECT_EQ(Error(), P("/: missing attribute hardware"));
}

TEST_F(Hdf5Validation, MissingDataset) {
  {
    H5File f(path_);
    ASSERT_GE(H5Ldelete(f.id, "/points/750rpm/ttfrf", H5P_DEFAULT), 0);
  }
  EXPECT_EQ(Error(), P("/points/750rpm/ttfrf: missing dataset"));
}

TEST_F(Hdf5Validation, WrongFormat) {
  SetStringAttr(path_, "/", "format", "other-format");
  EXPECT_EQ(Error(), P("/ attribute format: value \"other-format\" must be \"ttfit-dataset\""));
}

TEST_F(Hdf5Validation, NotATtfitDataset) {
  DeleteAttr(path_, "/", "format");
  EXPECT_EQ(Error(), P("/: missing attribute format (not a ttfit-dataset file)"));
}

TEST_F(Hdf5Validation, MissingVersion) {
  DeleteAttr(path_, "/", "version");
  EXPECT_EQ(Error(), P("/: missing attribute version"));
}

TEST_F(Hdf5Validation, WrongVersion) {
  SetDoubleAttr(path_, "/", "version", 2);
  EXPECT_EQ(Error(), P("/ attribute version: unsupported version 2 (this build reads version 1)"));
}

TEST_F(Hdf5Validation, NaN) {
  ReplaceDataset(path_, "/points/750rpm/ttfrf", {1, kNaN, 1, 1});
  EXPECT_EQ(Error(), P("/points/750rpm/ttfrf[1]: value nan must be finite"));
}

TEST_F(Hdf5Validation, Inf) {
  ReplaceDataset(path_, "/points/750rpm/phase_deg", {0, 0, 0, -kInf});
  EXPECT_EQ(Error(), P("/points/750rpm/phase_deg[3]: value -inf must be finite"));
}

TEST_F(Hdf5Validation, NonIncreasingFrequency) {
  ReplaceDataset(path_, "/points/750rpm/frequency_Hz", {0.2, 0.4, 0.4, 0.8});
  EXPECT_EQ(Error(), P("/points/750rpm/frequency_Hz[2]: value 0.4 must be greater than the "
                       "previous value 0.4 (strictly increasing)"));
}

TEST_F(Hdf5Validation, FrequencyNotPositive) {
  ReplaceDataset(path_, "/points/750rpm/frequency_Hz", {0, 0.4, 0.6, 0.8});
  EXPECT_EQ(Error(), P("/points/750rpm/frequency_Hz[0]: value 0 must be > 0"));
}

TEST_F(Hdf5Validation, TtfrfNotPositive) {
  ReplaceDataset(path_, "/points/750rpm/ttfrf", {1, 1, -0.3, 1});
  EXPECT_EQ(Error(), P("/points/750rpm/ttfrf[2]: value -0.3 must be > 0"));
}

TEST_F(Hdf5Validation, CoherenceOutOfRange) {
  ReplaceDataset(path_, "/points/750rpm/coherence", {0.5, 0.5, 0.5, 1.2});
  EXPECT_EQ(Error(), P("/points/750rpm/coherence[3]: value 1.2 must be in [0, 1]"));
}

TEST_F(Hdf5Validation, UnequalLengthsOptional) {
  ReplaceDataset(path_, "/points/750rpm/phase_deg", {1, 2, 3});
  EXPECT_EQ(Error(),
            P("/points/750rpm/phase_deg: has 3 values but frequency_Hz has 4 (unequal lengths)"));
}

TEST_F(Hdf5Validation, UnequalLengthsRequired) {
  ReplaceDataset(path_, "/points/750rpm/ttfrf", {1, 2, 3, 4, 5});
  EXPECT_EQ(Error(),
            P("/points/750rpm/ttfrf: has 5 values but frequency_Hz has 4 (unequal lengths)"));
}

TEST_F(Hdf5Validation, UnknownClutch) {
  SetStringAttr(path_, "/points/750rpm", "clutch", "slipping");
  EXPECT_EQ(Error(), P("/points/750rpm attribute clutch: unknown value \"slipping\" (must be "
                       "\"locked\" or \"open\")"));
}

TEST_F(Hdf5Validation, AttributeOfWrongType) {
  SetStringAttr(path_, "/points/750rpm", "mean_torque_Nm", "150");
  EXPECT_EQ(Error(), P("/points/750rpm: attribute mean_torque_Nm must be a number, not string"));
}

TEST_F(Hdf5Validation, UnknownObjectIsNotSilentlyDropped) {
  ReplaceDataset(path_, "/points/750rpm/ttfrf_db", {1, 2, 3, 4});
  EXPECT_EQ(Error(), P("/points/750rpm: unknown object ttfrf_db (allowed: coherence, "
                       "frequency_Hz, phase_deg, record, records, speed_frf, tone_phase_deg, "
                       "ttfrf)"));
}

// ---- the per-tone record numbers and excitation phases -------------------------------------

const char* const kRecordRule = "must be a whole number >= 1 (a 1-based record number)";

TEST_F(Hdf5Validation, RecordColumnsRead) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 2, 1, 2});
  ReplaceDataset(path_, "/points/750rpm/tone_phase_deg", {0, 90, -0.0, 359.5});
  const Dataset d = ReadDataset(path_);
  EXPECT_EQ(d.points[0].record, (std::vector<int>{1, 2, 1, 2}));
  EXPECT_TRUE(SameVector(d.points[0].tone_phase_deg, {0, 90, -0.0, 359.5}));
}

TEST_F(Hdf5Validation, RecordZero) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1, 0, 2});
  EXPECT_EQ(Error(), P(std::string("/points/750rpm/record[2]: value 0 ") + kRecordRule));
}

TEST_F(Hdf5Validation, RecordNotAWholeNumber) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1.5, 2, 2});
  EXPECT_EQ(Error(), P(std::string("/points/750rpm/record[1]: value 1.5 ") + kRecordRule));
}

TEST_F(Hdf5Validation, RecordNegativeNaNAndHuge) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1, 1, -3});
  EXPECT_EQ(Error(), P(std::string("/points/750rpm/record[3]: value -3 ") + kRecordRule));
  ReplaceDataset(path_, "/points/750rpm/record", {kNaN, 1, 1, 1});
  EXPECT_EQ(Error(), P(std::string("/points/750rpm/record[0]: value nan ") + kRecordRule));
  ReplaceDataset(path_, "/points/750rpm/record", {1, kInf, 1, 1});
  EXPECT_EQ(Error(), P(std::string("/points/750rpm/record[1]: value inf ") + kRecordRule));
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1, 1e10, 1});
  EXPECT_EQ(Error(), P("/points/750rpm/record[2]: value 10000000000 is too large for a record "
                       "number (at most 2147483647)"));
}

TEST_F(Hdf5Validation, RecordUnequalLength) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1, 1});
  EXPECT_EQ(Error(),
            P("/points/750rpm/record: has 3 values but frequency_Hz has 4 (unequal lengths)"));
}

TEST_F(Hdf5Validation, TonePhaseWithoutRecord) {
  ReplaceDataset(path_, "/points/750rpm/tone_phase_deg", {0, 90, 180, 270});
  EXPECT_EQ(Error(), P("/points/750rpm/tone_phase_deg: is given without record (a tone's "
                       "excitation phase belongs to the record it was played in)"));
}

TEST_F(Hdf5Validation, TonePhaseNaNAndUnequalLength) {
  ReplaceDataset(path_, "/points/750rpm/record", {1, 1, 1, 1});
  ReplaceDataset(path_, "/points/750rpm/tone_phase_deg", {0, kNaN, 180, 270});
  EXPECT_EQ(Error(), P("/points/750rpm/tone_phase_deg[1]: value nan must be finite"));
  ReplaceDataset(path_, "/points/750rpm/tone_phase_deg", {0, 90, 180});
  EXPECT_EQ(Error(), P("/points/750rpm/tone_phase_deg: has 3 values but frequency_Hz has 4 "
                       "(unequal lengths)"));
}

TEST_F(Hdf5Validation, RecordWithMismatchedChannelLengths) {
  Dataset d = Small();
  d.points[0].records.push_back(SampleRecord("0", 64, true, 1));
  WriteDataset(d, path_);
  ReplaceDataset(path_, "/points/750rpm/records/0/t_out_Nm", std::vector<double>(63, 0.5));
  EXPECT_EQ(Error(), P("/points/750rpm/records/0/t_out_Nm: has 63 samples but t_in_Nm has 64 "
                       "(mismatched channel lengths)"));
}

TEST_F(Hdf5Validation, RecordWithNonPositiveFs) {
  Dataset d = Small();
  d.points[0].records.push_back(SampleRecord("0", 64, true, 1));
  WriteDataset(d, path_);
  SetDoubleAttr(path_, "/points/750rpm/records/0", "fs_Hz", 0);
  EXPECT_EQ(Error(), P("/points/750rpm/records/0 attribute fs_Hz: value 0 must be > 0"));
}

TEST_F(Hdf5Validation, RecordWithOnlyOneSpeedChannel) {
  Dataset d = Small();
  d.points[0].records.push_back(SampleRecord("0", 64, true, 1));
  WriteDataset(d, path_);
  {
    H5File f(path_);
    ASSERT_GE(H5Ldelete(f.id, "/points/750rpm/records/0/s_out_rpm", H5P_DEFAULT), 0);
  }
  EXPECT_EQ(Error(), P("/points/750rpm/records/0/s_out_rpm: missing dataset, but the other speed "
                       "channel is present (give both or neither)"));
}

TEST(FileErrors, MissingFileAndNotHdf5AndUnknownExtension) {
  TempDir dir;
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(dir.File("none.h5")); }),
            dir.File("none.h5") + ": file does not exist");
  WriteText(dir.File("text.h5"), "hello");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(dir.File("text.h5")); }),
            dir.File("text.h5") + ": not an HDF5 file");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset("d.xlsx"); }),
            "d.xlsx: unknown dataset extension \".xlsx\" (use .h5, .hdf5, .csv, .mat, .uff or .unv)");
}

// ---- CSV ---------------------------------------------------------------------------------

const char* const kHeader =
    "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,ttfrf,phase_deg,"
    "coherence\n";

class CsvValidation : public ::testing::Test {
 protected:
  // rows are lines 3.. of the file
  std::string Error(const std::string& rows, const std::string& first_line =
                                                 "# ttfit-dataset 1, hardware=hw\n",
                    const std::string& header = kHeader) {
    WriteText(path_, first_line + header + rows);
    return DataErrorOf([&] { ReadDataset(path_); });
  }
  std::string P(const std::string& rest) { return path_ + ": " + rest; }
  TempDir dir_;
  std::string path_ = dir_.File("d.csv");
};

const char* const kGoodRows =
    "750rpm,750,150,10,locked,0.2,1.0,-1,0.9\n"
    "750rpm,750,150,10,locked,0.4,1.1,-2,0.95\n";

TEST_F(CsvValidation, ValidFileReads) {
  WriteText(path_, std::string("# ttfit-dataset 1, hardware=hw\n") + kHeader + kGoodRows);
  EXPECT_EQ(ReadDataset(path_).points.at(0).ttfrf, (std::vector<double>{1.0, 1.1}));
}

TEST_F(CsvValidation, MissingHardwareAttribute) {
  EXPECT_EQ(Error(kGoodRows, "# ttfit-dataset 1\n"), P("line 1: missing attribute hardware=<name>"));
}

TEST_F(CsvValidation, WrongFormat) {
  EXPECT_EQ(Error(kGoodRows, "# my-format 1, hardware=hw\n"),
            P("line 1: wrong format: the first line must be '# ttfit-dataset 1, hardware=<name>'"));
}

TEST_F(CsvValidation, WrongVersion) {
  EXPECT_EQ(Error(kGoodRows, "# ttfit-dataset 2, hardware=hw\n"),
            P("line 1: unsupported version \"2\" (this build reads version 1)"));
}

TEST_F(CsvValidation, MissingColumn) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2\n", "# ttfit-dataset 1, hardware=hw\n",
                  "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz\n"),
            P("line 2: missing column ttfrf"));
}

TEST_F(CsvValidation, UnknownColumn) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1,3\n", "# ttfit-dataset 1, hardware=hw\n",
                  "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,"
                  "ttfrf,tfrf_db\n"),
            P("line 2: unknown column \"tfrf_db\" (allowed: point, output_speed_rpm, "
              "mean_torque_Nm, dynamic_torque_Nm, clutch, frequency_Hz, ttfrf, phase_deg, "
              "coherence, speed_frf, record, tone_phase_deg, input_speed_rpm, speed_ratio, "
              "excitation, label, processing)"));
}

TEST_F(CsvValidation, MissingAttributeValue) {
  EXPECT_EQ(Error("750rpm,750,150,10,,0.2,1.0,-1,0.9\n"),
            P("line 3, point 750rpm, column clutch: missing value"));
}

TEST_F(CsvValidation, NaN) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,150,10,locked,0.6,1.0,-1,nan\n"),
            P("line 5, point 750rpm, column coherence: value nan must be finite"));
}

TEST_F(CsvValidation, Inf) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,150,10,locked,inf,1.0,-1,0.5\n"),
            P("line 5, point 750rpm, column frequency_Hz: value inf must be finite"));
}

TEST_F(CsvValidation, NotANumber) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0x,-1,0.9\n"),
            P("line 3, point 750rpm, column ttfrf: \"1.0x\" is not a number"));
}

TEST_F(CsvValidation, NonIncreasingFrequency) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,150,10,locked,0.3,1.0,-1,0.5\n"),
            P("line 5, point 750rpm, column frequency_Hz: value 0.3 must be greater than the "
              "previous value 0.4 (strictly increasing)"));
}

TEST_F(CsvValidation, FrequencyNotPositive) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,-1,1.0,-1,0.9\n"),
            P("line 3, point 750rpm, column frequency_Hz: value -1 must be > 0"));
}

TEST_F(CsvValidation, TtfrfNotPositive) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,150,10,locked,0.6,-0.3,-1,0.5\n"),
            P("line 5, point 750rpm, column ttfrf: value -0.3 must be > 0"));
}

TEST_F(CsvValidation, CoherenceOutOfRange) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,-1,-0.01\n"),
            P("line 3, point 750rpm, column coherence: value -0.01 must be in [0, 1]"));
}

TEST_F(CsvValidation, UnequalLengthsOfOptionalColumn) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,150,10,locked,0.6,1.0,,0.5\n"),
            P("line 5, point 750rpm, column phase_deg: empty here but set on line 3 (an optional "
              "column is set on all rows of a point or on none: unequal lengths)"));
}

TEST_F(CsvValidation, WrongCellCount) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,-1\n"),
            P("line 3: has 8 cells but the header (line 2) has 9 columns"));
}

TEST_F(CsvValidation, DuplicatePointId) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "1500rpm,1500,150,10,locked,0.2,1.0,-1,0.9\n" +
                  "750rpm,750,150,10,locked,0.6,1.0,-1,0.9\n"),
            P("line 6, point 750rpm: duplicate point id \"750rpm\" (first seen on line 3; the "
              "rows of a point must be contiguous)"));
}

TEST_F(CsvValidation, UnknownClutch) {
  EXPECT_EQ(Error("750rpm,750,150,10,Locked,0.2,1.0,-1,0.9\n"),
            P("line 3, point 750rpm, column clutch: unknown value \"Locked\" (must be \"locked\" "
              "or \"open\")"));
}

TEST_F(CsvValidation, OperatingPointMustNotChangeWithinAPoint) {
  EXPECT_EQ(Error(std::string(kGoodRows) + "750rpm,750,160,10,locked,0.6,1.0,-1,0.9\n"),
            P("line 5, point 750rpm, column mean_torque_Nm: value \"160\" differs from \"150\" on "
              "line 3 (operating-point columns must be equal on all rows of a point)"));
}

const char* const kRecordHeader =
    "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,ttfrf,record,"
    "tone_phase_deg\n";

TEST_F(CsvValidation, RecordZero) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,1,0\n"
                  "750rpm,750,150,10,locked,0.4,1.1,0,90\n",
                  "# ttfit-dataset 1, hardware=hw\n", kRecordHeader),
            P(std::string("line 4, point 750rpm, column record: value 0 ") + kRecordRule));
}

TEST_F(CsvValidation, RecordNotAWholeNumber) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,1.5,0\n", "# ttfit-dataset 1, hardware=hw\n",
                  kRecordHeader),
            P(std::string("line 3, point 750rpm, column record: value 1.5 ") + kRecordRule));
}

TEST_F(CsvValidation, RecordNegativeAndNaN) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,-1,0\n", "# ttfit-dataset 1, hardware=hw\n",
                  kRecordHeader),
            P(std::string("line 3, point 750rpm, column record: value -1 ") + kRecordRule));
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,nan,0\n", "# ttfit-dataset 1, hardware=hw\n",
                  kRecordHeader),
            P(std::string("line 3, point 750rpm, column record: value nan ") + kRecordRule));
}

TEST_F(CsvValidation, RecordEmptyOnOneRow) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,1,0\n"
                  "750rpm,750,150,10,locked,0.4,1.1,,90\n",
                  "# ttfit-dataset 1, hardware=hw\n", kRecordHeader),
            P("line 4, point 750rpm, column record: empty here but set on line 3 (an optional "
              "column is set on all rows of a point or on none: unequal lengths)"));
}

TEST_F(CsvValidation, TonePhaseWithoutRecord) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,,0\n"
                  "750rpm,750,150,10,locked,0.4,1.1,,90\n",
                  "# ttfit-dataset 1, hardware=hw\n", kRecordHeader),
            P("lines 3-4, point 750rpm, column tone_phase_deg: is given without record (a tone's "
              "excitation phase belongs to the record it was played in)"));
  // the same without a record column at all
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,0\n", "# ttfit-dataset 1, hardware=hw\n",
                  "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,"
                  "ttfrf,tone_phase_deg\n"),
            P("line 3, point 750rpm, column tone_phase_deg: is given without record (a tone's "
              "excitation phase belongs to the record it was played in)"));
}

// The phases of a record are given for all its tones or none: per point, on every row or none.
TEST_F(CsvValidation, TonePhaseEmptyOrNaNOnOneRow) {
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,1,0\n"
                  "750rpm,750,150,10,locked,0.4,1.1,1,\n",
                  "# ttfit-dataset 1, hardware=hw\n", kRecordHeader),
            P("line 4, point 750rpm, column tone_phase_deg: empty here but set on line 3 (an "
              "optional column is set on all rows of a point or on none: unequal lengths)"));
  EXPECT_EQ(Error("750rpm,750,150,10,locked,0.2,1.0,1,0\n"
                  "750rpm,750,150,10,locked,0.4,1.1,1,nan\n",
                  "# ttfit-dataset 1, hardware=hw\n", kRecordHeader),
            P("line 4, point 750rpm, column tone_phase_deg: value nan must be finite"));
}

// ---- in-memory datasets are validated before writing --------------------------------------

TEST(WriteValidation, RecordAndTonePhase) {
  Dataset d = Small();
  d.points[0].record = {1, 1, 0, 2};
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            std::string("mem: /points/750rpm/record[2]: value 0 ") + kRecordRule);
  d.points[0].record = {1, 2};
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/record: has 2 values but frequency_Hz has 4 (unequal lengths)");
  d.points[0].record.clear();
  d.points[0].tone_phase_deg = {0, 0, 0, 0};
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/tone_phase_deg: is given without record (a tone's excitation "
            "phase belongs to the record it was played in)");
  d.points[0].record = {1, 1, 2, 2};
  EXPECT_NO_THROW(ValidateDataset(d, "mem"));
  d.points[0].tone_phase_deg[3] = kInf;
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/tone_phase_deg[3]: value inf must be finite");
}

TEST(WriteValidation, DuplicatePointId) {
  TempDir dir;
  Dataset d = Small();
  d.points.push_back(d.points[0]);
  EXPECT_EQ(DataErrorOf([&] { WriteDataset(d, dir.File("d.h5")); }),
            dir.File("d.h5") + ": /points/750rpm: duplicate point id \"750rpm\"");
}

TEST(WriteValidation, RecordChannelsAndFs) {
  Dataset d = Small();
  d.points[0].records.push_back(SampleRecord("k1", 32, true, 1));
  d.points[0].records[0].s_in_rpm.pop_back();
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/records/k1/s_in_rpm: has 31 samples but t_in_Nm has 32 "
            "(mismatched channel lengths)");
  d.points[0].records[0] = SampleRecord("k1", 32, true, 1);
  d.points[0].records[0].fs_Hz = -1;
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/records/k1 attribute fs_Hz: value -1 must be > 0");
  d.points[0].records[0].fs_Hz = 50;  // tone 33.4 Hz is above Nyquist
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/records/k1 attribute tones_Hz[2]: value 33.4 must be below "
            "Nyquist fs_Hz/2 = 25");
}

TEST(WriteValidation, IdMustBeAUsableGroupName) {
  Dataset d = Small();
  d.points[0].id = "a/b";
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points (point #1): point id \"a/b\" must not contain '/'");
}

TEST(WriteValidation, EmptyPointWithoutRecords) {
  Dataset d = Small();
  d.points[0].frequency_Hz.clear();
  d.points[0].ttfrf.clear();
  d.points[0].phase_deg.clear();
  d.points[0].coherence.clear();
  EXPECT_EQ(DataErrorOf([&] { ValidateDataset(d, "mem"); }),
            "mem: /points/750rpm/frequency_Hz: is empty and the point has no raw records "
            "(nothing measured)");
}

}  // namespace
}  // namespace ttfit::data::test
