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

/* The tables of the process, filled on first use (C11 call_once: no lock
 * after that, safe from any thread). */
static float log2_shared[WF_RC_LOG2_SIZE];
static uint32_t bit_units_shared[WF_RC_PROB_ONE + 1u];
static once_flag tables_once = ONCE_FLAG_INIT;

static void tables_fill(void)
{
  wf_rc_log2_table(log2_shared);
  for (uint32_t p = 0; p <= WF_RC_PROB_ONE; p++)
    bit_units_shared[p] = (uint32_t)wf_rc_units(WF_RC_PROB_BITS - log2_shared[p]);
}

const float *wf_rc_log2(void)
{
  call_once(&tables_once, tables_fill);
  return log2_shared;
}

const uint32_t *wf_rc_bit_units_table(void)
{
  call_once(&tables_once, tables_fill);
  return bit_units_shared;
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
  e->units = wf_rc_bit_units_table();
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
  d->units = wf_rc_bit_units_table();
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
