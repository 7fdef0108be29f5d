#pragma once

namespace comap {

/// Keeps the memory a step frees in the process for the next step. By
/// default glibc serves blocks of 128 kB and more (a 480 x 480 distance field
/// is 900 kB) with a fresh mmap and gives freed memory at the top of the heap
/// back to the kernel, so every plan faulted its fields in again, page by
/// page: 127,000 page faults in one mp3d-middle episode, 11,000 with this,
/// and the first episode of a process planned four times slower than the
/// ones after it (glibc raises its thresholds only as big blocks are freed).
/// Call once at the start of a program (the services, the comap command,
/// the benchmarks); it is process-wide.
void keep_freed_memory();

}  // namespace comap
