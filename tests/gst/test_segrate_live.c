/* wfenc profile=segment with bitrate (GstHarness): the blurbs name the
 * segment mode; the talking head at 6 kbit/s, then 12 set while playing
 * in the middle of a segment: the segment being held when the change came
 * is the first at the new rate (within 30 %), the later ones together
 * within 15 %;
 * bitrate set from 0 while playing starts the rate control at the next
 * segment, and 0 again stops it; without bitrate a max-error set while
 * playing applies to the segment held; no warning for the profile; every
 * output buffer an access unit with its frame's PTS. */
#include "wfgsttest.h"

#define FPS 30
#define SEG 30 /* frames per segment: one second at 30 Hz */

GST_START_TEST (test_blurbs_name_segment)
{
  GstElement *enc = gst_element_factory_make ("wfenc", NULL);
  const gchar *props[] = { "bitrate", "max-error" };

  fail_unless (enc != NULL);
  for (guint i = 0; i < G_N_ELEMENTS (props); i++) {
    GParamSpec *ps = g_object_class_find_property (G_OBJECT_GET_CLASS (enc),
        props[i]);

    fail_unless (ps != NULL);
    fail_unless (strstr (g_param_spec_get_blurb (ps), "profile=segment"),
        "%s: the blurb does not name profile=segment", props[i]);
    fail_unless (ps->flags & GST_PARAM_MUTABLE_PLAYING);
  }
  gst_object_unref (enc);
}

GST_END_TEST;

/* Pushes frames [from, to) of synth, setting bitrate to `kbps` before frame
 * `change` (when in range); the access units out go to sizes[] by frame,
 * the segments' first frames to starts[]. Returns the frames out so far. */
/* When set, push_frames also decodes every access unit and puts the
 * largest |decoded - original| of frame k in decode_err[k]. */
static WfSegmentDecoder *decode_with;
static gdouble *decode_err;

static guint
push_frames (GstHarness *h, WfSynth *synth, guint from, guint to, guint change,
    guint kbps, gsize *sizes, gboolean *starts, guint out)
{
  for (guint k = from; k < to; k++) {
    GstBuffer *b;

    if (k == change)
      gst_harness_set (h, "wfenc", "bitrate", kbps, NULL);
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_synth_buffer (synth, k)),
        GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h))) {
      GstMapInfo map;
      WfSegmentAccess au;

      fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
      fail_unless_equals_int (wf_segment_access_peek (map.data, map.size, &au),
          WF_OK);
      fail_unless (GST_BUFFER_PTS (b) == wftest_pts (out));
      sizes[out] = map.size;
      starts[out] = au.basis_size > 0;
      if (decode_with) {
        const WfScene *scene = wf_synth_scene (synth);
        const gsize n3 = 3 * (gsize) scene->num_vertices;
        gfloat *dec = g_new (gfloat, n3), *orig = g_new (gfloat, n3);
        gdouble e = 0;

        fail_unless_equals_int (wf_segment_decoder_decode_access (decode_with,
                                    map.data, map.size, dec, NULL, NULL),
            WF_OK);
        wf_synth_frame (synth, out, orig);
        for (gsize j = 0; j < n3; j++)
          e = MAX (e, fabs ((gdouble) dec[j] - (gdouble) orig[j]));
        decode_err[out] = e;
        g_free (dec);
        g_free (orig);
      }
      gst_buffer_unmap (b, &map);
      gst_buffer_unref (b);
      out++;
    }
  }
  return out;
}

/* The bits of the segment starting at frame s (SEG frames). */
static gdouble
segment_bits (const gsize *sizes, const gboolean *starts, guint s)
{
  gdouble bits = 0;

  fail_unless (starts[s], "no basis at frame %u", s);
  for (guint j = s; j < s + SEG; j++)
    bits += 8.0 * sizes[j];
  return bits;
}

GST_START_TEST (test_bitrate_change_next_segment)
{
  const guint n = 16 * SEG, change = 8 * SEG + 11;
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=segment bitrate=6");
  GstBus *bus = gst_bus_new ();
  gsize *sizes = g_new0 (gsize, n);
  gboolean *starts = g_new0 (gboolean, n);
  guint out, s, later_n = 0;
  gdouble later = 0;

  gst_element_set_bus (h->element, bus);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  out = push_frames (h, synth, 0, n, change, 12, sizes, starts, 0);
  /* the segments coded: up to frame 8 * SEG + SEG - 1 the change had come
   * when the ninth segment (frames 240..269) was coded */
  fail_unless_equals_int (out, n);
  for (s = SEG; s + SEG <= n; s += SEG) {
    const gdouble budget = (s >= 8 * SEG ? 12000.0 : 6000.0);
    const gdouble pct = 100.0 * segment_bits (sizes, starts, s) / budget;

    g_print ("segment at frame %u: %.1f %% of %.0f bit\n", s, pct, budget);
    /* the first at the new rate within 30 %, any within 50 % (the codec's
     * test holds the controller closer) */
    fail_unless (pct > (s == 8 * SEG ? 70.0 : 50.0)
            && pct < (s == 8 * SEG ? 130.0 : 150.0),
        "segment at frame %u: %.1f %% of its budget of %.0f bit", s, pct,
        budget);
    if (s > 8 * SEG) {
      later += segment_bits (sizes, starts, s);
      later_n++;
    }
  }
  fail_unless (fabs (later / (12000.0 * later_n) - 1.0) < 0.15,
      "segments after the change: %.1f %%",
      100.0 * later / (12000.0 * later_n));
  /* no warning: the profile takes the bitrate */
  fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING) == NULL);
  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
  g_free (sizes);
  g_free (starts);
  wf_synth_free (synth);
}

GST_END_TEST;

/* bitrate 0 (max-error fixed) then set while playing: the segments from
 * the one held on follow it; then 0 again: the error of max-error. */
GST_START_TEST (test_bitrate_from_zero)
{
  const guint n = 12 * SEG;
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=segment");
  gsize *sizes = g_new0 (gsize, n);
  gboolean *starts = g_new0 (gboolean, n);
  guint out;
  gdouble fixed, pct;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  out = push_frames (h, synth, 0, 4 * SEG, G_MAXUINT, 0, sizes, starts, 0);
  fixed = segment_bits (sizes, starts, 2 * SEG);
  /* a budget well below what the automatic error costs */
  out = push_frames (h, synth, 4 * SEG, 8 * SEG, 4 * SEG + 5,
      (guint) (fixed / 2000.0), sizes, starts, out);
  pct = 100.0 * segment_bits (sizes, starts, 5 * SEG)
      / (1000.0 * (guint) (fixed / 2000.0));
  fail_unless (pct > 70.0 && pct < 130.0, "%.1f %% of the new budget", pct);
  out = push_frames (h, synth, 8 * SEG, n, 8 * SEG + 5, 0, sizes, starts, out);
  /* off again: the automatic error, about the rate it had */
  pct = 100.0 * segment_bits (sizes, starts, 10 * SEG) / fixed;
  fail_unless (pct > 50.0 && pct < 200.0, "off: %.1f %% of the fixed rate",
      pct);
  fail_unless_equals_int (out, n);
  gst_harness_teardown (h);
  g_free (sizes);
  g_free (starts);
  wf_synth_free (synth);
}

GST_END_TEST;

/* Without bitrate, max-error set while playing: the segment held when it
 * came is coded to it, the one before to the automatic error. */
GST_START_TEST (test_max_error_next_segment)
{
  const guint n = 6 * SEG;
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=segment");
  gsize *sizes = g_new0 (gsize, n);
  gboolean *starts = g_new0 (gboolean, n);
  WfSegmentParams sp;
  WfSegmentEncoder *probe;
  gdouble auto_err, before = 0, after = 0;
  guint out, k;

  wf_segment_params_default (&sp);
  probe = wf_segment_encoder_new (scene, &sp, NULL);
  auto_err = wf_segment_encoder_get_max_error (probe);
  wf_segment_encoder_free (probe);
  decode_with = wf_segment_decoder_new (scene, NULL);
  decode_err = g_new0 (gdouble, n);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  out = push_frames (h, synth, 0, 3 * SEG + 7, G_MAXUINT, 0, sizes, starts, 0);
  gst_harness_set (h, "wfenc", "max-error", 0.004f, NULL);
  out = push_frames (h, synth, 3 * SEG + 7, n, G_MAXUINT, 0, sizes, starts,
      out);
  fail_unless_equals_int (out, n);
  for (k = 0; k < n; k++) {
    if (k < 3 * SEG)
      before = MAX (before, decode_err[k]);
    else
      after = MAX (after, decode_err[k]);
  }
  /* within the automatic error before, within the new one after and above
   * the old (0.004 is about 100 times it) */
  fail_unless (before <= auto_err * 1.01, "before: %g, bound %g", before,
      auto_err);
  fail_unless (after <= 0.004 * 1.01 && after > 4.0 * auto_err,
      "after: %g, bound 0.004 (before %g)", after, auto_err);
  gst_harness_teardown (h);
  wf_segment_decoder_free (decode_with);
  decode_with = NULL;
  g_free (decode_err);
  decode_err = NULL;
  g_free (sizes);
  g_free (starts);
  wf_synth_free (synth);
}

GST_END_TEST;

static Suite *
segrate_live_suite (void)
{
  Suite *s = suite_create ("segrate_live");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 240);
  tcase_add_test (tc, test_blurbs_name_segment);
  tcase_add_test (tc, test_bitrate_change_next_segment);
  tcase_add_test (tc, test_bitrate_from_zero);
  tcase_add_test (tc, test_max_error_next_segment);
  return s;
}

GST_CHECK_MAIN (segrate_live);
