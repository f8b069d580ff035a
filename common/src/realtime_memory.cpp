#include "fixlag/common/realtime_memory.hpp"

#include <malloc.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

namespace fixlag {

Status prepareRealTimeMemory(const RealTimeMemoryOptions& options) {
  // Blocks above the mmap threshold would each be a fresh mapping (faulted
  // on first touch, unmapped on free): keep every block in the heap.
  if (mallopt(M_MMAP_MAX, 0) != 1) return Status::internal("mallopt(M_MMAP_MAX, 0) was refused");
  // Never trim the heap's top, so that prefaulted pages stay resident.
  if (mallopt(M_TRIM_THRESHOLD, -1) != 1) return Status::internal("mallopt(M_TRIM_THRESHOLD, -1) was refused");
  if (options.lock && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    return Status::invalidArgument(std::string("mlockall failed (") + std::strerror(errno) +
                                   "); run with CAP_IPC_LOCK or raise RLIMIT_MEMLOCK (ulimit -l), or do not lock");
  if (options.prefault_bytes == 0) return Status::success();
  auto* block = static_cast<volatile char*>(std::malloc(options.prefault_bytes));
  if (!block)
    return Status::invalidArgument("cannot allocate " + std::to_string(options.prefault_bytes >> 20) +
                                   " MB to prefault; ask for less");
  // One write a page makes each page resident; freeing keeps them in the heap.
  for (std::size_t i = 0; i < options.prefault_bytes; i += 4096) block[i] = 0;
  std::free(const_cast<char*>(block));
  return Status::success();
}

}  // namespace fixlag
