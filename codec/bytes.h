/*
 * Internal: the byte helpers of every codec file, named by byte order.
 * The frame format (FORMAT.md) and the WFC container are little-endian;
 * the RTP payload format (docs/rtp-payload.md) is big-endian, network
 * order. The callers check lengths before they read. Not part of the
 * public API.
 */
#ifndef WF_BYTES_H
#define WF_BYTES_H

#include <stdint.h>
#include <string.h>

static inline void wf_put_le16(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}

static inline void wf_put_le24(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
  p[2] = (uint8_t)(v >> 16);
}

static inline void wf_put_le32(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
  p[2] = (uint8_t)(v >> 16);
  p[3] = (uint8_t)(v >> 24);
}

static inline uint32_t wf_get_le16(const uint8_t *p)
{
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8);
}

static inline uint32_t wf_get_le24(const uint8_t *p)
{
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16);
}

static inline uint32_t wf_get_le32(const uint8_t *p)
{
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
         ((uint32_t)p[3] << 24);
}

/* A binary32 as its bit pattern, little-endian. */
static inline void wf_put_lef32(uint8_t *p, float f)
{
  uint32_t bits;
  memcpy(&bits, &f, 4);
  wf_put_le32(p, bits);
}

static inline float wf_get_lef32(const uint8_t *p)
{
  uint32_t bits = wf_get_le32(p);
  float f;
  memcpy(&f, &bits, 4);
  return f;
}

static inline void wf_put_be16(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)(v >> 8);
  p[1] = (uint8_t)v;
}

static inline void wf_put_be32(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)(v >> 24);
  p[1] = (uint8_t)(v >> 16);
  p[2] = (uint8_t)(v >> 8);
  p[3] = (uint8_t)v;
}

static inline uint32_t wf_get_be16(const uint8_t *p)
{
  return ((uint32_t)p[0] << 8) | p[1];
}

static inline uint32_t wf_get_be32(const uint8_t *p)
{
  return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

#endif /* WF_BYTES_H */
