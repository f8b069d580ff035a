#include "fixlag/io/load.hpp"

#include <exception>

namespace fixlag::io {

Result<LoadedData> loadFile(const std::string& path, const ReaderOptions& options) {
  try {
    LoadedData data;
    DataReader reader(path, options);
    Epoch epoch;
    ReadStatus status;
    while ((status = reader.nextEpoch(epoch)) == ReadStatus::kOk) data.epochs.push_back(std::move(epoch));
    if (status != ReadStatus::kEndOfInput)
      return reader.error() ? reader.error()->toStatus() : Status::internal(path + ": the reader stopped without an error");
    data.issues = reader.issues();
    data.stats = reader.stats();
    return data;
  } catch (const std::exception& e) {  // allocation failure and the like
    return Status::internal(Issue{path, 0, "", 0, std::string("internal error: ") + e.what()}.toString());
  }
}

}  // namespace fixlag::io
