/* Range coder: the out-of-line parts (FORMAT.md, "Entropy coding"). */
#include "rangecoder.h"

#include <math.h>
#include <threads.h>

void wf_rc_log2_table(float *table)
{
  table[0] = 0.0f;
  for (uint32_t i = 1; i < WF_RC_LOG2_SIZE; i++)
    table[i] = (float)log2((double)i);
}

/* The one table of the process, filled on first use (C11 call_once: no
 * lock after that, safe from any thread). */
static float log2_shared[WF_RC_LOG2_SIZE];
static once_flag log2_once = ONCE_FLAG_INIT;

static void log2_fill(void)
{
  wf_rc_log2_table(log2_shared);
}

const float *wf_rc_log2(void)
{
  call_once(&log2_once, log2_fill);
  return log2_shared;
}

void wf_rc_sym_init(WfSymModel *m, uint32_t num_symbols)
{
  m->num_symbols = num_symbols;
  m->total = num_symbols;
  for (uint32_t i = 0; i < WF_RC_MAX_SYMBOLS; i++)
    m->freq[i] = i < num_symbols ? 1u : 0u;
}

void wf_rc_enc_init(WfRcEncoder *e, uint8_t *buf, size_t capacity, const float *log2)
{
  e->low = 0;
  e->range = 0xFFFFFFFFu;
  e->pending = 0;
  e->cache = 0;
  e->started = 0;
  e->buf = buf;
  e->capacity = capacity;
  e->pos = 0;
  e->log2 = log2;
}

size_t wf_rc_enc_finish(WfRcEncoder *e, int *overflow)
{
  /* Push out the cached byte, the pending 0xFF run and the four bytes of
   * low: the decoder then reads exactly the bytes written. */
  for (unsigned i = 0; i < WF_RC_FLUSH_BYTES + 1u; i++)
    wf_rc_enc_shift(e);
  if (e->pos > e->capacity) {
    *overflow = 1;
    return 0;
  }
  *overflow = 0;
  return e->pos;
}

void wf_rc_dec_init(WfRcDecoder *d, const uint8_t *buf, size_t size, const float *log2)
{
  d->buf = buf;
  d->size = size;
  d->pos = 0;
  d->error = 0;
  d->log2 = log2;
  d->range = 0xFFFFFFFFu;
  d->code = 0;
  for (unsigned i = 0; i < 4; i++)
    d->code = (d->code << 8) | wf_rc_dec_byte(d);
  /* The code always lies below the range; 0xFFFFFFFF cannot start a stream. */
  if (d->code >= d->range)
    d->error = 1;
}

int wf_rc_dec_finish(const WfRcDecoder *d)
{
  return !d->error && d->pos == d->size;
}
