/*
 * Internal: the core's one random generator family. splitmix64 (Vigna) for
 * seeding and for the synthetic sources, xoshiro256** (Blackman, Vigna) for
 * the Gilbert model's long loss sequences. Deterministic for a seed on every
 * platform; not for cryptography. Not part of the public API.
 */
#ifndef WF_RANDOM_H
#define WF_RANDOM_H

#include <stdint.h>

/* The next value of the splitmix64 sequence whose state is *x. */
static inline uint64_t wf_splitmix64(uint64_t *x)
{
  uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/* Uniform in [0, 1) with 53 random bits of splitmix64. */
static inline double wf_splitmix64_unit(uint64_t *x)
{
  return (double)(wf_splitmix64(x) >> 11) * 0x1.0p-53;
}

static inline uint64_t wf_rotl64(uint64_t x, int k)
{
  return (x << k) | (x >> (64 - k));
}

/* Seeds a xoshiro256** state with four splitmix64 values of seed. */
static inline void wf_xoshiro_seed(uint64_t s[4], uint64_t seed)
{
  uint64_t x = seed;
  for (int i = 0; i < 4; i++)
    s[i] = wf_splitmix64(&x);
}

static inline uint64_t wf_xoshiro_next(uint64_t s[4])
{
  const uint64_t result = wf_rotl64(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = wf_rotl64(s[3], 45);
  return result;
}

/* Uniform in [0, 1) with 53 random bits of xoshiro256**. */
static inline double wf_xoshiro_unit(uint64_t s[4])
{
  return (double)(wf_xoshiro_next(s) >> 11) * 0x1.0p-53;
}

#endif /* WF_RANDOM_H */
