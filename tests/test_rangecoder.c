/* Range coder: random round trips over many seeds, edge probabilities, exact
 * byte consumption, truncation, trailing bytes, output overflow. */
#include "rangecoder.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

static uint64_t rng_state;

enum {
  OP_BIT,
  OP_DIRECT,
  OP_SYM
};

typedef struct Op {
  int kind;
  uint32_t model; /* bit model or sym model index */
  uint32_t n;     /* direct: bit count */
  uint32_t value;
} Op;

#define MAX_OPS 20000
#define NUM_BIT_MODELS 8
#define NUM_SYM_MODELS 4

static Op ops[MAX_OPS];
static uint8_t buf[MAX_OPS * 8 + 64];
static float lg[WF_RC_LOG2_SIZE];

typedef struct Script {
  size_t count;
  uint32_t sym_sizes[NUM_SYM_MODELS];
} Script;

/* A random mix of decisions: bit models with probabilities from 1e-5 to
 * 1 - 1e-5, direct bits of 1..24, symbols from skewed distributions. */
static void make_script(Script *sc, size_t count)
{
  double pbit[NUM_BIT_MODELS];
  for (unsigned i = 0; i < NUM_BIT_MODELS; i++) {
    double e = -5.0 * wfrng_unit(&rng_state);
    pbit[i] = wfrng_next(&rng_state) & 1 ? pow(10.0, e) : 1.0 - pow(10.0, e);
  }
  double skew[NUM_SYM_MODELS];
  for (unsigned i = 0; i < NUM_SYM_MODELS; i++) {
    sc->sym_sizes[i] = 2u + (uint32_t)(wfrng_next(&rng_state) % (WF_RC_MAX_SYMBOLS - 1u));
    skew[i] = 4.0 * wfrng_unit(&rng_state);
  }
  sc->count = count;
  for (size_t k = 0; k < count; k++) {
    Op *op = &ops[k];
    uint64_t r = wfrng_next(&rng_state) % 10;
    if (r < 6) {
      op->kind = OP_BIT;
      op->model = (uint32_t)(wfrng_next(&rng_state) % NUM_BIT_MODELS);
      op->value = wfrng_unit(&rng_state) < pbit[op->model];
    } else if (r < 7) {
      op->kind = OP_DIRECT;
      op->n = 1u + (uint32_t)(wfrng_next(&rng_state) % 24u);
      op->value = (uint32_t)wfrng_next(&rng_state) & ((1u << op->n) - 1u);
    } else {
      op->kind = OP_SYM;
      op->model = (uint32_t)(wfrng_next(&rng_state) % NUM_SYM_MODELS);
      /* skewed: small symbols more likely */
      double u = pow(wfrng_unit(&rng_state), 1.0 + skew[op->model]);
      op->value = (uint32_t)(u * sc->sym_sizes[op->model]);
      if (op->value >= sc->sym_sizes[op->model])
        op->value = sc->sym_sizes[op->model] - 1u;
    }
  }
}

static size_t encode_script(const Script *sc, uint8_t *out, size_t cap, int *overflow,
                            double *bits)
{
  WfBitModel bm[NUM_BIT_MODELS];
  WfSymModel sm[NUM_SYM_MODELS];
  wf_rc_bit_init(bm, NUM_BIT_MODELS);
  for (unsigned i = 0; i < NUM_SYM_MODELS; i++)
    wf_rc_sym_init(&sm[i], sc->sym_sizes[i]);
  WfRcEncoder e;
  wf_rc_enc_init(&e, out, cap, lg);
  *bits = 0.0;
  for (size_t k = 0; k < sc->count; k++) {
    const Op *op = &ops[k];
    if (op->kind == OP_BIT)
      wf_rc_enc_bit(&e, &bm[op->model], op->value, bits);
    else if (op->kind == OP_DIRECT)
      wf_rc_enc_direct(&e, op->value, op->n, bits);
    else
      wf_rc_enc_sym(&e, &sm[op->model], op->value, bits);
  }
  return wf_rc_enc_finish(&e, overflow);
}

/* Returns the index of the first mismatching op, sc->count when all decode
 * right; *finished gets wf_rc_dec_finish, *consumed the bytes read. */
static size_t decode_script(const Script *sc, const uint8_t *in, size_t size, int *finished,
                            size_t *consumed, double *bits)
{
  WfBitModel bm[NUM_BIT_MODELS];
  WfSymModel sm[NUM_SYM_MODELS];
  wf_rc_bit_init(bm, NUM_BIT_MODELS);
  for (unsigned i = 0; i < NUM_SYM_MODELS; i++)
    wf_rc_sym_init(&sm[i], sc->sym_sizes[i]);
  WfRcDecoder d;
  wf_rc_dec_init(&d, in, size, lg);
  size_t bad = sc->count;
  *bits = 0.0;
  for (size_t k = 0; k < sc->count; k++) {
    const Op *op = &ops[k];
    uint32_t v;
    if (op->kind == OP_BIT)
      v = wf_rc_dec_bit(&d, &bm[op->model], bits);
    else if (op->kind == OP_DIRECT)
      v = wf_rc_dec_direct(&d, op->n, bits);
    else
      v = wf_rc_dec_sym(&d, &sm[op->model], bits);
    if (v != op->value && bad == sc->count)
      bad = k;
  }
  *finished = wf_rc_dec_finish(&d);
  *consumed = d.pos;
  return bad;
}

static void test_random_round_trips(void)
{
  for (uint64_t seed = 1; seed <= 300; seed++) {
    rng_state = seed * 1000003u;
    Script sc;
    size_t count = 1 + (size_t)(wfrng_next(&rng_state) % (seed % 10 == 0 ? MAX_OPS : 2000));
    make_script(&sc, count);
    int overflow = 1;
    double ebits, dbits;
    size_t n = encode_script(&sc, buf, sizeof(buf), &overflow, &ebits);
    CHECK_MSG(!overflow && n >= WF_RC_FLUSH_BYTES, "seed %llu", (unsigned long long)seed);
    int fin = 0;
    size_t consumed = 0;
    size_t bad = decode_script(&sc, buf, n, &fin, &consumed, &dbits);
    CHECK_MSG(bad == sc.count, "seed %llu: op %zu of %zu decoded wrong",
              (unsigned long long)seed, bad, sc.count);
    CHECK_MSG(fin && consumed == n, "seed %llu: consumed %zu of %zu bytes",
              (unsigned long long)seed, consumed, n);
    CHECK_MSG(ebits == dbits, "seed %llu: encoder and decoder bit counts differ",
              (unsigned long long)seed);
    /* The coded size is the ideal code length plus the termination:
     * 8 * bytes - bits lies in [24, 32] up to rounding of the models. */
    double slack = 8.0 * (double)n - ebits;
    CHECK_MSG(slack > 23.0 - 1e-3 * ebits && slack < 33.0 + 1e-3 * ebits,
              "seed %llu: %zu bytes for %.1f ideal bits", (unsigned long long)seed, n, ebits);

    /* Every truncation fails, and so does a trailing byte. */
    size_t step = n > 64 ? n / 32 : 1;
    for (size_t len = 0; len < n; len += (len + 8 < n ? step : 1)) {
      decode_script(&sc, buf, len, &fin, &consumed, &dbits);
      CHECK_MSG(!fin, "seed %llu: prefix %zu of %zu accepted", (unsigned long long)seed, len,
                n);
    }
    buf[n] = (uint8_t)wfrng_next(&rng_state);
    decode_script(&sc, buf, n + 1, &fin, &consumed, &dbits);
    CHECK_MSG(!fin, "seed %llu: trailing byte accepted", (unsigned long long)seed);

    /* Output overflow: reported, and nothing written past the capacity. */
    if (n > 8) {
      size_t cap = n - 1 - (size_t)(wfrng_next(&rng_state) % (n / 2));
      memset(buf, 0xA5, sizeof(buf));
      size_t m = encode_script(&sc, buf, cap, &overflow, &ebits);
      CHECK_MSG(overflow && m == 0, "seed %llu: overflow not reported",
                (unsigned long long)seed);
      for (size_t j = cap; j < cap + 16; j++)
        CHECK_MSG(buf[j] == 0xA5, "seed %llu: wrote past capacity", (unsigned long long)seed);
    }
  }
}

/* Runs of one bit value push the probability to its bound; the coder must
 * stay exact there and a run of 2^17 certain bits must cost little. */
static void test_edge_probabilities(void)
{
  for (unsigned pattern = 0; pattern < 4; pattern++) {
    Script sc;
    memset(&sc, 0, sizeof(sc));
    for (unsigned i = 0; i < NUM_SYM_MODELS; i++)
      sc.sym_sizes[i] = i == 0 ? 2u : WF_RC_MAX_SYMBOLS;
    sc.count = MAX_OPS;
    for (size_t k = 0; k < sc.count; k++) {
      Op *op = &ops[k];
      op->kind = pattern == 3 ? OP_SYM : OP_BIT;
      op->model = pattern == 3 ? 1u : 0u;
      switch (pattern) {
      case 0:
        op->value = 0;
        break; /* all zeros */
      case 1:
        op->value = 1;
        break; /* all ones */
      case 2:
        op->value = (k % 997) == 0;
        break; /* rare surprise */
      default:
        op->value = k % 1000 == 999 ? 0 : WF_RC_MAX_SYMBOLS - 1u;
        break;
      }
    }
    int overflow, fin;
    double ebits, dbits;
    size_t consumed;
    size_t n = encode_script(&sc, buf, sizeof(buf), &overflow, &ebits);
    size_t bad = decode_script(&sc, buf, n, &fin, &consumed, &dbits);
    CHECK_MSG(!overflow && bad == sc.count && fin && consumed == n,
              "pattern %u: round trip failed (op %zu)", pattern, bad);
    if (pattern < 2) {
      /* p saturates at 4081/4096: 0.0053 bits per decision. */
      CHECK_MSG(n < 80, "pattern %u: %zu bytes for %d certain bits", pattern, n, MAX_OPS);
    }
  }
  /* Direct bits at their widest, and an empty stream. */
  Script sc;
  memset(&sc, 0, sizeof(sc));
  for (unsigned i = 0; i < NUM_SYM_MODELS; i++)
    sc.sym_sizes[i] = 2;
  sc.count = 1000;
  for (size_t k = 0; k < sc.count; k++) {
    ops[k].kind = OP_DIRECT;
    ops[k].n = 24;
    ops[k].value = k & 1 ? 0xFFFFFFu : (uint32_t)(k * 2654435761u) & 0xFFFFFFu;
  }
  int overflow, fin;
  double ebits, dbits;
  size_t consumed;
  size_t n = encode_script(&sc, buf, sizeof(buf), &overflow, &ebits);
  size_t bad = decode_script(&sc, buf, n, &fin, &consumed, &dbits);
  CHECK(!overflow && bad == sc.count && fin && consumed == n);
  CHECK(n == 3000 + WF_RC_FLUSH_BYTES || n == 3000 + WF_RC_FLUSH_BYTES - 1);
  sc.count = 0;
  n = encode_script(&sc, buf, sizeof(buf), &overflow, &ebits);
  CHECK(!overflow && n == WF_RC_FLUSH_BYTES);
  decode_script(&sc, buf, n, &fin, &consumed, &dbits);
  CHECK(fin && consumed == n);
  /* A stream cannot start with code 0xFFFFFFFF. */
  memset(buf, 0xFF, 4);
  decode_script(&sc, buf, 4, &fin, &consumed, &dbits);
  CHECK(!fin);
}

/* A carry must ripple through a long run of 0xFF bytes. */
static void test_carry(void)
{
  int ok = 0;
  for (uint64_t seed = 1; seed <= 2000 && !ok; seed++) {
    rng_state = seed;
    Script sc;
    make_script(&sc, 400);
    int overflow, fin;
    double ebits, dbits;
    size_t consumed;
    size_t n = encode_script(&sc, buf, sizeof(buf), &overflow, &ebits);
    size_t bad = decode_script(&sc, buf, n, &fin, &consumed, &dbits);
    CHECK_MSG(bad == sc.count && fin, "seed %llu", (unsigned long long)seed);
    for (size_t j = 0; j + 1 < n; j++)
      if (buf[j] == 0xFF && buf[j + 1] == 0xFF)
        ok = 1;
  }
  CHECK_MSG(ok, "no stream with a 0xFF run found");
}

int main(void)
{
  wf_rc_log2_table(lg);
  CHECK(lg[1] == 0.0f && lg[8] == 3.0f && lg[WF_RC_FREQ_LIMIT] == 13.0f);
  test_random_round_trips();
  test_edge_probabilities();
  test_carry();
  return WFTEST_RESULT();
}
