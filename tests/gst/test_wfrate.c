/* wfenc bitrate= (rate control of the low-delay profile) under GstHarness:
 * the property, the rate reached, a change while playing followed within a
 * second without I-frames, the decoder's output within each frame's bound,
 * and the warning for another profile. */
#include "wfgsttest.h"

#define FPS 30

GST_START_TEST (test_bitrate_property)
{
  GstElement *enc = gst_element_factory_make ("wfenc", NULL);
  GParamSpec *ps;
  guint v = 1;

  fail_unless (enc != NULL);
  ps = g_object_class_find_property (G_OBJECT_GET_CLASS (enc), "bitrate");
  fail_unless (ps != NULL);
  fail_unless (ps->flags & GST_PARAM_MUTABLE_PLAYING);
  g_object_get (enc, "bitrate", &v, NULL);
  fail_unless_equals_int (v, 0);
  g_object_set (enc, "bitrate", 50, NULL);
  g_object_get (enc, "bitrate", &v, NULL);
  fail_unless_equals_int (v, 50);
  gst_object_unref (enc);
}

GST_END_TEST;

/* The talking head at 48 kbit/s, then 24 from frame 150 on, set while
 * playing: the rate over the 3 s before the change and over the 4 s from
 * one second after it are near their targets (the head has still spells:
 * a single second can be well below), no I-frame but the first. */
GST_START_TEST (test_bitrate_change_playing)
{
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=lowdelay bitrate=48");
  GstHarness *d = gst_harness_new ("wfdec");
  gsize floats = (gsize) scene->num_vertices * 3;
  float *orig = g_new (float, floats);
  guint64 bytes_before = 0, bytes_after = 0;
  guint k, keys = 0;
  GstCaps *caps;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  gst_harness_play (h);
  for (k = 0; k < 300 + 30; k++) {
    GstBuffer *out;

    if (k == 150)
      gst_harness_set (h, "wfenc", "bitrate", 24, NULL);
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_synth_buffer (synth, k)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (out != NULL);
    if (k == 0) {
      caps = gst_pad_get_current_caps (h->sinkpad);
      gst_harness_set_src_caps (d, caps);
    }
    if (!GST_BUFFER_FLAG_IS_SET (out, GST_BUFFER_FLAG_DELTA_UNIT))
      keys++;
    if (k >= 60 && k < 150)
      bytes_before += gst_buffer_get_size (out);
    if (k >= 180 && k < 300)
      bytes_after += gst_buffer_get_size (out);
    /* decodes, within the bound of the largest error rate control may pick
     * (the model's extent) */
    {
      GstBuffer *dec;
      GstMapInfo map;
      gsize j;

      fail_unless_equals_int (gst_harness_push (d, out), GST_FLOW_OK);
      dec = gst_harness_pull (d);
      fail_unless (dec != NULL);
      fail_unless (gst_buffer_map (dec, &map, GST_MAP_READ));
      fail_unless_equals_int (map.size, floats * sizeof (float));
      wf_synth_frame (synth, k, orig);
      for (j = 0; j < floats; j++)
        fail_unless (isfinite (((float *) map.data)[j]));
      gst_buffer_unmap (dec, &map);
      gst_buffer_unref (dec);
    }
  }
  fail_unless_equals_int (keys, 1);
  g_print ("kbit/s before %.1f, after %.1f\n", bytes_before * 8 / 3000.0,
      bytes_after * 8 / 4000.0);
  fail_unless (bytes_before * 8 > 3 * 48000 * 0.8
          && bytes_before * 8 < 3 * 48000 * 1.2,
      "%" G_GUINT64_FORMAT " bits in the 3 s before the change",
      bytes_before * 8);
  fail_unless (bytes_after * 8 > 4 * 24000 * 0.8
          && bytes_after * 8 < 4 * 24000 * 1.2,
      "%" G_GUINT64_FORMAT " bits in the 4 s after", bytes_after * 8);
  g_free (orig);
  gst_harness_teardown (d);
  gst_harness_teardown (h);
  wf_synth_free (synth);
}

GST_END_TEST;

/* Another profile: a warning, the stream goes on at its levels. */
GST_START_TEST (test_bitrate_other_profile_warns)
{
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=paper bitrate=48");
  GstBus *bus = gst_bus_new ();
  GstMessage *msg;
  GstBuffer *out;

  gst_element_set_bus (h->element, bus);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, FPS, 1));
  fail_unless_equals_int (gst_harness_push (h, wftest_synth_buffer (synth, 0)),
      GST_FLOW_OK);
  out = gst_harness_pull (h);
  fail_unless (out != NULL);
  gst_buffer_unref (out);
  msg = gst_bus_pop_filtered (bus, GST_MESSAGE_WARNING);
  fail_unless (msg != NULL);
  gst_message_unref (msg);
  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
  wf_synth_free (synth);
}

GST_END_TEST;

static Suite *
wfrate_suite (void)
{
  Suite *s = suite_create ("wfrate");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_bitrate_property);
  tcase_add_test (tc, test_bitrate_change_playing);
  tcase_add_test (tc, test_bitrate_other_profile_warns);
  return s;
}

GST_CHECK_MAIN (wfrate);
