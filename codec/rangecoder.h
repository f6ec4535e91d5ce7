/*
 * Internal: a 32-bit range coder with carry propagation (the byte-oriented
 * "low/range/cache" scheme of Subbotin and LZMA, an instance of the
 * Moffat/Neal/Witten arithmetic coder) and its adaptive models. Specified in
 * FORMAT.md, "Entropy coding". Not part of the public API.
 *
 * The coder functions are static inline: they sit in the per-sample loops.
 * Every coding call adds the decision's ideal code length -log2(p) to *bits,
 * read from a log2 table (wf_rc_log2_table) so that no libm call is made per
 * decision. The encoder never writes past its capacity (it counts what it
 * would have written); the decoder never reads past its input (bytes past
 * the end read as zero and are counted, so that wf_rc_dec_finish can reject
 * both truncated input and trailing bytes).
 */
#ifndef WF_RANGECODER_H
#define WF_RANGECODER_H

#include <stddef.h>
#include <stdint.h>

/* Binary models: the probability of a 0 in units of 2^-12. */
#define WF_RC_PROB_BITS 12u
#define WF_RC_PROB_ONE (1u << WF_RC_PROB_BITS)
#define WF_RC_PROB_INIT (WF_RC_PROB_ONE / 2u)
/* Adaptation rate: p += (1 - p) >> shift after a 0, p -= p >> shift after a
 * 1. 4 keeps p within [15, 4081]: a decision never costs more than 8.1 bits. */
#define WF_RC_ADAPT_SHIFT 4u
#define WF_RC_BIT_MAX_BITS 9u /* an upper bound of one binary decision's cost */

/* Multi-symbol models: frequency counts, +INC per coded symbol, halved when
 * the total exceeds LIMIT (so the total never exceeds LIMIT when coding). */
#define WF_RC_MAX_SYMBOLS 32u
#define WF_RC_FREQ_INC 24u
#define WF_RC_FREQ_LIMIT (1u << 13)
#define WF_RC_SYM_MAX_BITS 14u /* log2(LIMIT) + 1: an upper bound of one symbol's cost */

#define WF_RC_TOP (1u << 24)
#define WF_RC_FLUSH_BYTES 4u /* bytes the termination adds */

/* log2(i) for i in [0, WF_RC_LOG2_SIZE), entry 0 unused. */
#define WF_RC_LOG2_SIZE (WF_RC_FREQ_LIMIT + 1u)

typedef uint16_t WfBitModel;

typedef struct WfSymModel {
  uint32_t num_symbols;
  uint32_t total;
  uint16_t freq[WF_RC_MAX_SYMBOLS];
} WfSymModel;

typedef struct WfRcEncoder {
  uint64_t low; /* 33 significant bits: bit 32 is a pending carry */
  uint32_t range;
  uint32_t pending; /* 0xFF bytes waiting for a possible carry */
  uint8_t cache;    /* the byte before them */
  uint8_t started;  /* the first cache byte is always 0 and is not written */
  uint8_t *buf;
  size_t capacity;
  size_t pos; /* bytes produced, possibly > capacity: then the output overflowed */
  const float *log2;
  const uint32_t *units; /* wf_rc_bit_units_table() */
} WfRcEncoder;

typedef struct WfRcDecoder {
  uint32_t range;
  uint32_t code; /* stream value minus the encoder's low, within the window */
  const uint8_t *buf;
  size_t size;
  size_t pos; /* bytes consumed, possibly > size: then the input was short */
  int error;  /* set on an impossible code value */
  const float *log2;
  const uint32_t *units; /* wf_rc_bit_units_table() */
} WfRcDecoder;

/* Fills table[0 .. WF_RC_LOG2_SIZE-1] with log2(i) (table[0] = 0). */
void wf_rc_log2_table(float *table);
/* The same table, filled once per process on first use (thread-safe); what
 * every coder should point at. */
const float *wf_rc_log2(void);
/* [p]: the cost of a binary decision of probability p / WF_RC_PROB_ONE,
 * WF_RC_PROB_BITS - log2[p], in units (WF_RC_UNIT, below), p in 0..ONE. */
const uint32_t *wf_rc_bit_units_table(void);

/* Fresh model states. num_symbols is 2..WF_RC_MAX_SYMBOLS. */
static inline void wf_rc_bit_init(WfBitModel *m, size_t count)
{
  for (size_t i = 0; i < count; i++)
    m[i] = (WfBitModel)WF_RC_PROB_INIT;
}
void wf_rc_sym_init(WfSymModel *m, uint32_t num_symbols);

/* ------------------------------------------------------------ encoder */

void wf_rc_enc_init(WfRcEncoder *e, uint8_t *buf, size_t capacity, const float *log2);
/* Terminates the stream. Returns the bytes written, or 0 with *overflow set
 * when they did not fit the capacity. */
size_t wf_rc_enc_finish(WfRcEncoder *e, int *overflow);

static inline void wf_rc_enc_put(WfRcEncoder *e, uint32_t byte)
{
  if (e->pos < e->capacity)
    e->buf[e->pos] = (uint8_t)byte;
  e->pos++;
}

static inline void wf_rc_enc_shift(WfRcEncoder *e)
{
  if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
    uint32_t carry = (uint32_t)(e->low >> 32);
    if (e->started)
      wf_rc_enc_put(e, (uint32_t)e->cache + carry);
    e->started = 1;
    for (; e->pending; e->pending--)
      wf_rc_enc_put(e, 0xFFu + carry);
    e->cache = (uint8_t)(e->low >> 24);
  } else {
    e->pending++;
  }
  e->low = (e->low & 0x00FFFFFFu) << 8;
}

static inline void wf_rc_enc_normalize(WfRcEncoder *e)
{
  while (e->range < WF_RC_TOP) {
    e->range <<= 8;
    wf_rc_enc_shift(e);
  }
}

/* One binary decision whose 0 has probability p / WF_RC_PROB_ONE (0 < p <
 * WF_RC_PROB_ONE): the step every binary model of every profile codes
 * with. */
static inline void wf_rc_enc_p(WfRcEncoder *e, uint32_t p, unsigned bit)
{
  uint32_t bound = (e->range >> WF_RC_PROB_BITS) * p;
  if (!bit) {
    e->range = bound;
  } else {
    e->low += bound;
    e->range -= bound;
  }
  wf_rc_enc_normalize(e);
}

/* The cost of that decision, -log2 of its probability. */
static inline float wf_rc_p_bits(const float *log2, uint32_t p, unsigned bit)
{
  return WF_RC_PROB_BITS - log2[bit ? WF_RC_PROB_ONE - p : p];
}

static inline void wf_rc_bit_update(WfBitModel *m, unsigned bit)
{
  uint32_t p = *m;
  *m = (WfBitModel)(bit ? p - (p >> WF_RC_ADAPT_SHIFT)
                        : p + ((WF_RC_PROB_ONE - p) >> WF_RC_ADAPT_SHIFT));
}

static inline void wf_rc_enc_bit(WfRcEncoder *e, WfBitModel *m, unsigned bit, double *bits)
{
  *bits += wf_rc_p_bits(e->log2, *m, bit);
  wf_rc_enc_p(e, *m, bit);
  wf_rc_bit_update(m, bit);
}

/* n equiprobable bits of value, most significant first, n <= 24. */
static inline void wf_rc_enc_direct(WfRcEncoder *e, uint32_t value, unsigned n, double *bits)
{
  *bits += n;
  while (n--) {
    e->range >>= 1;
    if ((value >> n) & 1u)
      e->low += e->range;
    wf_rc_enc_normalize(e);
  }
}

static inline void wf_rc_sym_update(WfSymModel *m, uint32_t s)
{
  m->freq[s] = (uint16_t)(m->freq[s] + WF_RC_FREQ_INC);
  m->total += WF_RC_FREQ_INC;
  if (m->total > WF_RC_FREQ_LIMIT) {
    uint32_t t = 0;
    for (uint32_t i = 0; i < m->num_symbols; i++) {
      m->freq[i] = (uint16_t)((m->freq[i] + 1u) >> 1);
      t += m->freq[i];
    }
    m->total = t;
  }
}

/* s < m->num_symbols. */
static inline void wf_rc_enc_sym(WfRcEncoder *e, WfSymModel *m, uint32_t s, double *bits)
{
  uint32_t cum = 0;
  for (uint32_t i = 0; i < s; i++)
    cum += m->freq[i];
  uint32_t r = e->range / m->total;
  e->low += (uint64_t)r * cum;
  e->range = r * m->freq[s];
  *bits += e->log2[m->total] - e->log2[m->freq[s]];
  wf_rc_sym_update(m, s);
  wf_rc_enc_normalize(e);
}

/* Fast paths: the same decisions, models and bytes as the calls above.
 * The _u calls count each decision's cost in whole units of 2^-23 bits
 * (WF_RC_UNIT) in an integer rather than adding it to a double: every term
 * the calls above add (WF_RC_PROB_BITS minus a log2 table entry, or the
 * difference of two entries, rounded to binary32, or a count of direct
 * bits) is a whole multiple of 2^-23 below 2^5, so that their double sum is
 * exact up to 2^30 bits and units * WF_RC_UNIT is the very same double,
 * whatever the order. The _fast calls count nothing. */
#define WF_RC_UNIT 0x1p-23

/* A binary32 cost term, as the calls above add it, in units (< 2^28). */
static inline uint64_t wf_rc_units(float bits)
{
  return (uint32_t)(int32_t)(bits * 0x1p23f);
}

/* wf_rc_enc_bit without the cost. */
static inline void wf_rc_enc_bit_fast(WfRcEncoder *e, WfBitModel *m, unsigned bit)
{
  wf_rc_enc_p(e, *m, bit);
  wf_rc_bit_update(m, bit);
}

/* wf_rc_enc_bit with the cost added to *units. */
static inline void wf_rc_enc_bit_u(WfRcEncoder *e, WfBitModel *m, unsigned bit,
                                   uint64_t *units)
{
  uint32_t p = *m;
  *units += e->units[bit ? WF_RC_PROB_ONE - p : p];
  wf_rc_enc_bit_fast(e, m, bit);
}

/* wf_rc_enc_direct without the cost (n bits: n << 23 units). */
static inline void wf_rc_enc_direct_fast(WfRcEncoder *e, uint32_t value, unsigned n)
{
  while (n--) {
    e->range >>= 1;
    e->low += e->range & (0u - ((value >> n) & 1u));
    wf_rc_enc_normalize(e);
  }
}

/* wf_rc_enc_sym with the cost added to *units. */
static inline void wf_rc_enc_sym_u(WfRcEncoder *e, WfSymModel *m, uint32_t s, uint64_t *units)
{
  uint32_t cum = 0;
  for (uint32_t i = 0; i < s; i++)
    cum += m->freq[i];
  uint32_t r = e->range / m->total;
  e->low += (uint64_t)r * cum;
  e->range = r * m->freq[s];
  *units += wf_rc_units(e->log2[m->total] - e->log2[m->freq[s]]);
  wf_rc_sym_update(m, s);
  wf_rc_enc_normalize(e);
}

/* ------------------------------------------------------------ decoder */

void wf_rc_dec_init(WfRcDecoder *d, const uint8_t *buf, size_t size, const float *log2);
/* 1 when the whole input was consumed exactly (no byte missing, none left
 * over) and no impossible code value was met; 0 otherwise. */
int wf_rc_dec_finish(const WfRcDecoder *d);
/* 1 once the decoder has read past the end of its input or met an
 * impossible code value: decoding further is pointless. */
static inline int wf_rc_dec_failed(const WfRcDecoder *d)
{
  return d->error || d->pos > d->size;
}

static inline uint32_t wf_rc_dec_byte(WfRcDecoder *d)
{
  uint32_t b = d->pos < d->size ? d->buf[d->pos] : 0u;
  d->pos++;
  return b;
}

static inline void wf_rc_dec_normalize(WfRcDecoder *d)
{
  while (d->range < WF_RC_TOP) {
    d->range <<= 8;
    d->code = (d->code << 8) | wf_rc_dec_byte(d);
  }
}

/* The decoder's side of wf_rc_enc_p. */
static inline unsigned wf_rc_dec_p(WfRcDecoder *d, uint32_t p)
{
  uint32_t bound = (d->range >> WF_RC_PROB_BITS) * p;
  unsigned bit;
  if (d->code < bound) {
    d->range = bound;
    bit = 0;
  } else {
    d->code -= bound;
    d->range -= bound;
    bit = 1;
  }
  wf_rc_dec_normalize(d);
  return bit;
}

static inline unsigned wf_rc_dec_bit(WfRcDecoder *d, WfBitModel *m, double *bits)
{
  uint32_t p = *m;
  unsigned bit = wf_rc_dec_p(d, p);
  *bits += wf_rc_p_bits(d->log2, p, bit);
  wf_rc_bit_update(m, bit);
  return bit;
}

static inline uint32_t wf_rc_dec_direct(WfRcDecoder *d, unsigned n, double *bits)
{
  uint32_t v = 0;
  *bits += n;
  while (n--) {
    d->range >>= 1;
    uint32_t b = d->code >= d->range;
    d->code -= d->range & (0u - b);
    v = (v << 1) | b;
    wf_rc_dec_normalize(d);
  }
  return v;
}

static inline uint32_t wf_rc_dec_sym(WfRcDecoder *d, WfSymModel *m, double *bits)
{
  uint32_t r = d->range / m->total;
  uint32_t v = d->code / r;
  if (v >= m->total) {
    /* A valid stream keeps code < r * total; only corrupt input gets here. */
    d->error = 1;
    v = m->total - 1u;
  }
  uint32_t s = 0, cum = 0;
  while (cum + m->freq[s] <= v) {
    cum += m->freq[s];
    s++;
  }
  d->code -= r * cum;
  d->range = r * m->freq[s];
  *bits += d->log2[m->total] - d->log2[m->freq[s]];
  wf_rc_sym_update(m, s);
  wf_rc_dec_normalize(d);
  return s;
}

/* Fast paths of the decoder: as the encoder's. */
static inline unsigned wf_rc_dec_bit_fast(WfRcDecoder *d, WfBitModel *m)
{
  unsigned bit = wf_rc_dec_p(d, *m);
  wf_rc_bit_update(m, bit);
  return bit;
}

static inline unsigned wf_rc_dec_bit_u(WfRcDecoder *d, WfBitModel *m, uint64_t *units)
{
  uint32_t p = *m;
  unsigned bit = wf_rc_dec_p(d, p);
  *units += d->units[bit ? WF_RC_PROB_ONE - p : p];
  wf_rc_bit_update(m, bit);
  return bit;
}

static inline uint32_t wf_rc_dec_direct_fast(WfRcDecoder *d, unsigned n)
{
  uint32_t v = 0;
  while (n--) {
    d->range >>= 1;
    uint32_t b = d->code >= d->range;
    d->code -= d->range & (0u - b);
    v = (v << 1) | b;
    wf_rc_dec_normalize(d);
  }
  return v;
}

/* The symbol is the s with r cum(s) <= code < r cum(s + 1), r = range /
 * total, found by multiplying (r cum <= code exactly when cum <= code / r):
 * one division fewer than wf_rc_dec_sym on the coder's critical path. */
static inline uint32_t wf_rc_dec_sym_u(WfRcDecoder *d, WfSymModel *m, uint64_t *units)
{
  uint32_t r = d->range / m->total;
  uint32_t s = 0, below = 0, next = r * m->freq[0];
  if (d->code < r * m->total) {
    while (next <= d->code) {
      below = next;
      next += r * m->freq[++s];
    }
  } else {
    /* Only corrupt input: as wf_rc_dec_sym, the last symbol. */
    d->error = 1;
    uint32_t cum = 0, v = m->total - 1u;
    while (cum + m->freq[s] <= v) {
      cum += m->freq[s];
      s++;
    }
    below = r * cum;
  }
  d->code -= below;
  d->range = r * m->freq[s];
  *units += wf_rc_units(d->log2[m->total] - d->log2[m->freq[s]]);
  wf_rc_sym_update(m, s);
  wf_rc_dec_normalize(d);
  return s;
}

#endif /* WF_RANGECODER_H */
