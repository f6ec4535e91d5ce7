/* The tests' one deterministic random generator: splitmix64 (Steele, Lea and
 * Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014). The
 * state is any 64-bit seed (0 included); a test keeps its own state, so its
 * sequence depends only on its seed. Used by the core tests (wftest.h) and
 * the element tests (gst/wfgsttest.h). */
#ifndef WFRNG_H
#define WFRNG_H

#include <stdint.h>

/* The next 64 random bits; advances *state. */
static inline uint64_t wfrng_next(uint64_t *state)
{
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* Uniform in [0, 1), 53 bits. */
static inline double wfrng_unit(uint64_t *state)
{
  return (double)(wfrng_next(state) >> 11) * (1.0 / 9007199254740992.0);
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
