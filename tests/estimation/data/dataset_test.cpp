#include "estimation/data/dataset.hpp"
#include <gtest/gtest.h>
TEST(Dataset, Placeholder) { EXPECT_EQ(ttfit::data::FormatFromPath("a.h5"), ttfit::data::FileFormat::Hdf5); }
