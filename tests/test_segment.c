/* The segment mode (codec/segment.c, FORMAT.md "Segment mode"): round trips
 * within the error bound, units and flush, a sequence shorter than a
 * segment, loss of basis and frame units, truncated and corrupt units,
 * old decoders, the container. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wireframe.h"
#include "wf_sim.h"
#include "wftest.h"

/* A coded sequence: the units back to back. */
typedef struct Coded {
  uint8_t *data;
  size_t size, cap;
  size_t off[1024];
  WfSegmentUnit unit[1024];
  uint32_t n;
} Coded;

static int drain(WfSegmentEncoder *enc, Coded *c)
{
  while (wf_segment_encoder_pending(enc)) {
    size_t need = wf_segment_encoder_next_size(enc), n = 0;
    if (c->size + need > c->cap) {
      c->cap = (c->size + need) * 2;
      c->data = realloc(c->data, c->cap);
      if (!c->data)
        return WF_ERR_NOMEM;
    }
    if (need > 1) /* one byte short: the unit stays pending */
      CHECK(wf_segment_encoder_next(enc, c->data + c->size, need - 1, &n, NULL) ==
            WF_ERR_BUFFER_TOO_SMALL);
    int st =
        wf_segment_encoder_next(enc, c->data + c->size, c->cap - c->size, &n, &c->unit[c->n]);
    if (st)
      return st;
    CHECK(n == need && c->unit[c->n].bytes == n);
    WfSegmentUnit peek;
    CHECK_OK(wf_segment_unit_peek(c->data + c->size, n, &peek));
    CHECK(peek.type == c->unit[c->n].type && peek.key == c->unit[c->n].key &&
          peek.number == c->unit[c->n].number && peek.basis_id == c->unit[c->n].basis_id &&
          peek.components == c->unit[c->n].components);
    c->off[c->n++] = c->size;
    c->size += n;
    c->off[c->n] = c->size;
  }
  return WF_OK;
}

static int encode(const WfScene *scene, const WfSegmentParams *p, const float *frames,
                  uint32_t count, Coded *c)
{
  memset(c, 0, sizeof(*c));
  int st;
  WfSegmentEncoder *enc = wf_segment_encoder_new(scene, p, &st);
  if (!enc)
    return st;
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  for (uint32_t k = 0; k < count && !st; k++) {
    st = wf_segment_encoder_push(enc, frames + k * n3);
    if (!st && wf_segment_encoder_pending(enc)) /* push refuses while units wait */
      CHECK(wf_segment_encoder_push(enc, frames + k * n3) == WF_ERR_BAD_ARG);
    if (!st)
      st = drain(enc, c);
  }
  if (!st)
    st = wf_segment_encoder_flush(enc);
  if (!st)
    st = drain(enc, c);
  if (!st) { /* a second flush: nothing held, nothing coded */
    CHECK_OK(wf_segment_encoder_flush(enc));
    CHECK(wf_segment_encoder_pending(enc) == 0);
  }
  wf_segment_encoder_free(enc);
  return st;
}

static double max_err(const float *a, const float *b, size_t n)
{
  double e = 0;
  for (size_t i = 0; i < n; i++) {
    double d = fabs((double)a[i] - (double)b[i]);
    e = d > e ? d : e;
  }
  return e;
}

/* The bound plus the binary32 rounding of the output. */
static double bound(float max_error, const float *frame, size_t n)
{
  double m = 0;
  for (size_t i = 0; i < n; i++)
    m = fabs(frame[i]) > m ? fabs(frame[i]) : m;
  return (double)max_error * (1.0 + 1e-5) + 4.0 * m * 1.2e-7;
}

/* Decodes every unit of c; checks the bound frame by frame. */
static void round_trip(const WfScene *scene, const WfSegmentParams *p, const float *frames,
                       uint32_t count, const char *what)
{
  Coded c;
  CHECK_OK(encode(scene, p, frames, count, &c));
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  const uint32_t seg = p->frames;
  /* units: a basis unit, then its frames, per segment */
  uint32_t expect = count + (count + seg - 1) / seg;
  CHECK_MSG(c.n == expect, "%s: %u units, expected %u", what, c.n, expect);
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, NULL);
  float *out = malloc(n3 * sizeof(float));
  uint32_t frame = 0, keys = 0;
  double worst = 0;
  for (uint32_t i = 0; i < c.n; i++) {
    WfSegmentUnit u;
    CHECK(c.unit[i].type ==
          ((i % (seg + 1)) == 0 ? WF_SEGMENT_UNIT_BASIS : WF_SEGMENT_UNIT_FRAME));
    int st =
        wf_segment_decoder_decode(dec, c.data + c.off[i], c.off[i + 1] - c.off[i], out, &u);
    CHECK_MSG(st == WF_OK, "%s: unit %u: %s", what, i, wf_strerror(st));
    keys += u.type == WF_SEGMENT_UNIT_BASIS && u.key;
    if (u.type == WF_SEGMENT_UNIT_FRAME) {
      CHECK(!u.residual_missing);
      double e =
          max_err(out, frames + frame * n3, n3) / bound(p->max_error, frames + frame * n3, n3);
      worst = e > worst ? e : worst;
      frame++;
    }
  }
  CHECK(frame == count);
  CHECK(c.n == 0 || c.unit[0].key);
  CHECK_MSG(worst <= 1.0, "%s: error %.4f x the bound", what, worst);
  printf("%s: %u frames, %u units (%u key), %zu bytes, worst error %.3f x the bound\n", what,
         count, c.n, keys, c.size, worst);
  free(out);
  wf_segment_decoder_free(dec);
  free(c.data);
}

static float *make_frames(const WfSynth *syn, uint32_t count, uint32_t first)
{
  const WfScene *scene = wf_synth_scene(syn);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *f = malloc(count * n3 * sizeof(float));
  for (uint32_t k = 0; k < count; k++)
    wf_synth_frame(syn, first + k, f + k * n3);
  return f;
}

static void test_params(const WfScene *scene)
{
  WfSegmentParams p;
  wf_segment_params_default(&p);
  CHECK(p.frames == 30 && p.max_components == 32 && p.key_segments == 10 && p.max_error == 0);
  int st = 0;
  p.frames = 0;
  CHECK(!wf_segment_encoder_new(scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.frames = WF_SEGMENT_MAX_FRAMES + 1;
  CHECK(!wf_segment_encoder_new(scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.frames = 30;
  p.max_components = WF_SEGMENT_MAX_COMPONENTS + 1;
  CHECK(!wf_segment_encoder_new(scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.max_components = 4;
  p.max_error = -1.0f;
  CHECK(!wf_segment_encoder_new(scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.max_error = 0;
  CHECK(!wf_segment_encoder_new(NULL, &p, &st) && st == WF_ERR_BAD_ARG);
  WfSegmentEncoder *enc = wf_segment_encoder_new(scene, &p, &st);
  CHECK(enc && st == WF_OK);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *f = calloc(n3, sizeof(float));
  wf_scene_reference_frame(scene, f);
  f[5] = NAN;
  CHECK(wf_segment_encoder_push(enc, f) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_push(enc, NULL) == WF_ERR_BAD_ARG);
  uint8_t b[8];
  size_t n;
  CHECK(wf_segment_encoder_next(enc, b, sizeof(b), &n, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_next_size(enc) == 0);
  CHECK_OK(wf_segment_encoder_flush(enc)); /* nothing held */
  CHECK(wf_segment_encoder_pending(enc) == 0);
  wf_segment_encoder_free(enc);
  wf_segment_encoder_free(NULL);
  wf_segment_decoder_free(NULL);
  free(f);
}

/* A unit the decoder rejects leaves it as it was: decoding the intact
 * stream afterwards gives exactly the output of a fresh decoder. */
static void test_hostile(const WfScene *scene, const Coded *c)
{
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  WfSegmentDecoder *ref = wf_segment_decoder_new(scene, NULL);
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, NULL);
  float *a = malloc(n3 * sizeof(float)), *b = malloc(n3 * sizeof(float));
  uint8_t *buf = malloc(c->size + 16);
  uint64_t rng = 12;
  uint32_t rejected = 0, decoded = 0;
  for (uint32_t i = 0; i < c->n; i++) {
    const uint8_t *unit = c->data + c->off[i];
    const size_t size = c->off[i + 1] - c->off[i];
    /* every truncated prefix of basis units, a sample of those of frames */
    size_t stepn = c->unit[i].type == WF_SEGMENT_UNIT_BASIS ? 1 : size / 40 + 1;
    for (size_t len = 0; len < size; len += stepn) {
      memcpy(buf, unit, len);
      int st = wf_segment_decoder_decode(dec, buf, len, b, NULL);
      CHECK_MSG(st != WF_OK, "unit %u truncated to %zu decoded", i, len);
      rejected++;
    }
    /* a byte more */
    memcpy(buf, unit, size);
    buf[size] = 0;
    CHECK(wf_segment_decoder_decode(dec, buf, size + 1, b, NULL) != WF_OK);
    if (c->unit[i].type == WF_SEGMENT_UNIT_BASIS) {
      static const struct {
        size_t at;
        uint8_t v;
      } bad[] = {
          {0, 0x1C},  /* version 1, profile 3, type 0 -> type 2 below */
          {6, 0x02},  /* an unknown flag */
          {8, 65},    /* K beyond the limit */
          {9, 65},    /* U > K */
          {10, 0},    /* F = 0 (low byte; high byte 0) */
          {12, 0xFF}, /* the step becomes NaN with 13..15 = 0xFF */
      };
      for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
        memcpy(buf, unit, size);
        if (k == 0)
          buf[0] = (uint8_t)((unit[0] & ~3u) | 2u);
        else if (k == 4)
          buf[10] = buf[11] = 0;
        else if (k == 5)
          memset(buf + 12, 0xFF, 4);
        else
          buf[bad[k].at] = bad[k].v;
        CHECK_MSG(wf_segment_decoder_decode(dec, buf, size, b, NULL) != WF_OK, "bad field %zu",
                  k);
      }
      if (c->unit[i].updated >= 1 && size > 16 + 5) {
        memcpy(buf, unit, size);
        buf[16] = 200; /* the first slot beyond K */
        CHECK(wf_segment_decoder_decode(dec, buf, size, b, NULL) == WF_ERR_CORRUPT);
        memcpy(buf, unit, size);
        buf[17] ^= 0x40; /* its length */
        CHECK(wf_segment_decoder_decode(dec, buf, size, b, NULL) == WF_ERR_CORRUPT);
      }
      if (c->unit[i].updated >= 2) {
        /* two updates of the same slot: find the second one's slot byte */
        memcpy(buf, unit, size);
        size_t second =
            16 + 5 +
            (size_t)(buf[17] | buf[18] << 8 | buf[19] << 16 | (uint32_t)buf[20] << 24);
        buf[second] = buf[16];
        CHECK(wf_segment_decoder_decode(dec, buf, size, b, NULL) == WF_ERR_CORRUPT);
      }
    }
    /* random damage: never a crash; what decodes is finite */
    for (int r = 0; r < 20; r++) {
      memcpy(buf, unit, size);
      int flips = 1 + (int)wfrng_below(&rng, 4);
      for (int f = 0; f < flips; f++)
        buf[wfrng_below(&rng, (uint32_t)size)] ^= (uint8_t)(1u << wfrng_below(&rng, 8));
      /* on a scratch decoder: a damaged unit that decodes changes state */
      WfSegmentDecoder *scratch = wf_segment_decoder_new(scene, NULL);
      for (uint32_t j = 0; j <= i; j++) {
        const uint8_t *u = j == i ? buf : c->data + c->off[j];
        size_t us = c->off[j + 1] - c->off[j];
        WfSegmentUnit info;
        if (wf_segment_decoder_decode(scratch, u, us, b, &info) == WF_OK &&
            info.type == WF_SEGMENT_UNIT_FRAME && j == i) {
          int finite = 1;
          for (size_t x = 0; x < n3; x++)
            finite &= isfinite(b[x]) != 0;
          CHECK(finite);
        }
      }
      wf_segment_decoder_free(scratch);
    }
    /* the intact unit: both decoders agree bit for bit */
    WfSegmentUnit ua, ub;
    int sa = wf_segment_decoder_decode(ref, unit, size, a, &ua);
    int sb = wf_segment_decoder_decode(dec, unit, size, b, &ub);
    CHECK(sa == WF_OK && sb == WF_OK);
    if (ua.type == WF_SEGMENT_UNIT_FRAME) {
      CHECK_MSG(!memcmp(a, b, n3 * sizeof(float)), "unit %u: output differs after rejects", i);
      decoded++;
    }
  }
  printf("hostile: %u damaged units rejected, %u frames identical afterwards\n", rejected,
         decoded);
  free(buf);
  free(a);
  free(b);
  wf_segment_decoder_free(ref);
  wf_segment_decoder_free(dec);
}

/* Losing units: a basis unit (its frames are WF_ERR_NO_REFERENCE and
 * concealed; a delta basis unit after it too, until a key unit), and the
 * first frame unit of a segment (the prediction alone until the next). */
static void test_loss(const WfScene *scene, const WfSegmentParams *p, const float *frames,
                      uint32_t count, const Coded *c)
{
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *out = malloc(n3 * sizeof(float)), *last = malloc(n3 * sizeof(float));
  /* the basis unit of the second segment is lost */
  const uint32_t lost = p->frames + 1;
  CHECK(c->unit[lost].type == WF_SEGMENT_UNIT_BASIS);
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, NULL);
  uint32_t frame = 0, concealed = 0, after_key = 0, deltas = 0;
  int waiting = 0; /* until a key unit */
  for (uint32_t i = 0; i < c->n; i++) {
    const uint8_t *unit = c->data + c->off[i];
    size_t size = c->off[i + 1] - c->off[i];
    if (i == lost) {
      waiting = 1;
      continue;
    }
    WfSegmentUnit u;
    int st = wf_segment_decoder_decode(dec, unit, size, out, &u);
    if (c->unit[i].type == WF_SEGMENT_UNIT_BASIS) {
      if (waiting && !c->unit[i].key) {
        CHECK_MSG(st == WF_ERR_NO_REFERENCE, "delta basis after a loss: %s", wf_strerror(st));
        deltas++;
      } else {
        CHECK_OK(st);
        waiting = 0;
      }
      continue;
    }
    if (waiting) {
      CHECK_MSG(st == WF_ERR_NO_REFERENCE, "frame %u without its basis: %s", frame,
                wf_strerror(st));
      memcpy(last, out, n3 * sizeof(float));
      CHECK_OK(wf_segment_decoder_lost(dec, out));
      concealed++;
    } else {
      CHECK_OK(st);
      if (frame >= p->frames) {
        CHECK(max_err(out, frames + frame * n3, n3) <=
              bound(p->max_error, frames + frame * n3, n3));
        after_key++;
      }
    }
    frame++;
  }
  CHECK(frame == count);
  CHECK(concealed >= p->frames);
  CHECK(deltas > 0); /* the stream below carries the basis over */
  printf("basis unit lost: %u delta basis units refused after it, %u frames concealed, %u "
         "decoded within the bound after the next key unit\n",
         deltas, concealed, after_key);
  wf_segment_decoder_free(dec);

  /* the first frame unit of the second segment is lost: its other frames
   * are the basis prediction alone (finite, flagged); the next segment is
   * within the bound again */
  dec = wf_segment_decoder_new(scene, NULL);
  frame = 0;
  uint32_t missing = 0;
  for (uint32_t i = 0; i < c->n; i++) {
    const uint8_t *unit = c->data + c->off[i];
    size_t size = c->off[i + 1] - c->off[i];
    if (c->unit[i].type == WF_SEGMENT_UNIT_FRAME && frame == p->frames) {
      CHECK_OK(wf_segment_decoder_lost(dec, out));
      frame++;
      continue;
    }
    WfSegmentUnit u;
    CHECK_OK(wf_segment_decoder_decode(dec, unit, size, out, &u));
    if (u.type != WF_SEGMENT_UNIT_FRAME)
      continue;
    int in_segment = frame > p->frames && frame < 2 * p->frames;
    CHECK(u.residual_missing == in_segment);
    missing += u.residual_missing;
    for (size_t x = 0; x < n3; x++)
      if (!isfinite(out[x])) {
        CHECK(isfinite(out[x]));
        break;
      }
    if (frame >= 2 * p->frames)
      CHECK(max_err(out, frames + frame * n3, n3) <=
            bound(p->max_error, frames + frame * n3, n3));
    frame++;
  }
  CHECK(missing == p->frames - 1);
  printf("first frame unit lost: %u frames with the prediction alone\n", missing);
  /* a reset: the decoder waits for a key unit, outputs the reference */
  wf_segment_decoder_reset(dec);
  CHECK(wf_segment_decoder_decode(dec, c->data + c->off[1], c->off[2] - c->off[1], out,
                                  NULL) == WF_ERR_NO_REFERENCE);
  CHECK_OK(wf_segment_decoder_lost(dec, out));
  wf_scene_reference_frame(scene, last);
  CHECK(!memcmp(out, last, n3 * sizeof(float)));
  wf_segment_decoder_free(dec);
  free(out);
  free(last);
}

/* Decoders of the other profiles, the frame peek and the container's
 * record reader refuse segment units with WF_ERR_VERSION; another model's
 * decoder with WF_ERR_MISMATCH. The container carries one unit per record. */
static void test_carriage(const WfScene *scene, const WfScene *other, const Coded *c)
{
  int st;
  WfDecoder *old = wf_decoder_new(scene, &st);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *out = malloc(n3 * sizeof(float)), *out2 = malloc(n3 * sizeof(float));
  for (uint32_t i = 0; i < 3 && i < c->n; i++) {
    const uint8_t *u = c->data + c->off[i];
    size_t size = c->off[i + 1] - c->off[i];
    CHECK(wf_decoder_decode(old, u, size, out, NULL) == WF_ERR_VERSION);
    CHECK(wf_frame_peek(u, size, NULL, NULL) == WF_ERR_VERSION);
  }
  wf_decoder_free(old);
  WfSegmentDecoder *od = wf_segment_decoder_new(other, NULL);
  CHECK(wf_segment_decoder_decode(od, c->data, c->off[1], out, NULL) == WF_ERR_MISMATCH);
  wf_segment_decoder_free(od);
  /* a frame of another profile is not a segment unit */
  WfEncoderParams ep;
  wf_encoder_params_default(&ep);
  ep.profile = WF_PROFILE_LOWDELAY;
  WfEncoder *enc = wf_encoder_new(scene, &ep, NULL);
  uint8_t *fr = malloc(wf_encoder_frame_bound(enc));
  size_t fn = 0;
  wf_scene_reference_frame(scene, out);
  CHECK_OK(wf_encoder_encode(enc, out, fr, wf_encoder_frame_bound(enc), &fn, NULL));
  WfSegmentDecoder *sd = wf_segment_decoder_new(scene, NULL);
  CHECK(wf_segment_decoder_decode(sd, fr, fn, out, NULL) == WF_ERR_VERSION);
  CHECK(wf_segment_unit_peek(fr, fn, NULL) == WF_ERR_VERSION);
  wf_encoder_free(enc);
  free(fr);

  /* the container: header, then records of units */
  size_t hs = wf_container_header_size(scene), pos = 0;
  uint8_t *file = malloc(hs + c->size + 4u * c->n);
  CHECK_OK(wf_container_write_header(scene, 30.0, file, hs, &pos));
  for (uint32_t i = 0; i < c->n; i++) {
    uint32_t len = (uint32_t)(c->off[i + 1] - c->off[i]);
    for (int b = 0; b < 4; b++)
      file[pos + b] = (uint8_t)(len >> (8 * b));
    memcpy(file + pos + 4, c->data + c->off[i], len);
    pos += 4 + len;
    WfContainerRecord rec;
    CHECK(wf_container_record_info(file + pos - 4 - len, 4 + len, 4 + len, &rec) ==
          WF_ERR_VERSION);
  }
  WfScene *back = NULL;
  size_t at = 0;
  CHECK_OK(wf_container_read_header(file, pos, &back, NULL, &at));
  WfSegmentDecoder *direct = wf_segment_decoder_new(scene, NULL);
  uint32_t i = 0;
  while (back && at < pos) {
    const uint8_t *f;
    size_t fs, rs;
    CHECK_OK(wf_container_next_frame(file + at, pos - at, &f, &fs, &rs));
    WfSegmentUnit ua, ub;
    CHECK_OK(wf_segment_decoder_decode(sd, f, fs, out, &ua));
    CHECK_OK(wf_segment_decoder_decode(direct, c->data + c->off[i], c->off[i + 1] - c->off[i],
                                       out2, &ub));
    if (ua.type == WF_SEGMENT_UNIT_FRAME)
      CHECK(!memcmp(out, out2, n3 * sizeof(float)));
    at += rs;
    i++;
  }
  CHECK(i == c->n);
  printf("container: %u records decoded as the units\n", i);
  wf_scene_free(back);
  wf_segment_decoder_free(direct);
  wf_segment_decoder_free(sd);
  free(file);
  free(out);
  free(out2);
}

int main(void)
{
  int st;
  WfSynth *head = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, 30.0, &st);
  WfSynth *cloth = wf_synth_new(WF_PATTERN_CLOTH, 600, 5, 30.0, &st);
  if (!head || !cloth) {
    fprintf(stderr, "synth: %s\n", wf_strerror(st));
    return 1;
  }
  const WfScene *hs = wf_synth_scene(head), *cs = wf_synth_scene(cloth);
  test_params(hs);

  const uint32_t count = 70; /* two segments of 30 and one of 10 */
  float *hf = make_frames(head, count, 100), *cf = make_frames(cloth, count, 0);
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.max_error = 0.001f;
  round_trip(hs, &p, hf, count, "talking head, max-error 0.001");
  p.max_error = 0.0001f;
  round_trip(hs, &p, hf, count, "talking head, max-error 0.0001");
  wf_segment_params_default(&p);
  p.max_error = 0.002f;
  round_trip(cs, &p, cf, count, "cloth, max-error 0.002");
  p.frames = 8;
  p.max_components = 3;
  p.key_segments = 1;
  round_trip(cs, &p, cf, count, "cloth, segments of 8, 3 components, every basis a key");
  p.max_components = 0;
  round_trip(cs, &p, cf, count, "cloth, no basis (the low-delay coder alone)");
  p.frames = 1;
  p.max_components = 2;
  p.key_segments = 0;
  round_trip(cs, &p, cf, 5, "cloth, segments of one frame");
  wf_segment_params_default(&p);
  p.max_error = 0.001f;
  round_trip(hs, &p, hf, 7, "talking head, 7 frames: shorter than a segment");
  round_trip(hs, &p, hf, 1, "talking head, one frame");

  /* the stream the loss and hostile tests use: segments of 10, a key unit
   * every 3 segments (the encoder carries the basis over in between) */
  p.key_segments = 3;
  p.frames = 10;
  Coded c;
  CHECK_OK(encode(hs, &p, hf, 60, &c));
  test_loss(hs, &p, hf, 60, &c);
  test_carriage(hs, cs, &c);
  test_hostile(hs, &c);
  free(c.data);

  free(hf);
  free(cf);
  wf_synth_free(head);
  wf_synth_free(cloth);
  if (wftest_failures)
    fprintf(stderr, "%d check(s) failed\n", wftest_failures);
  return wftest_failures ? 1 : 0;
}
