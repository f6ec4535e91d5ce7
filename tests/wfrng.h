/* The tests' deterministic random numbers: the core's one generator,
 * splitmix64 (codec/wf_random.h), with the ranges tests need. The state is
 * any 64-bit seed (0 included); a test keeps its own state, so its sequence
 * depends only on its seed. Used by the core tests (wftest.h) and the
 * element tests (gst/wfgsttest.h). */
#ifndef WFRNG_H
#define WFRNG_H

#include "wf_random.h"

#include <stdint.h>

/* The next 64 random bits; advances *state. */
static inline uint64_t wfrng_next(uint64_t *state)
{
  return wf_splitmix64(state);
}

/* Uniform in [0, 1), 53 bits. */
static inline double wfrng_unit(uint64_t *state)
{
  return wf_splitmix64_unit(state);
}

/* In [0, n) for n > 0 (the high bits modulo n: the bias is below 2^-32 n). */
static inline uint32_t wfrng_below(uint64_t *state, uint32_t n)
{
  return (uint32_t)((wfrng_next(state) >> 32) % n);
}

/* In [lo, hi) for lo < hi. */
static inline int32_t wfrng_range(uint64_t *state, int32_t lo, int32_t hi)
{
  return lo + (int32_t)wfrng_below(state, (uint32_t)((int64_t)hi - lo));
}

#endif
