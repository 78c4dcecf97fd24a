// Internal: the format back ends behind ReadDataset / WriteDataset.
#pragma once

#include "estimation/data/dataset.hpp"

#include <string>

namespace ttfit::data::detail {

// Readers validate; `path` names the file in messages.
Dataset ReadHdf5(const std::string& path);
Dataset ReadCsv(const std::string& path);
Dataset ReadUff(const std::string& path);  // UFF dataset 58, ASCII and binary (58b)

// Writers write to `file` (the tmp file); `name` is used in messages. Input is validated.
void WriteHdf5(const Dataset& dataset, const std::string& file, const std::string& name);
void WriteCsv(const Dataset& dataset, const std::string& file, const std::string& name);
void WriteUff(const Dataset& dataset, const std::string& file, const std::string& name, bool binary);

// Throws DataError "<path>: cannot open: file does not exist" etc. for a missing input.
void RequireInputFile(const std::string& path);

}  // namespace ttfit::data::detail
