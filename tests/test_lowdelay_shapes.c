/* The low-delay profile on face shapes its neighbour lists meet less often
 * than the shared sequences': a quadrilateral grid, a triangle grid whose
 * vertex indices are scrambled, a non-manifold fan (four triangles on one
 * edge), a pentagon and a degenerate triangle. Unsliced and sliced, with
 * I-frames: every output equals the encoder's reconstruction and lies
 * within max_error (the dead zone's bound); a lost frame drifts but
 * decodes, and the next I-frame is exact again. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define NFRAMES 30u
#define GRID 12u
#define MAX_ERROR 1e-3f

static WfScene *make_scene(void)
{
  WfScene *s = wf_scene_new();
  if (!s)
    return NULL;
  const uint32_t n = GRID * GRID;
  float pos[3 * GRID * GRID];
  for (uint32_t y = 0; y < GRID; y++)
    for (uint32_t x = 0; x < GRID; x++) {
      pos[3 * (y * GRID + x)] = (float)x / GRID;
      pos[3 * (y * GRID + x) + 1] = (float)y / GRID;
      pos[3 * (y * GRID + x) + 2] = 0.0f;
    }
  /* node 0: quads */
  uint32_t qs[(GRID - 1) * (GRID - 1) + 1], qi[4 * (GRID - 1) * (GRID - 1)], nq = 0;
  for (uint32_t y = 0; y + 1 < GRID; y++)
    for (uint32_t x = 0; x + 1 < GRID; x++) {
      qs[nq] = 4 * nq;
      uint32_t v = y * GRID + x;
      qi[4 * nq] = v;
      qi[4 * nq + 1] = v + 1;
      qi[4 * nq + 2] = v + 1 + GRID;
      qi[4 * nq + 3] = v + GRID;
      nq++;
    }
  qs[nq] = 4 * nq;
  CHECK_OK(wf_scene_add_node(s, "quads", n, pos, nq, qs, qi));
  /* node 1: triangles, indices scrambled by a permutation (7 k mod n) */
  uint32_t perm[GRID * GRID], ti[6 * (GRID - 1) * (GRID - 1)], nt = 0;
  float tpos[3 * GRID * GRID];
  for (uint32_t k = 0; k < n; k++)
    perm[k] = (7u * k) % n;
  for (uint32_t k = 0; k < n; k++)
    memcpy(tpos + 3 * perm[k], pos + 3 * k, 3 * sizeof(float));
  for (uint32_t y = 0; y + 1 < GRID; y++)
    for (uint32_t x = 0; x + 1 < GRID; x++) {
      uint32_t v = y * GRID + x;
      uint32_t t[6] = {v, v + 1, v + GRID, v + 1, v + 1 + GRID, v + GRID};
      for (unsigned j = 0; j < 6; j++)
        ti[3 * nt + j] = perm[t[j]];
      nt += 2;
    }
  CHECK_OK(wf_scene_add_node(s, "tris", n, tpos, nt, NULL, ti));
  /* node 2: a fan of four triangles on the edge 0-1, a pentagon, a
   * degenerate triangle */
  float fpos[3 * 11] = {0,  0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1,   0, 0.5f, 0, 1, 0.5f, 0,
                        -1, 2, 0, 0, 3, 0, 0,    3, 1, 0,    2.5f, 2, 0,    2, 1, 0};
  uint32_t fs[7] = {0, 3, 6, 9, 12, 17, 20};
  uint32_t fi[20] = {0, 1, 2, 0, 1, 3, 1, 0, 4, 0, 1, 5, 6, 7, 8, 9, 10, 2, 2, 4};
  CHECK_OK(wf_scene_add_node(s, "odd", 11, fpos, 6, fs, fi));
  return s;
}

/* Frame k: a bend and a rotation that grow with k; node 2 moves rigidly. */
static void make_frame(const WfScene *s, uint32_t k, float *out)
{
  wf_scene_reference_frame(s, out);
  float t = 0.05f * (float)k, c = cosf(t), sn = sinf(t);
  for (uint32_t v = 0; v < s->num_vertices; v++) {
    float *p = out + 3 * (size_t)v;
    float x = p[0], y = p[1];
    p[0] = c * x - sn * y;
    p[1] = sn * x + c * y;
    p[2] += 0.2f * t * sinf(3.0f * x + t) * y;
  }
}

static void run(const WfScene *s, const float *frames, uint32_t slice_bytes)
{
  const size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.max_error = MAX_ERROR;
  p.key_int = 12;
  WfEncoder *enc = wf_encoder_new(s, &p, NULL);
  CHECK(enc != NULL);
  if (!enc)
    return;
  if (slice_bytes)
    CHECK_OK(wf_encoder_set_max_slice_bytes(enc, slice_bytes));
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound * NFRAMES);
  size_t size[NFRAMES], off[NFRAMES], total = 0;
  float *recon = malloc(nf * NFRAMES * sizeof(float)), *out = malloc(nf * sizeof(float));
  for (uint32_t k = 0; k < NFRAMES; k++) {
    WfFrameInfo info;
    off[k] = total;
    CHECK_OK(wf_encoder_encode(enc, frames + nf * k, buf + total, bound, &size[k], &info));
    total += size[k];
    memcpy(recon + nf * k, wf_encoder_reconstruction(enc), nf * sizeof(float));
    double worst = 0.0;
    for (size_t j = 0; j < nf; j++) {
      double e = fabs((double)recon[nf * k + j] - frames[nf * k + j]) -
                 fabs((double)recon[nf * k + j]) * 0x1p-24;
      worst = e > worst ? e : worst;
    }
    CHECK_MSG(worst <= MAX_ERROR * (1.0 + 1e-6), "slices %u frame %u: |err| %g", slice_bytes,
              k, worst);
  }
  wf_encoder_free(enc);

  /* every frame: exactly the encoder's reconstruction */
  WfDecoder *dec = wf_decoder_new(s, NULL);
  for (uint32_t k = 0; k < NFRAMES; k++) {
    CHECK_OK(wf_decoder_decode(dec, buf + off[k], size[k], out, NULL));
    CHECK_MSG(!memcmp(out, recon + nf * k, nf * sizeof(float)), "slices %u frame %u differs",
              slice_bytes, k);
  }
  wf_decoder_free(dec);

  /* frame 5 lost: 6..11 decode (drifting), 12 (an I-frame) on is exact */
  dec = wf_decoder_new(s, NULL);
  for (uint32_t k = 0; k < NFRAMES; k++) {
    int rc = k == 5 ? wf_decoder_decode(dec, NULL, 0, out, NULL)
                    : wf_decoder_decode(dec, buf + off[k], size[k], out, NULL);
    if (k != 5)
      CHECK_MSG(rc == WF_OK, "slices %u frame %u after a loss: %d", slice_bytes, k, rc);
    if (k >= 12)
      CHECK(!memcmp(out, recon + nf * k, nf * sizeof(float)));
  }
  wf_decoder_free(dec);
  printf("slices %u: %zu bytes for %u frames of %u vertices\n", slice_bytes, total, NFRAMES,
         s->num_vertices);
  free(buf);
  free(recon);
  free(out);
}

int main(void)
{
  WfScene *s = make_scene();
  CHECK(s != NULL);
  if (!s)
    return WFTEST_RESULT();
  const size_t nf = 3u * (size_t)s->num_vertices;
  float *frames = malloc(nf * NFRAMES * sizeof(float));
  for (uint32_t k = 0; k < NFRAMES; k++)
    make_frame(s, k, frames + nf * k);
  run(s, frames, 0);
  run(s, frames, 300);
  free(frames);
  wf_scene_free(s);
  return WFTEST_RESULT();
}
