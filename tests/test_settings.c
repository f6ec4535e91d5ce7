/* The encoder's settings: wf_encoder_get_params / _get_max_slice_bytes
 * report what was set, and wf_encoder_set_levels_now schedules its own
 * I-frame (wf_encoder_set_levels waits for the next one). */
#include "wireframe.h"
#include "wftest.h"

#include <string.h>

static void test_levels_now(WfProfile profile)
{
  WfSynth *s = wf_synth_new(WF_PATTERN_CLOTH, 400, 1, 30.0, NULL);
  CHECK(s != NULL);
  if (!s)
    return;
  const WfScene *sc = wf_synth_scene(s);
  const size_t nf = 3u * (size_t)sc->num_vertices;
  WfEncoderParams p, g;
  wf_encoder_params_default(&p);
  p.profile = profile;
  p.levels = 128;
  p.key_int = 50;
  p.range_mode = WF_RANGE_FIXED;
  p.max_error = profile == WF_PROFILE_LOWDELAY ? 1e-3f : 0.0f;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  WfDecoder *dec = wf_decoder_new(sc, NULL);
  CHECK(enc && dec);
  if (!enc || !dec)
    return;
  CHECK_OK(wf_encoder_get_params(enc, &g));
  CHECK(g.profile == profile && g.levels == 128 && g.key_int == 50 &&
        g.range_mode == WF_RANGE_FIXED && g.max_error == p.max_error);
  CHECK(wf_encoder_get_max_slice_bytes(enc) == 0);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float *frame = malloc(nf * sizeof(float)), *out = malloc(nf * sizeof(float));
  /* frame k: which setting changes before it, and the type it must get */
  for (uint32_t k = 0; k < 8; k++) {
    WfFrameType want = k == 0 ? WF_FRAME_I : WF_FRAME_P;
    if (k == 2) {
      CHECK_OK(wf_encoder_set_levels(enc, 64)); /* waits for an I-frame */
      CHECK_OK(wf_encoder_get_params(enc, &g));
      CHECK(g.levels == 64);
    }
    if (k == 3) {
      CHECK_OK(wf_encoder_set_levels_now(enc, 32)); /* I-frame now */
      want = WF_FRAME_I;
      CHECK_OK(wf_encoder_get_params(enc, &g));
      CHECK(g.levels == 32);
    }
    if (k == 5)
      CHECK_OK(wf_encoder_set_levels_now(enc, 32)); /* no change: P */
    if (k == 6) {
      CHECK_OK(wf_encoder_set_key_int(enc, 9));
      CHECK_OK(wf_encoder_set_max_slice_bytes(enc, 300));
      CHECK_OK(wf_encoder_get_params(enc, &g));
      CHECK(g.key_int == 9 && wf_encoder_get_max_slice_bytes(enc) == 300);
      bound = wf_encoder_frame_bound(enc);
      buf = realloc(buf, bound);
    }
    wf_synth_frame(s, 3u * k + 1u, frame);
    size_t n = 0;
    WfFrameInfo fi;
    CHECK_OK(wf_encoder_encode(enc, frame, buf, bound, &n, &fi));
    CHECK_MSG(fi.type == want, "profile %d frame %u: type %d, want %d", (int)profile, k,
              (int)fi.type, (int)want);
    CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
    CHECK(!memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)));
  }
  CHECK(wf_encoder_set_levels_now(enc, 1) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_levels_now(enc, 65537) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_levels_now(NULL, 64) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_encoder_get_params(enc, &g));
  CHECK(g.levels == 32); /* a refused change changes nothing */
  if (profile == WF_PROFILE_LOWDELAY) {
    CHECK_OK(wf_encoder_set_max_error(enc, 2e-3f));
    CHECK_OK(wf_encoder_get_params(enc, &g));
    CHECK(g.max_error == 2e-3f);
  }
  free(buf);
  free(frame);
  free(out);
  wf_encoder_free(enc);
  wf_decoder_free(dec);
  wf_synth_free(s);
}

int main(void)
{
  WfEncoderParams g;
  CHECK(wf_encoder_get_params(NULL, &g) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_get_max_slice_bytes(NULL) == 0);
  test_levels_now(WF_PROFILE_PAPER);
  test_levels_now(WF_PROFILE_PREDICTIVE);
  test_levels_now(WF_PROFILE_LOWDELAY);
  return WFTEST_RESULT();
}
