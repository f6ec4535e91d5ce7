/* wfenc's rate control while playing (GstHarness): bitrate and max-error
 * as gst-inspect shows them (blurb, range, default, mutable in PLAYING), a
 * bitrate change that every 1 s window from one second after it follows
 * within 10 % (down and up; no I-frame forced, nor by a new max-error
 * ceiling), and a lost step-change
 * frame in front of wfdec: the frames after it decode (its step travels
 * again in the next P-frame), one key unit is requested. */
#include "wfgsttest.h"
#include <gst/video/video.h>

#define FPS 30
#define PHASE 150 /* frames per bitrate */

static void
check_documented (GstElement *e, const gchar *name, GType type)
{
  GParamSpec *ps = g_object_class_find_property (G_OBJECT_GET_CLASS (e), name);
  const gchar *blurb;

  fail_unless (ps != NULL, "no property %s", name);
  fail_unless (G_PARAM_SPEC_VALUE_TYPE (ps) == type, "%s: type", name);
  blurb = g_param_spec_get_blurb (ps);
  fail_unless (blurb != NULL && strlen (blurb) > 40, "%s: no blurb", name);
  fail_unless (strstr (blurb, "lowdelay") != NULL, "%s: blurb names no profile",
      name);
  fail_unless ((ps->flags & G_PARAM_READWRITE) == G_PARAM_READWRITE);
  fail_unless (ps->flags & GST_PARAM_MUTABLE_PLAYING, "%s: not mutable", name);
}

GST_START_TEST (test_properties_documented)
{
  GstElement *enc = gst_element_factory_make ("wfenc", NULL);
  GParamSpecUInt *br;
  GParamSpecFloat *me;
  gfloat e = -1.0f;

  fail_unless (enc != NULL);
  check_documented (enc, "bitrate", G_TYPE_UINT);
  check_documented (enc, "max-error", G_TYPE_FLOAT);
  br = G_PARAM_SPEC_UINT (
      g_object_class_find_property (G_OBJECT_GET_CLASS (enc), "bitrate"));
  fail_unless (
      br->minimum == 0 && br->maximum >= 1000000 && br->default_value == 0);
  me = G_PARAM_SPEC_FLOAT (
      g_object_class_find_property (G_OBJECT_GET_CLASS (enc), "max-error"));
  fail_unless (me->minimum == 0.0f && me->maximum == WF_MAX_ERROR_MAX
      && me->default_value == 0.0f);
  g_object_set (enc, "max-error", 0.01f, NULL);
  g_object_get (enc, "max-error", &e, NULL);
  fail_unless (e == 0.01f);
  gst_object_unref (enc);
}

GST_END_TEST;

/* A waving cloth (steady motion, so that the content can always use the
 * bits) at 100, then 50, then 150 kbit/s, each set while playing. */
GST_START_TEST (test_bitrate_change_within_a_second)
{
  static const guint kbps[3] = { 100, 50, 150 };
  WfSynth *synth = wf_synth_new (WF_PATTERN_CLOTH, 2000, 5, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=lowdelay bitrate=100");
  gsize sizes[3 * PHASE];
  guint k, p, keys = 0;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  for (k = 0; k < 3 * PHASE; k++) {
    GstBuffer *out;

    if (k > 0 && k % PHASE == 0)
      gst_harness_set (h, "wfenc", "bitrate", kbps[k / PHASE], NULL);
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_synth_buffer (synth, k)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (out != NULL);
    if (!GST_BUFFER_FLAG_IS_SET (out, GST_BUFFER_FLAG_DELTA_UNIT))
      keys++;
    sizes[k] = gst_buffer_get_size (out);
    gst_buffer_unref (out);
  }
  /* max-error, the rate control's ceiling, changed while playing: no
   * I-frame either */
  gst_harness_set (h, "wfenc", "max-error", 1.0f, NULL);
  for (k = 3 * PHASE; k < 3 * PHASE + FPS; k++) {
    GstBuffer *out;

    fail_unless_equals_int (gst_harness_push (h,
                                wftest_synth_buffer (synth, k)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (out != NULL);
    if (!GST_BUFFER_FLAG_IS_SET (out, GST_BUFFER_FLAG_DELTA_UNIT))
      keys++;
    gst_buffer_unref (out);
  }
  fail_unless_equals_int (keys, 1);
  /* every window that starts a second or more into its phase */
  for (p = 0; p < 3; p++) {
    gdouble lo = 1e9, hi = 0;

    for (k = p * PHASE + FPS; k + FPS <= (p + 1) * PHASE; k++) {
      gdouble bits = 0, pct;
      guint j;

      for (j = k; j < k + FPS; j++)
        bits += 8.0 * sizes[j];
      pct = 100.0 * bits / (1000.0 * kbps[p]);
      lo = MIN (lo, pct);
      hi = MAX (hi, pct);
      fail_unless (pct >= 90.0 && pct <= 110.0,
          "%u kbit/s: the window at frame %u is %.1f %% of the target", kbps[p],
          k, pct);
    }
    g_print ("%u kbit/s: windows from 1 s after the change %.1f .. %.1f %%\n",
        kbps[p], lo, hi);
  }
  gst_harness_teardown (h);
  wf_synth_free (synth);
}

GST_END_TEST;

/* The talking head at 30 kbit/s; the first step change after 2 s is lost
 * on its way to wfdec. */
GST_START_TEST (test_lost_step_change)
{
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=lowdelay bitrate=30");
  GstHarness *d = gst_harness_new ("wfdec");
  GstBuffer *coded[PHASE];
  GstEvent *ev;
  guint k, lost = 0, allowed = 0, requests = 0;
  gint prev_table = -1;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  for (k = 0; k < PHASE; k++) {
    GstMapInfo map;
    gboolean empty;

    fail_unless_equals_int (gst_harness_push (h,
                                wftest_synth_buffer (synth, k)),
        GST_FLOW_OK);
    coded[k] = gst_harness_pull (h);
    fail_unless (coded[k] != NULL);
    fail_unless (gst_buffer_map (coded[k], &map, GST_MAP_READ));
    empty = map.size == 6;
    /* FORMAT.md: byte 0 bits 7-4 = 2 on a P-frame that carries a step,
     * byte 5 its table id */
    if (!lost && k >= 2 * FPS && (map.data[0] >> 4) == 2
        && map.data[5] != prev_table)
      lost = k;
    if (!empty)
      prev_table = map.data[5];
    gst_buffer_unmap (coded[k], &map);
  }
  fail_unless (lost > 0, "no step change in %u frames", PHASE);
  /* the EMPTY frames right after it name the table it brought */
  for (k = lost + 1; k < PHASE && gst_buffer_get_size (coded[k]) == 6; k++)
    allowed++;

  gst_harness_set_src_caps (d, gst_pad_get_current_caps (h->sinkpad));
  gst_harness_play (d);
  for (k = 0; k < PHASE; k++) {
    GstBuffer *out;

    if (k == lost) {
      gst_buffer_unref (coded[k]);
      continue;
    }
    fail_unless_equals_int (gst_harness_push (d, coded[k]), GST_FLOW_OK);
    while ((out = gst_harness_try_pull (d)))
      gst_buffer_unref (out);
  }
  g_print ("step change at frame %u lost: %" G_GUINT64_FORMAT
           " lost, %" G_GUINT64_FORMAT
           " undecodable (at most %u), %" G_GUINT64_FORMAT " decoded\n",
      lost, wftest_harness_stat (d, "wfdec", "stats", "lost"),
      wftest_harness_stat (d, "wfdec", "stats", "undecodable"), allowed,
      wftest_harness_stat (d, "wfdec", "stats", "decoded"));
  fail_unless_equals_uint64 (wftest_harness_stat (d, "wfdec", "stats", "lost"),
      1);
  fail_unless (
      wftest_harness_stat (d, "wfdec", "stats", "undecodable") <= allowed);
  fail_unless_equals_uint64 (wftest_harness_stat (d, "wfdec", "stats",
                                 "decoded")
          + wftest_harness_stat (d, "wfdec", "stats", "undecodable"),
      PHASE - 1);
  /* the receiver still asks for a key unit: the loss left a drift */
  while ((ev = gst_harness_try_pull_upstream_event (d))) {
    if (gst_video_event_is_force_key_unit (ev))
      requests++;
    gst_event_unref (ev);
  }
  fail_unless (requests >= 1);
  gst_harness_teardown (d);
  gst_harness_teardown (h);
  wf_synth_free (synth);
}

GST_END_TEST;

static Suite *
wfrate_live_suite (void)
{
  Suite *s = suite_create ("wfrate_live");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_properties_documented);
  tcase_add_test (tc, test_bitrate_change_within_a_second);
  tcase_add_test (tc, test_lost_step_change);
  return s;
}

GST_CHECK_MAIN (wfrate_live);
