/* Synthetic sources: node table, determinism, the mirrored extension,
 * compact motion (unmoved vertices bitwise at the reference), mouth
 * openings on the syllable grid, cloth and sphere sizes. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const char *const head_nodes[] = {"Skin",      "Teeth",   "UpperLip", "LowerLip",
                                         "EyeCorner", "EyeLash", "EyeBrow",  "Nostril"};

static WfSynth *make(WfPattern p, uint32_t size, uint32_t seed, double fps)
{
  int st = 12345;
  WfSynth *s = wf_synth_new(p, size, seed, fps, &st);
  CHECK_MSG(s && st == WF_OK, "pattern %d size %u seed %u fps %g: %s", (int)p, size, seed, fps,
            wf_strerror(st));
  return s;
}

static int all_finite(const float *f, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(f[i]))
      return 0;
  return 1;
}

static void test_bad_args(void)
{
  int st = 0;
  CHECK(!wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 1, 0.0, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 1, NAN, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_synth_new(WF_PATTERN_CLOTH, 0, 1, -30.0, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_synth_new((WfPattern)7, 0, 1, 30.0, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_synth_new(WF_PATTERN_SPHERE, WF_MAX_VERTICES + 1, 1, 30.0, &st) &&
        st == WF_ERR_BAD_ARG);
  CHECK(!wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 1, 0.0, NULL));
  wf_synth_free(NULL);
  CHECK(wf_synth_scene(NULL) == NULL);
  CHECK(wf_synth_mouth_openings(NULL, 10.0, NULL, 0) == 0);
}

/* Distance between the centroids of the two lips: the mouth gap. */
static double lip_gap(const WfScene *sc, const float *f)
{
  double c[2][3] = {{0}};
  for (int l = 0; l < 2; l++) {
    const uint32_t node = 2 + (uint32_t)l, off = wf_scene_node_offset(sc, node);
    const uint32_t n = sc->nodes[node].num_vertices;
    for (uint32_t v = 0; v < n; v++)
      for (int a = 0; a < 3; a++)
        c[l][a] += f[3 * (off + v) + a] / n;
  }
  return sqrt(pow(c[0][0] - c[1][0], 2) + pow(c[0][1] - c[1][1], 2) +
              pow(c[0][2] - c[1][2], 2));
}

static void test_head(void)
{
  WfSynth *a = make(WF_PATTERN_TALKING_HEAD, 0, 1, 30.0);
  WfSynth *b = make(WF_PATTERN_TALKING_HEAD, 0, 1, 30.0);
  WfSynth *c = make(WF_PATTERN_TALKING_HEAD, 0, 2, 30.0);
  WfSynth *d = make(WF_PATTERN_TALKING_HEAD, 0, 1, 60.0);
  if (!a || !b || !c || !d)
    goto done;
  const WfScene *sc = wf_synth_scene(a);
  CHECK(sc->num_nodes == 8);
  for (uint32_t n = 0; n < sc->num_nodes && n < 8; n++)
    CHECK_MSG(strcmp(sc->nodes[n].name, head_nodes[n]) == 0, "node %u is %s", n,
              sc->nodes[n].name);
  CHECK(sc->nodes[0].num_vertices >= 440 && sc->nodes[0].num_vertices <= 500);
  CHECK(sc->nodes[1].num_vertices == 128);
  for (uint32_t n = 2; n < sc->num_nodes; n++)
    CHECK_MSG(sc->nodes[n].num_vertices >= 10 && sc->nodes[n].num_vertices < 100,
              "%s has %u vertices", sc->nodes[n].name, sc->nodes[n].num_vertices);
  for (uint32_t n = 0; n < sc->num_nodes; n++)
    CHECK(sc->nodes[n].num_faces > 0);
  CHECK(sc->num_vertices >= 700 && sc->num_vertices <= 900);
  CHECK(wf_scene_serialized_size(sc) > 0);

  const size_t nf = 3 * (size_t)sc->num_vertices;
  const uint32_t skin_n = sc->nodes[0].num_vertices;
  const uint32_t teeth_off = wf_scene_node_offset(sc, 1);
  const uint32_t period = 2 * WF_TALKING_HEAD_FRAMES - 2;
  const uint32_t frames = WF_TALKING_HEAD_EXTENDED + period + 2;
  float *all = malloc(frames * nf * sizeof(float));
  float *ref = malloc(nf * sizeof(float)), *tmp = malloc(nf * sizeof(float));
  if (!all || !ref || !tmp) {
    CHECK(!"out of memory");
    free(all);
    free(ref);
    free(tmp);
    goto done;
  }
  wf_scene_reference_frame(sc, ref);
#define FR(k) (all + (size_t)(k)*nf)
  for (uint32_t k = 0; k < frames; k++)
    wf_synth_frame(a, k, FR(k));

  /* determinism; another seed differs; 60 Hz samples the same motion */
  uint32_t same = 1, differ = 0, same60 = 1;
  for (uint32_t k = 0; k < WF_TALKING_HEAD_EXTENDED; k++) {
    wf_synth_frame(b, k, tmp);
    same &= memcmp(tmp, FR(k), nf * sizeof(float)) == 0;
    wf_synth_frame(c, k, tmp);
    differ += memcmp(tmp, FR(k), nf * sizeof(float)) != 0;
    wf_synth_frame(d, 2 * (uint64_t)k, tmp);
    same60 &= memcmp(tmp, FR(k), nf * sizeof(float)) == 0;
  }
  CHECK(same);
  CHECK_MSG(differ > 300, "seeds 1 and 2 differ in only %u frames", differ);
  CHECK(same60);
  CHECK(all_finite(all, frames * nf));
  CHECK(memcmp(FR(0), ref, nf * sizeof(float)) == 0); /* neutral start */

  /* the mirrored extension: back and forth sharing the end frames */
  uint32_t mirror = 1, loop = 1;
  for (uint32_t k = 0; k <= period; k++)
    mirror &= memcmp(FR(k), FR(period - k), nf * sizeof(float)) == 0;
  for (uint32_t k = 0; k + period < frames; k++)
    loop &= memcmp(FR(k), FR(k + period), nf * sizeof(float)) == 0;
  CHECK(mirror);
  CHECK(loop);
  /* it turns on a smile, not on the neutral face */
  CHECK(memcmp(FR(WF_TALKING_HEAD_FRAMES - 1), FR(0), nf * sizeof(float)) != 0);
  /* far from the 64-bit wrap: still a pure function of k */
  wf_synth_frame(a, 1000000ull * period + 17, tmp);
  CHECK(memcmp(tmp, FR(17), nf * sizeof(float)) == 0);

  /* compact motion: unmoved Skin vertices are bitwise at the reference */
  double at_ref = 0.0, moved_sum = 0.0;
  uint32_t top_still = 0, teeth_jaw = 0;
  for (uint32_t k = 0; k < WF_TALKING_HEAD_EXTENDED; k++) {
    uint32_t still = 0;
    for (uint32_t v = 0; v < skin_n; v++)
      still += memcmp(FR(k) + 3 * v, ref + 3 * v, 3 * sizeof(float)) == 0;
    at_ref += (double)still / skin_n;
    top_still += memcmp(FR(k), ref, 3 * sizeof(float)) == 0; /* top pole */
    if (k) {
      uint32_t moved = 0;
      for (uint32_t v = 0; v < skin_n; v++)
        moved += memcmp(FR(k) + 3 * v, FR(k - 1) + 3 * v, 3 * sizeof(float)) != 0;
      moved_sum += moved;
    }
    uint32_t upper_moved = 0, lower_moved = 0;
    for (uint32_t v = 0; v < 128; v++) {
      const int m = memcmp(FR(k) + 3 * (teeth_off + v), ref + 3 * (teeth_off + v),
                           3 * sizeof(float)) != 0;
      if (v < 64)
        upper_moved += (uint32_t)m;
      else
        lower_moved += (uint32_t)m;
    }
    teeth_jaw += upper_moved == 0 && lower_moved == 64;
  }
  at_ref /= WF_TALKING_HEAD_EXTENDED;
  const double moved_mean = moved_sum / (WF_TALKING_HEAD_EXTENDED - 1);
  printf("head: %u vertices, Skin %u; Skin at reference %.1f%% of the time; "
         "%.1f Skin vertices move between frames; top still in %u/%u frames; "
         "jaw-only teeth frames %u\n",
         sc->num_vertices, skin_n, 100.0 * at_ref, moved_mean, top_still,
         WF_TALKING_HEAD_EXTENDED, teeth_jaw);
  CHECK_MSG(at_ref > 0.30, "only %.1f%% of Skin at the reference", 100 * at_ref);
  CHECK_MSG(moved_mean > 0.2 * skin_n && moved_mean < 0.5 * skin_n,
            "%.1f of %u Skin vertices move per frame", moved_mean, skin_n);
  CHECK(top_still > WF_TALKING_HEAD_EXTENDED * 7 / 10);
  CHECK(teeth_jaw > 100);

  /* mouth openings: on the grid, ascending, inside the duration; the mouth
   * is shut at each onset and open two frames later */
  const double dur = WF_TALKING_HEAD_EXTENDED / 30.0;
  double times[256];
  const uint32_t n = wf_synth_mouth_openings(a, dur, times, 256);
  CHECK(n > 40 && n <= 256);
  CHECK(wf_synth_mouth_openings(a, dur, times, 3) == n);
  CHECK(wf_synth_mouth_openings(a, dur, NULL, 0) == n);
  const double neutral = lip_gap(sc, ref);
  for (uint32_t i = 0; i < n && i < 256; i++) {
    const double t = times[i];
    CHECK(t >= 0.0 && t < dur);
    if (i)
      CHECK(t > times[i - 1]);
    const double slots = t / WF_SYNTH_SYLLABLE_INTERVAL;
    CHECK_MSG(fabs(slots - floor(slots + 0.5)) < 1e-9, "onset %.9f off the grid", t);
    const uint32_t k = (uint32_t)floor(t * 30.0 + 0.5);
    CHECK(fabs(k - t * 30.0) < 1e-6);
    if (k + 2 < frames) {
      CHECK_MSG(fabs(lip_gap(sc, FR(k)) - neutral) < 1e-5, "mouth not shut at onset %.2f s",
                t);
      CHECK_MSG(lip_gap(sc, FR(k + 2)) > neutral + 1e-3,
                "mouth not opening after onset %.2f s", t);
    }
  }
  /* no opening starts anywhere else */
  uint32_t onset_frames = 0;
  for (uint32_t k = 1; k + 1 < WF_TALKING_HEAD_EXTENDED; k++) {
    const double g1 = lip_gap(sc, FR(k)), g2 = lip_gap(sc, FR(k + 1));
    if (fabs(g1 - neutral) < 1e-5 && g2 > neutral + 1e-4)
      onset_frames++;
  }
  CHECK_MSG(onset_frames == n, "%u frames start an opening, %u onsets listed", onset_frames,
            n);
  /* beyond the extension and far away: counts agree with the list */
  static double many[4096];
  const uint32_t n100 = wf_synth_mouth_openings(a, 100.0, many, 4096);
  CHECK(n100 == wf_synth_mouth_openings(a, 100.0, NULL, 0));
  CHECK(n100 == wf_synth_mouth_openings(a, 100.0, many, 5));
  const uint32_t per = wf_synth_mouth_openings(a, period / 30.0, NULL, 0);
  CHECK(wf_synth_mouth_openings(a, 1000.0 * period / 30.0, NULL, 0) == 1000 * per);
  CHECK(wf_synth_mouth_openings(a, 0.0, times, 10) == 0);
  CHECK(wf_synth_mouth_openings(a, NAN, times, 10) == 0);
#undef FR
  free(all);
  free(ref);
  free(tmp);
done:
  wf_synth_free(a);
  wf_synth_free(b);
  wf_synth_free(c);
  wf_synth_free(d);
}

static void test_grid_pattern(WfPattern p, const char *label)
{
  const uint32_t sizes[] = {0, 100000};
  for (int i = 0; i < 2; i++) {
    WfSynth *s = make(p, sizes[i], 5, 30.0);
    if (!s)
      continue;
    const WfScene *sc = wf_synth_scene(s);
    const uint32_t nv = sc->num_vertices;
    printf("%s size %u: %u vertices, %u faces\n", label, sizes[i], nv, sc->nodes[0].num_faces);
    if (sizes[i])
      CHECK_MSG(fabs((double)nv - sizes[i]) < 0.01 * sizes[i], "%s: %u vertices", label, nv);
    else
      CHECK(nv >= 1000 && nv <= 10000);
    CHECK(wf_synth_mouth_openings(s, 10.0, NULL, 0) == 0);
    float *f0 = malloc(3 * (size_t)nv * sizeof(float));
    float *f1 = malloc(3 * (size_t)nv * sizeof(float));
    float *ref = malloc(3 * (size_t)nv * sizeof(float));
    WfSynth *same = make(p, sizes[i], 5, 30.0);
    WfSynth *other = make(p, sizes[i], 6, 30.0);
    if (f0 && f1 && ref && same && other) {
      wf_scene_reference_frame(sc, ref);
      for (uint64_t k = 0; k < 40; k += 13) {
        wf_synth_frame(s, k, f0);
        CHECK(all_finite(f0, 3 * (size_t)nv));
        wf_synth_frame(same, k, f1);
        CHECK(memcmp(f0, f1, 3 * (size_t)nv * sizeof(float)) == 0);
        wf_synth_frame(other, k, f1);
        CHECK(memcmp(f0, f1, 3 * (size_t)nv * sizeof(float)) != 0);
        CHECK(memcmp(f0, ref, 3 * (size_t)nv * sizeof(float)) != 0);
        float mx = 0.0f;
        for (size_t v = 0; v < 3 * (size_t)nv; v++)
          mx = fmaxf(mx, fabsf(f0[v] - ref[v]));
        CHECK(mx > 0.001f && mx < 0.5f); /* visible, and a small motion */
      }
      wf_synth_frame(s, 7, f0);
      wf_synth_frame(s, 8, f1);
      CHECK(memcmp(f0, f1, 3 * (size_t)nv * sizeof(float)) != 0);
      if (p == WF_PATTERN_CLOTH) { /* the pinned edge (column 0) stays */
        const uint32_t w = (uint32_t)floor(sqrt((double)nv) + 0.5);
        uint32_t pinned = 1;
        for (uint32_t j = 0; j < w; j++)
          pinned &=
              memcmp(f1 + 3 * (size_t)j * w, ref + 3 * (size_t)j * w, 3 * sizeof(float)) == 0;
        CHECK(w * w == nv && pinned);
      }
    }
    free(f0);
    free(f1);
    free(ref);
    wf_synth_free(same);
    wf_synth_free(other);
    wf_synth_free(s);
  }
  /* tiny sizes still give a valid mesh; 25 fps works */
  WfSynth *t = make(p, 1, 1, 25.0);
  if (t) {
    const uint32_t nv = wf_synth_scene(t)->num_vertices;
    float f[3 * 64];
    CHECK(nv >= 4 && nv <= 64);
    if (nv <= 64) {
      wf_synth_frame(t, 3, f);
      CHECK(all_finite(f, 3 * (size_t)nv));
    }
  }
  wf_synth_free(t);
}

int main(void)
{
  test_bad_args();
  test_head();
  test_grid_pattern(WF_PATTERN_CLOTH, "cloth");
  test_grid_pattern(WF_PATTERN_SPHERE, "sphere");
  return WFTEST_RESULT();
}
