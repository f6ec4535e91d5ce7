/* The segment encoder's search (codec/segment.c, docs/segment-mode.md
 * "Speed"): segments on both sides of the estimate's threshold decode
 * within the bound; a basis is chosen where it pays (a talking head) and
 * not where it cannot (white noise), against the low-delay coder alone. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wireframe.h"
#include "wf_random.h"
#include "wf_sim.h"
#include "wftest.h"

/* Codes count frames with p, decodes every unit and checks the bound;
 * returns the bytes (0 on failure). */
static size_t code(const WfScene *scene, const WfSegmentParams *p, const float *frames,
                   uint32_t count, const char *what)
{
  int st;
  WfSegmentEncoder *enc = wf_segment_encoder_new(scene, p, &st);
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, &st);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *out = malloc(n3 * sizeof(float));
  uint8_t *buf = NULL;
  size_t total = 0, cap = 0;
  uint32_t decoded = 0;
  double worst = 0.0;
  CHECK(enc && dec && out);
  if (!enc || !dec || !out)
    goto done;
  for (uint32_t k = 0; k <= count; k++) {
    st = k < count ? wf_segment_encoder_push(enc, frames + k * n3)
                   : wf_segment_encoder_flush(enc);
    CHECK_MSG(st == WF_OK, "%s: push/flush: %s", what, wf_strerror(st));
    while (wf_segment_encoder_pending(enc)) {
      size_t need = wf_segment_encoder_next_size(enc), n = 0;
      if (need > cap) {
        free(buf);
        cap = need;
        buf = malloc(cap);
        CHECK(buf != NULL);
        if (!buf)
          goto done;
      }
      WfSegmentUnit u;
      CHECK_OK(wf_segment_encoder_next(enc, buf, cap, &n, &u));
      total += n;
      st = wf_segment_decoder_decode(dec, buf, n, out, &u);
      CHECK_MSG(st == WF_OK, "%s: decode: %s", what, wf_strerror(st));
      if (u.type == WF_SEGMENT_UNIT_FRAME && decoded < count) {
        const float *x = frames + decoded * n3;
        double m = 0.0, e = 0.0;
        for (size_t i = 0; i < n3; i++) {
          double d = fabs((double)out[i] - (double)x[i]);
          e = d > e ? d : e;
          m = fabs(x[i]) > m ? fabs(x[i]) : m;
        }
        e /= (double)p->max_error * (1.0 + 1e-5) + 4.0 * m * 1.2e-7;
        worst = e > worst ? e : worst;
        decoded++;
      }
    }
  }
  CHECK_MSG(decoded == count, "%s: %u frames decoded of %u", what, decoded, count);
  CHECK_MSG(worst <= 1.0, "%s: error %.4f x the bound", what, worst);
  printf("%s: %zu bytes, worst error %.3f x the bound\n", what, total, worst);
done:
  free(buf);
  free(out);
  wf_segment_decoder_free(dec);
  wf_segment_encoder_free(enc);
  return total;
}

int main(void)
{
  int st;
  WfSynth *head = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, 30.0, &st);
  if (!head) {
    fprintf(stderr, "synth: %s\n", wf_strerror(st));
    return 1;
  }
  const WfScene *scene = wf_synth_scene(head);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  const uint32_t count = 90;
  float *hf = malloc(count * n3 * sizeof(float)), *nf = malloc(count * n3 * sizeof(float));
  CHECK(hf && nf);
  if (!hf || !nf)
    return 1;
  for (uint32_t k = 0; k < count; k++)
    wf_synth_frame(head, 50 + k, hf + k * n3);

  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.max_error = 0.001f;

  /* segments of 9 frames are coded every way in full, of 10 and more on an
   * estimate: both round trip, and so do the remainders of a flush */
  const uint32_t lengths[] = {9, 10, 11, 13, 30};
  for (size_t i = 0; i < sizeof(lengths) / sizeof(lengths[0]); i++) {
    char what[64];
    p.frames = lengths[i];
    snprintf(what, sizeof(what), "talking head, segments of %u", p.frames);
    code(scene, &p, hf, count, what);
  }

  /* a basis pays on the talking head: well under the low-delay coder alone */
  p.frames = 30;
  size_t with = code(scene, &p, hf, count, "talking head, the search");
  p.max_components = 0;
  size_t alone = code(scene, &p, hf, count, "talking head, no basis");
  CHECK_MSG(with > 0 && alone > 0 && (double)with < 0.5 * (double)alone,
            "talking head: %zu bytes with the search, %zu without a basis", with, alone);

  /* white noise of 20 x max_error on the model: no shape explains another
   * frame, so the search must not pay for a basis */
  float *ref = malloc(n3 * sizeof(float));
  CHECK(ref != NULL);
  if (!ref)
    return 1;
  wf_scene_reference_frame(scene, ref);
  uint64_t seed = 12;
  for (uint32_t k = 0; k < count; k++)
    for (size_t i = 0; i < n3; i++) {
      double u = (double)(wf_splitmix64(&seed) >> 11) * 0x1.0p-53 * 2.0 - 1.0;
      nf[k * n3 + i] = ref[i] + (float)(u * 20.0 * (double)p.max_error);
    }
  alone = code(scene, &p, nf, count, "noise, no basis");
  p.max_components = 32;
  with = code(scene, &p, nf, count, "noise, the search");
  CHECK_MSG(with > 0 && alone > 0 && (double)with <= 1.02 * (double)alone,
            "noise: %zu bytes with the search, %zu without a basis", with, alone);

  free(ref);
  free(hf);
  free(nf);
  wf_synth_free(head);
  if (wftest_failures)
    fprintf(stderr, "%d check(s) failed\n", wftest_failures);
  return wftest_failures ? 1 : 0;
}
