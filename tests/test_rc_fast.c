/* Range coder fast paths (rangecoder.h, *_u and *_fast): the same bytes, the
 * same decoded values and model states as the reference calls, and costs
 * counted in units that convert to exactly the double the reference calls
 * sum, over random scripts of binary decisions (skewed and balanced, so
 * that the models reach their extreme states), direct bits and symbols. */
#include "rangecoder.h"
#include "wftest.h"

#include <string.h>

#define OPS 30000
#define BIT_MODELS 6
#define SYM_MODELS 3

enum {
  OP_BIT,
  OP_DIRECT,
  OP_SYM
};

typedef struct Op {
  int kind;
  uint32_t model, n, value;
} Op;

static Op ops[OPS];
static uint8_t ref_buf[OPS * 8], fast_buf[OPS * 8], plain_buf[OPS * 8];
static const uint32_t sym_sizes[SYM_MODELS] = {2, 17, 32};

static void make_script(uint64_t *rng)
{
  /* per bit model: the probability of a 1, from certain to balanced */
  const double p1[BIT_MODELS] = {0.0, 0.001, 0.1, 0.5, 0.9, 1.0};
  for (size_t i = 0; i < OPS; i++) {
    Op *o = &ops[i];
    uint32_t r = wfrng_below(rng, 10);
    if (r < 6) {
      o->kind = OP_BIT;
      o->model = wfrng_below(rng, BIT_MODELS);
      o->value = wfrng_unit(rng) < p1[o->model];
    } else if (r < 7) {
      o->kind = OP_DIRECT;
      o->n = 1u + wfrng_below(rng, 24);
      o->value = (uint32_t)wfrng_next(rng) & ((1u << o->n) - 1u);
    } else {
      o->kind = OP_SYM;
      o->model = wfrng_below(rng, SYM_MODELS);
      /* skewed: small symbols much more often */
      uint32_t s = wfrng_below(rng, sym_sizes[o->model]);
      o->value = wfrng_unit(rng) < 0.7 ? s / 4u : s;
    }
  }
}

static void check_seed(uint64_t seed)
{
  uint64_t rng = seed;
  make_script(&rng);
  const float *lg = wf_rc_log2();
  WfBitModel rb[BIT_MODELS], fb[BIT_MODELS], pb[BIT_MODELS];
  WfSymModel rs[SYM_MODELS], fs[SYM_MODELS], ps[SYM_MODELS];
  wf_rc_bit_init(rb, BIT_MODELS);
  wf_rc_bit_init(fb, BIT_MODELS);
  wf_rc_bit_init(pb, BIT_MODELS);
  for (unsigned m = 0; m < SYM_MODELS; m++) {
    wf_rc_sym_init(&rs[m], sym_sizes[m]);
    wf_rc_sym_init(&fs[m], sym_sizes[m]);
    wf_rc_sym_init(&ps[m], sym_sizes[m]);
  }
  WfRcEncoder re, fe, pe;
  wf_rc_enc_init(&re, ref_buf, sizeof(ref_buf), lg);
  wf_rc_enc_init(&fe, fast_buf, sizeof(fast_buf), lg);
  wf_rc_enc_init(&pe, plain_buf, sizeof(plain_buf), lg);
  double ref_bits = 0.0;
  uint64_t units = 0;
  for (size_t i = 0; i < OPS; i++) {
    const Op *o = &ops[i];
    if (o->kind == OP_BIT) {
      wf_rc_enc_bit(&re, &rb[o->model], o->value, &ref_bits);
      wf_rc_enc_bit_u(&fe, &fb[o->model], o->value, &units);
      wf_rc_enc_bit_fast(&pe, &pb[o->model], o->value);
    } else if (o->kind == OP_DIRECT) {
      wf_rc_enc_direct(&re, o->value, o->n, &ref_bits);
      wf_rc_enc_direct_fast(&fe, o->value, o->n);
      units += (uint64_t)o->n << 23;
      wf_rc_enc_direct_fast(&pe, o->value, o->n);
    } else {
      wf_rc_enc_sym(&re, &rs[o->model], o->value, &ref_bits);
      wf_rc_enc_sym_u(&fe, &fs[o->model], o->value, &units);
      wf_rc_enc_sym(&pe, &ps[o->model], o->value, &(double){0.0});
    }
  }
  int o1, o2, o3;
  size_t n_ref = wf_rc_enc_finish(&re, &o1);
  size_t n_fast = wf_rc_enc_finish(&fe, &o2);
  size_t n_plain = wf_rc_enc_finish(&pe, &o3);
  CHECK_MSG(!o1 && !o2 && !o3 && n_ref > 0, "seed %llu: overflow", (unsigned long long)seed);
  CHECK_MSG(n_ref == n_fast && !memcmp(ref_buf, fast_buf, n_ref), "seed %llu: _u bytes differ",
            (unsigned long long)seed);
  CHECK_MSG(n_ref == n_plain && !memcmp(ref_buf, plain_buf, n_ref),
            "seed %llu: _fast bytes differ", (unsigned long long)seed);
  CHECK_MSG((double)units * WF_RC_UNIT == ref_bits, "seed %llu: cost %.17g, units give %.17g",
            (unsigned long long)seed, ref_bits, (double)units * WF_RC_UNIT);
  CHECK(!memcmp(rb, fb, sizeof(rb)) && !memcmp(rs, fs, sizeof(rs)));

  /* Decoding: the reference and the fast paths read the same values. */
  wf_rc_bit_init(rb, BIT_MODELS);
  wf_rc_bit_init(fb, BIT_MODELS);
  for (unsigned m = 0; m < SYM_MODELS; m++) {
    wf_rc_sym_init(&rs[m], sym_sizes[m]);
    wf_rc_sym_init(&fs[m], sym_sizes[m]);
  }
  WfRcDecoder rd, fd, pd;
  wf_rc_dec_init(&rd, ref_buf, n_ref, lg);
  wf_rc_dec_init(&fd, ref_buf, n_ref, lg);
  wf_rc_dec_init(&pd, ref_buf, n_ref, lg);
  double dec_bits = 0.0;
  uint64_t dec_units = 0;
  size_t bad = 0;
  wf_rc_bit_init(pb, BIT_MODELS);
  for (unsigned m = 0; m < SYM_MODELS; m++)
    wf_rc_sym_init(&ps[m], sym_sizes[m]);
  for (size_t i = 0; i < OPS; i++) {
    const Op *o = &ops[i];
    uint32_t a, b, c;
    if (o->kind == OP_BIT) {
      a = wf_rc_dec_bit(&rd, &rb[o->model], &dec_bits);
      b = wf_rc_dec_bit_u(&fd, &fb[o->model], &dec_units);
      c = wf_rc_dec_bit_fast(&pd, &pb[o->model]);
    } else if (o->kind == OP_DIRECT) {
      a = wf_rc_dec_direct(&rd, o->n, &dec_bits);
      b = wf_rc_dec_direct_fast(&fd, o->n);
      dec_units += (uint64_t)o->n << 23;
      c = wf_rc_dec_direct_fast(&pd, o->n);
    } else {
      a = wf_rc_dec_sym(&rd, &rs[o->model], &dec_bits);
      b = wf_rc_dec_sym_u(&fd, &fs[o->model], &dec_units);
      c = wf_rc_dec_sym(&pd, &ps[o->model], &(double){0.0});
    }
    bad += a != o->value || b != o->value || c != o->value;
  }
  CHECK_MSG(bad == 0, "seed %llu: %zu values decoded wrongly", (unsigned long long)seed, bad);
  CHECK(wf_rc_dec_finish(&rd) && wf_rc_dec_finish(&fd));
  CHECK_MSG((double)dec_units * WF_RC_UNIT == dec_bits && dec_bits == ref_bits,
            "seed %llu: decoder cost %.17g, units give %.17g", (unsigned long long)seed,
            dec_bits, (double)dec_units * WF_RC_UNIT);
}

/* Corrupt input: the fast symbol decoder flags it as the reference does and
 * leaves the same state. */
static void check_corrupt(void)
{
  uint8_t junk[64];
  uint64_t rng = 99;
  for (unsigned trial = 0; trial < 200; trial++) {
    for (size_t j = 0; j < sizeof(junk); j++)
      junk[j] = (uint8_t)wfrng_next(&rng);
    junk[0] &= 0x7Fu; /* a possible first code */
    WfSymModel a, b;
    wf_rc_sym_init(&a, 17);
    wf_rc_sym_init(&b, 17);
    WfRcDecoder rd, fd;
    wf_rc_dec_init(&rd, junk, sizeof(junk), wf_rc_log2());
    wf_rc_dec_init(&fd, junk, sizeof(junk), wf_rc_log2());
    double bits = 0.0;
    uint64_t units = 0;
    for (unsigned i = 0; i < 40; i++) {
      uint32_t x = wf_rc_dec_sym(&rd, &a, &bits);
      uint32_t y = wf_rc_dec_sym_u(&fd, &b, &units);
      CHECK(x == y && rd.code == fd.code && rd.range == fd.range && rd.error == fd.error);
    }
  }
}

int main(void)
{
  float lg[WF_RC_LOG2_SIZE];
  wf_rc_log2_table(lg);
  CHECK(!memcmp(lg, wf_rc_log2(), sizeof(lg)));
  const uint32_t *u = wf_rc_bit_units_table();
  CHECK((double)u[2048] * WF_RC_UNIT == 1.0 && (double)u[1] * WF_RC_UNIT == 12.0);
  for (uint64_t seed = 1; seed <= 40; seed++)
    check_seed(seed);
  check_corrupt();
  return WFTEST_RESULT();
}
