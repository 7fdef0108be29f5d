#include "comap/core/memory.hpp"

#include <malloc.h>

namespace comap {

void keep_freed_memory() {
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // trim the heap only past 256 MB free
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // the most glibc takes: blocks below 32 MB come from the heap
}

}  // namespace comap
