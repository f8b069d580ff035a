#include "fixlag/io/load.hpp"

#include <exception>

namespace fixlag::io {

LoadResult loadFile(const std::string& path, const ReaderOptions& options) {
  LoadResult result;
  try {
    DataReader reader(path, options);
    Epoch epoch;
    ReadStatus status;
    while ((status = reader.nextEpoch(epoch)) == ReadStatus::kOk) result.epochs.push_back(std::move(epoch));
    result.ok = status == ReadStatus::kEndOfInput;
    result.issues = reader.issues();
    result.error = reader.error();
    result.stats = reader.stats();
  } catch (const std::exception& e) {
    result.ok = false;
    result.error = Issue{path, 0, "", 0, std::string("internal error: ") + e.what()};
  }
  return result;
}

}  // namespace fixlag::io
