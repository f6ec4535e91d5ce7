/* Live sources in step at the sender: a live wftestsrc and the tick source
 * the pipelines pair with it (the audiotestsrc of pipelines/sender-audio.pipeline) in one
 * pipeline, started at random running times and paused once in between.
 * Everything is measured on the buffers' PTS, never on the wall clock:
 *  - every frame holds the talking-head frame k of its PTS, PTS = k / fps;
 *  - every tick starts on a multiple of 0.3 s;
 *  - every mouth opening found in the frames' geometry (the lip gap) is on
 *    a tick: ground truth 0 ms, +-1 ms allowed. */
#include "wfgsttest.h"
#include <gst/app/gstappsink.h>
#if defined(__has_include)
#if __has_include(<valgrind/memcheck.h>)
#include <valgrind/memcheck.h>
#endif
#endif
#ifndef VALGRIND_MAKE_MEM_DEFINED
#define VALGRIND_MAKE_MEM_DEFINED(addr, len) ((void) 0)
#endif

#define RUNS 10
#define FRAMES 24 /* per half run: before and after the pause */
#define RATE 48000
#define TICK_S WF_SYNTH_SYLLABLE_INTERVAL
#define TOL_S 0.001
#define SEED 1u     /* the wftestsrc seed */
#define PERIOD 378u /* frames of the head's back-and-forth loop */

/* The tick source of the shipped pipelines, read from their recipe
 * (pipelines/sender-audio.pipeline: from "audiotestsrc" to the first "!",
 * its placeholders left out) so that this test checks what the scripts and
 * the network lab run. */
static gchar *
read_ticks (void)
{
  const gchar *dir = g_getenv ("WF_SOURCE_DIR");
  gchar *path, *text = NULL, *start, *ret;
  GString *out;

  fail_unless (dir != NULL, "WF_SOURCE_DIR is not set");
  path = g_build_filename (dir, "pipelines", "sender-audio.pipeline", NULL);
  fail_unless (g_file_get_contents (path, &text, NULL, NULL), "cannot read %s",
      path);
  start = strstr (text, "\naudiotestsrc ");
  fail_unless (start != NULL, "%s has no audiotestsrc line", path);
  out = g_string_new (NULL);
  for (gchar *c = start + 1; *c && *c != '!'; c++) {
    if (c[0] == '$' && c[1] == '{') {
      gchar *end = strchr (c, '}');

      fail_unless (end != NULL, "%s: unterminated placeholder", path);
      c = end;
      continue;
    }
    g_string_append_c (out, *c == '\n' ? ' ' : *c);
  }
  ret = g_strstrip (g_string_free (out, FALSE));
  fail_unless (strstr (ret, "timestamp-offset=") != NULL,
      "%s: the tick source has no timestamp-offset", path);
  g_free (text);
  g_free (path);
  return ret;
}

typedef struct
{
  const WfScene *scene;
  guint32 up_off, up_n, lo_off, lo_n;
  gdouble step, open; /* onset thresholds from the original track */
} Lips;

static gdouble
lip_gap (const Lips *l, const float *f)
{
  gdouble up = 0, lo = 0;

  for (guint32 i = 0; i < l->up_n; i++)
    up += f[3 * (l->up_off + i) + 1];
  for (guint32 i = 0; i < l->lo_n; i++)
    lo += f[3 * (l->lo_off + i) + 1];
  return up / l->up_n - lo / l->lo_n;
}

/* Frame i of g (n entries) where the shut lips start to part and open
 * clearly within 6 frames; the same rule as tools/wfnetlab. */
static gboolean
is_onset (const Lips *l, const gdouble *g, guint n, guint i)
{
  gdouble peak;

  if (i < 1 || i + 6 >= n)
    return FALSE;
  peak = g[i + 1];
  for (guint j = i + 2; j <= i + 6; j++)
    peak = MAX (peak, g[j]);
  return g[i + 1] - g[i] > l->step && g[i] - g[i - 1] <= l->step
      && peak - g[i] > l->open;
}

static void
lips_init (Lips *l, WfSynth *synth, float *frame)
{
  gdouble g[PERIOD + 7], lo = G_MAXDOUBLE, hi = -G_MAXDOUBLE;
  double sched[64];
  guint32 up = G_MAXUINT32, down = G_MAXUINT32, n_sched, found = 0;

  l->scene = wf_synth_scene (synth);
  for (guint32 i = 0; i < l->scene->num_nodes; i++) {
    if (!strcmp (l->scene->nodes[i].name, "UpperLip"))
      up = i;
    if (!strcmp (l->scene->nodes[i].name, "LowerLip"))
      down = i;
  }
  fail_unless (up != G_MAXUINT32 && down != G_MAXUINT32, "no lip nodes");
  l->up_off = wf_scene_node_offset (l->scene, up);
  l->up_n = l->scene->nodes[up].num_vertices;
  l->lo_off = wf_scene_node_offset (l->scene, down);
  l->lo_n = l->scene->nodes[down].num_vertices;
  for (guint k = 0; k < G_N_ELEMENTS (g); k++) {
    wf_synth_frame (synth, k, frame);
    g[k] = lip_gap (l, frame);
    lo = MIN (lo, g[k]);
    hi = MAX (hi, g[k]);
  }
  l->step = 0.002 * (hi - lo);
  l->open = 0.2 * (hi - lo);
  /* the detector finds exactly the schedule on the original frames */
  n_sched = wf_synth_mouth_openings (synth, (double) PERIOD / TEST_FPS, sched,
      G_N_ELEMENTS (sched));
  fail_unless (n_sched > 10 && n_sched <= G_N_ELEMENTS (sched));
  for (guint k = 0; k < PERIOD; k++) {
    gboolean scheduled = FALSE;

    for (guint32 j = 0; j < n_sched; j++)
      scheduled |= lround (sched[j] * TEST_FPS) == (long) k;
    if (k >= 1) {
      fail_unless_equals_int (is_onset (l, g, G_N_ELEMENTS (g), k), scheduled);
      found += scheduled;
    }
  }
  fail_unless (found > 10);
}

/* The talking-head frame a buffer holds: the one of the frames around its
 * PTS that it equals. Rest frames repeat, so *unique says whether no other
 * of them is equal too. */
static guint64
which_frame (WfSynth *synth, const float *data, gsize size, GstClockTime pts,
    float *frame, gboolean *unique)
{
  guint64 near = gst_util_uint64_scale_round (pts, TEST_FPS, GST_SECOND);
  guint64 k = G_MAXUINT64;
  guint matches = 0;

  for (guint64 c = near > 2 ? near - 2 : 0; c <= near + 2; c++) {
    wf_synth_frame (synth, c, frame);
    if (!memcmp (frame, data, size)) {
      if (k == G_MAXUINT64
          || (c > near ? c - near : near - c)
              < (k > near ? k - near : near - k))
        k = c;
      matches++;
    }
  }
  *unique = matches == 1;
  return k;
}

static gdouble
to_s (GstClockTime t)
{
  return (gdouble) t / GST_SECOND;
}

/* Signed distance (s) from t to the nearest multiple of TICK_S. */
static gdouble
off_grid (gdouble t)
{
  return t - TICK_S * round (t / TICK_S);
}

typedef struct
{
  guint frames, unique, onsets, ticks;
  gdouble mesh_max, tick_max, sync_max; /* |offsets| in s */
  gdouble tick0;                        /* first tick onset, s */
} RunResult;

/* Pulls n frames: checks each against its PTS, appends the lip gaps. */
static void
pull_frames (GstElement *sink, WfSynth *synth, const Lips *l, guint n,
    gdouble *gap, GstClockTime *pts, guint *have, RunResult *r, float *frame,
    guint run)
{
  for (guint i = 0; i < n; i++) {
    GstSample *s = gst_app_sink_try_pull_sample (GST_APP_SINK (sink),
        60 * GST_SECOND);
    GstBuffer *buf;
    GstMapInfo map;
    gboolean unique;
    guint64 k;

    fail_unless (s != NULL, "run %u: no frame %u", run, *have);
    buf = gst_sample_get_buffer (s);
    fail_unless (GST_BUFFER_PTS_IS_VALID (buf));
    fail_unless (gst_buffer_map (buf, &map, GST_MAP_READ));
    fail_unless_equals_uint64 (map.size,
        (gsize) l->scene->num_vertices * 3 * sizeof (float));
    k = which_frame (synth, (const float *) map.data, map.size,
        GST_BUFFER_PTS (buf), frame, &unique);
    fail_unless (k != G_MAXUINT64,
        "run %u: the frame at PTS %" GST_TIME_FORMAT
        " is none of the frames within 2 of its PTS",
        run, GST_TIME_ARGS (GST_BUFFER_PTS (buf)));
    if (unique) {
      gdouble d = to_s (GST_BUFFER_PTS (buf)) - (gdouble) k / TEST_FPS;

      fail_unless (fabs (d) <= TOL_S,
          "run %u: frame %" G_GUINT64_FORMAT " at PTS %" GST_TIME_FORMAT
          ", %+.3f ms off its running time k/fps",
          run, k, GST_TIME_ARGS (GST_BUFFER_PTS (buf)), d * 1000);
      r->mesh_max = MAX (r->mesh_max, fabs (d));
      r->unique++;
    }
    gap[*have] = lip_gap (l, (const float *) map.data);
    pts[*have] = GST_BUFFER_PTS (buf);
    (*have)++;
    r->frames++;
    gst_buffer_unmap (buf, &map);
    gst_sample_unref (s);
  }
}

/* Tick onsets of the audio: the sample before the first one above 5% of
 * full scale after at least 50 ms of silence (a tick is a zero sample, then
 * the sine). GStreamer 1.22's audiotestsrc leaves that first sample of each
 * tick unwritten (it holds whatever the buffer's memory held), so the onset
 * found can be one sample early: 0.02 ms, within the tolerance (and memcheck
 * is told that it is defined). */
static void
pull_ticks (GstElement *sink, RunResult *r, guint run)
{
  guint64 silent = 0;
  GstSample *s;

  while ((s = gst_app_sink_try_pull_sample (GST_APP_SINK (sink),
              60 * GST_SECOND))) {
    GstBuffer *buf = gst_sample_get_buffer (s);
    GstMapInfo map;

    fail_unless (GST_BUFFER_PTS_IS_VALID (buf));
    fail_unless (gst_buffer_map (buf, &map, GST_MAP_READ));
    VALGRIND_MAKE_MEM_DEFINED (map.data, map.size);
    for (gsize i = 0; i < map.size / 2; i++) {
      if (ABS (((const gint16 *) map.data)[i]) < 0.05 * 32767) {
        silent++;
        continue;
      }
      if (silent >= RATE / 20) {
        gdouble t = to_s (GST_BUFFER_PTS (buf)) + ((gdouble) i - 1) / RATE;

        fail_unless (fabs (off_grid (t)) <= TOL_S,
            "run %u: a tick at %.4f s,"
            " %+.3f ms off the 0.3 s grid",
            run, t, off_grid (t) * 1000);
        if (!r->ticks)
          r->tick0 = t;
        r->tick_max = MAX (r->tick_max, fabs (off_grid (t)));
        r->ticks++;
      }
      silent = 0;
    }
    gst_buffer_unmap (buf, &map);
    gst_sample_unref (s);
  }
  fail_unless (gst_app_sink_is_eos (GST_APP_SINK (sink)));
}

static void
run_once (const gchar *ticks, WfSynth *synth, const Lips *l, GRand *rand,
    guint run, RunResult *r)
{
  GstClockTime start = (GstClockTime) (g_rand_double (rand) * PERIOD
      * GST_SECOND / TEST_FPS);
  gdouble gap[2 * FRAMES];
  GstClockTime pts[2 * FRAMES];
  float *frame = g_new (float, 3 * l->scene->num_vertices);
  GError *err = NULL;
  GstElement *p, *msink, *asink;
  gchar *desc;
  guint have = 0;

  /* 1 s of ticks is three ticks; the grid repeats, the frames do not */
  desc = g_strdup_printf ("wftestsrc is-live=true seed=%u ! appsink name=m "
                          "sync=false %s num-buffers=100 ! "
                          "audio/x-raw,format=S16LE,rate=%u,"
                          "channels=1 ! appsink name=a sync=false",
      SEED, ticks, RATE);
  p = gst_parse_launch (desc, &err);
  fail_unless (p != NULL, "%s: %s", desc, err ? err->message : "?");
  g_free (desc);
  msink = gst_bin_get_by_name (GST_BIN (p), "m");
  asink = gst_bin_get_by_name (GST_BIN (p), "a");

  /* the running time starts at `start` when the pipeline plays (a pipeline
   * resets its start time on READY -> PAUSED, so set it in PAUSED) */
  fail_unless (
      gst_element_set_state (p, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
  gst_element_set_start_time (p, start);
  fail_unless (
      gst_element_set_state (p, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  pull_frames (msink, synth, l, FRAMES, gap, pts, &have, r, frame, run);
  /* a pause of any length: the running time stops, the frames go on */
  fail_unless (
      gst_element_set_state (p, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
  g_usleep (g_rand_int_range (rand, 0, 50000));
  fail_unless (
      gst_element_set_state (p, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  pull_frames (msink, synth, l, FRAMES, gap, pts, &have, r, frame, run);
  pull_ticks (asink, r, run);
  fail_unless (r->ticks >= 3, "run %u: %u ticks", run, r->ticks);

  /* the mouth openings in the frames against the ticks' grid */
  for (guint i = 0; i < have; i++) {
    gdouble t, d;

    if (!is_onset (l, gap, have, i))
      continue;
    t = to_s (pts[i]);
    d = t - (r->tick0 + TICK_S * round ((t - r->tick0) / TICK_S));
    fail_unless (fabs (d) <= TOL_S,
        "run %u (start %" GST_TIME_FORMAT
        "): a mouth opening at PTS %.4f s, %+.3f ms from its tick",
        run, GST_TIME_ARGS (start), t, d * 1000);
    r->sync_max = MAX (r->sync_max, fabs (d));
    r->onsets++;
  }
  g_print ("run %u: start %" GST_TIME_FORMAT
           ", first frame at %" GST_TIME_FORMAT
           ", %u frames (%u identified), max |PTS - k/fps| %.3f ms,"
           " %u ticks (max off grid %.3f ms), %u openings, max |mouth - tick| "
           "%.3f ms\n",
      run, GST_TIME_ARGS (start), GST_TIME_ARGS (pts[0]), r->frames, r->unique,
      r->mesh_max * 1000, r->ticks, r->tick_max * 1000, r->onsets,
      r->sync_max * 1000);

  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (msink);
  gst_object_unref (asink);
  gst_object_unref (p);
  g_free (frame);
}

GST_START_TEST (test_live_sources_in_step)
{
  gchar *ticks = read_ticks ();
  guint32 seed = g_getenv ("WF_TEST_SEED")
      ? (guint32) g_ascii_strtoull (g_getenv ("WF_TEST_SEED"), NULL, 10)
      : 1;
  GRand *rand = g_rand_new_with_seed (seed);
  int st = WF_OK;
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, SEED, TEST_FPS,
      &st);
  float *frame;
  Lips l;
  guint onsets = 0, unique = 0;

  fail_unless (synth != NULL, "%s", wf_strerror (st));
  frame = g_new (float, 3 * wf_synth_scene (synth)->num_vertices);
  lips_init (&l, synth, frame);
  g_print ("seed %u (WF_TEST_SEED), ticks: %s\n", seed, ticks);
  for (guint run = 0; run < RUNS; run++) {
    RunResult r = { 0 };

    run_once (ticks, synth, &l, rand, run, &r);
    fail_unless (r.unique >= r.frames / 2,
        "run %u: only %u of %u frames "
        "identified",
        run, r.unique, r.frames);
    onsets += r.onsets;
    unique += r.unique;
  }
  /* about one opening every half second: the check has something to check */
  fail_unless (onsets >= RUNS, "%u mouth openings in %u runs", onsets, RUNS);
  g_print ("%u runs: %u frames identified, %u mouth openings, all within "
           "%.0f ms of their ticks\n",
      RUNS, unique, onsets, TOL_S * 1000);
  g_free (frame);
  wf_synth_free (synth);
  g_rand_free (rand);
  g_free (ticks);
}

GST_END_TEST;

static Suite *
live_sync_suite (void)
{
  Suite *s = suite_create ("live_sync");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 240);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_live_sources_in_step);
  return s;
}

GST_CHECK_MAIN (live_sync);
