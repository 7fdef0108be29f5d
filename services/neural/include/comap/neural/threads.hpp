#pragma once
// libtorch's threads, set deliberately. libtorch's intra-op count does not
// reach the pool of the BLAS it calls (Debian's libtorch uses OpenBLAS), and
// both pools spinning on the same cores oversubscribe them: measured on two
// cores, one PPO update took 7.8 s with OpenBLAS's own pool and 4.7 s with
// OpenBLAS kept to the calling thread (docs/neural.md).

namespace comap::neural {

/// libtorch's intra-op pool to `threads` (>= 1) and OpenBLAS, where it is the
/// BLAS in use, to one thread per caller. Returns whether OpenBLAS was found.
bool use_threads(int threads);

}  // namespace comap::neural
