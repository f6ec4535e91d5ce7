/* rtpwfpay and rtpwfdepay under GstHarness, the payload format: bit-exact
 * round trips (small frames and frames above a tiny MTU), empty-frame runs
 * and the marker bit, config packets at the start / every interval / before
 * I-frames / on a key unit request (and at most one per interval), the
 * latency of empty-run grouping, and a full wftestsrc ! wfenc ! rtpwfpay !
 * rtpwfdepay ! wfdec pipeline. The other subjects are in
 * test_rtpwf_loss.c, test_rtpwf_timing.c and test_rtpwf_slices.c (one
 * executable, one test: rtpwf). */
#include "rtpwftest.h"

static WfFrameType
frame_type (GstBuffer *b)
{
  GstMapInfo map;
  WfFrameType t = WF_FRAME_P;

  gst_buffer_map (b, &map, GST_MAP_READ);
  fail_unless_equals_int (wf_frame_peek (map.data, map.size, &t, NULL), WF_OK);
  gst_buffer_unmap (b, &map);
  return t;
}

/* The whole stream through pay ! depay; checks every frame bit-exact. */
static void
roundtrip (const WfScene *scene, guint n, guint key_int, WfTestMotion motion,
    const gchar *props, guint max_packet, guint *fragments)
{
  GstCaps *coded, *rtp_caps, *out_caps;
  GstBuffer **f = wftest_encode (scene, n, motion, FALSE, &coded,
      "wfenc key-int-max=%u", key_int);
  GPtrArray *pkts = pay_all (coded, f, n, props, &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out;
  WfScene *parsed;
  gchar *err = NULL;
  gint fps_n, fps_d;
  guint i, frag = 0;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);

    if (max_packet)
      fail_unless (gst_buffer_get_size (p) <= max_packet,
          "packet %u: %" G_GSIZE_FORMAT " bytes", i, gst_buffer_get_size (p));
    if (pi.h.type == WF_RTP_FRAGMENT)
      frag++;
    push_pkt (h, p);
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, n);
  for (i = 0; i < n; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[i], i);
  out_caps = gst_pad_get_current_caps (h->sinkpad);
  parsed = wf_gst_caps_parse (out_caps, WF_CAPS_CODED_NAME, &fps_n, &fps_d,
      &err);
  fail_unless (parsed != NULL, "%s", err);
  fail_unless_equals_int (wf_scene_checksum (parsed),
      wf_scene_checksum (scene));
  fail_unless_equals_int (fps_n, TEST_FPS);
  fail_unless_equals_int (fps_d, 1);
  fail_unless (receiver_caps_equal (out_caps, coded));
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames"), n);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "bad-packets"), 0);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames-lost"), 0);
  if (fragments)
    *fragments = frag;
  wf_scene_free (parsed);
  gst_caps_unref (out_caps);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, n);
}

GST_START_TEST (test_roundtrip_small)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  guint frag = 99;

  roundtrip (scene, 30, 10, motion_all, NULL, 1400, &frag);
  fail_unless_equals_int (frag, 0);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_roundtrip_tiny_mtu)
{
  WfScene *scene = wftest_grid_scene (12, 1.0f);
  guint frag = 0;

  roundtrip (scene, 30, 10, motion_all, "mtu=200", 200, &frag);
  fail_unless (frag > 30, "only %u fragments", frag);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_caps_and_sdp_config)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 2, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 2, "pt=101", &rtp_caps);
  GstStructure *s = gst_caps_get_structure (rtp_caps, 0);
  gchar *crc = g_strdup_printf ("%08x", wf_scene_checksum (scene));
  const gchar *b64;
  guchar *record;
  gsize size;
  gint pt, rate;
  WfRtpConfig cfg;
  WfScene *parsed = NULL;

  fail_unless_equals_string (gst_structure_get_string (s, "encoding-name"),
      "X-WIREFRAME");
  fail_unless_equals_string (gst_structure_get_string (s, "media"),
      "application");
  fail_unless (gst_structure_get_int (s, "clock-rate", &rate));
  fail_unless_equals_int (rate, 90000);
  fail_unless (gst_structure_get_int (s, "payload", &pt));
  fail_unless_equals_int (pt, 101);
  fail_unless_equals_string (gst_structure_get_string (s, "model-crc"), crc);
  b64 = gst_structure_get_string (s, "config");
  fail_unless (b64 != NULL);
  record = g_base64_decode (b64, &size);
  fail_unless_equals_int (wf_rtp_config_parse (record, size, &cfg, &parsed),
      WF_OK);
  fail_unless_equals_int (wf_scene_checksum (parsed),
      wf_scene_checksum (scene));
  fail_unless_equals_int (cfg.fps_n, TEST_FPS);
  fail_unless_equals_int (cfg.profile, WF_PROFILE_PAPER);
  g_free (record);
  wf_scene_free (parsed);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);

  /* too large for the caps: only the CRC */
  pkts = pay_all (coded, f, 2, "caps-config-max=10", &rtp_caps);
  s = gst_caps_get_structure (rtp_caps, 0);
  fail_unless (gst_structure_get_string (s, "config") == NULL);
  fail_unless_equals_string (gst_structure_get_string (s, "model-crc"), crc);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  g_free (crc);
  gst_caps_unref (coded);
  wftest_free_frames (f, 2);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_empty_runs)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 35, motion_pause, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 35, "max-empty-run=4", &rtp_caps);
  guint i, empties = 0, entries = 0, runs = 0, marked = 0, first_empty = 0;
  gboolean prev_run = FALSE;

  for (i = 0; i < 35; i++)
    if (frame_type (f[i]) == WF_FRAME_EMPTY) {
      if (!empties)
        first_empty = i;
      empties++;
    }
  /* the frozen stretch 10..24 codes (mostly) as empty frames */
  fail_unless (empties >= 10, "only %u empty frames", empties);

  for (i = 0; i < pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));

    if (pi.h.type == WF_RTP_EMPTY_RUN) {
      runs++;
      entries += pi.h.count;
      fail_unless (pi.h.count <= 4);
      /* the marker is set on the first packet of a run only */
      fail_unless_equals_int (pi.marker, !prev_run);
      marked += pi.marker;
      if (pi.marker && marked == 1) {
        /* the run's timestamp is its first frame's (the base class floors) */
        gint32 d = (gint32) (pi.ts - first_empty * 3000
            - pkt_info (g_ptr_array_index (pkts, 0)).ts);

        fail_unless (d >= -1 && d <= 1, "run timestamp off by %d", d);
      }
      prev_run = TRUE;
    } else {
      fail_if (pi.marker, "marker on a packet of type %d", pi.h.type);
      if (pi.h.type != WF_RTP_CONFIG)
        prev_run = FALSE;
    }
  }
  fail_unless_equals_int (entries, empties);
  fail_unless (runs >= (empties + 3) / 4);
  fail_unless (runs < empties);
  fail_unless (marked >= 1);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 35);

  /* and they come back bit-exact with their timestamps */
  roundtrip (scene, 35, 0, motion_pause, "max-empty-run=4", 0, NULL);
  roundtrip (scene, 35, 0, motion_pause, "max-empty-run=1", 0, NULL);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Frame indices (by PTS) preceded by config packets. */
static GArray *
config_frames (GPtrArray *pkts)
{
  guint32 ts0 = pkt_info (g_ptr_array_index (pkts, 0)).ts;
  GArray *at = g_array_new (FALSE, FALSE, sizeof (guint));
  guint i;

  for (i = 0; i < pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));

    if (pi.h.type == WF_RTP_CONFIG && pi.h.index == 0) {
      guint k = (pi.ts - ts0 + 1500) / 3000;
      PktInfo next;
      guint j = i;

      g_array_append_val (at, k);
      /* the whole config, then the frame with the same timestamp */
      while (j < pkts->len
          && (next = pkt_info (g_ptr_array_index (pkts, j))).h.type
              == WF_RTP_CONFIG)
        j++;
      fail_unless (j < pkts->len);
      fail_unless_equals_int (next.ts, pi.ts);
      fail_unless_equals_int (j - i, pi.h.count);
    }
  }
  return at;
}

GST_START_TEST (test_config_schedule)
{
  /* config-interval: the frames preceded by a config are step * i, i < n */
  static const struct
  {
    const gchar *props;
    guint n, step;
  } cases[] = {
    { "config-interval=0 mtu=120", 1, 0 }, /* only at the start */
    { "config-interval=-1", 9, 10 },       /* before every I-frame */
    { "config-interval=1", 3, 30 },        /* 1 s at 30 fps: 0, 30, 60 */
  };
  WfScene *scene = wftest_grid_scene (6, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 90, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  guint c, i;

  for (c = 0; c < G_N_ELEMENTS (cases); c++) {
    GPtrArray *pkts = pay_all (coded, f, 90, cases[c].props, &rtp_caps);
    GArray *at = config_frames (pkts);

    fail_unless_equals_int (at->len, cases[c].n);
    for (i = 0; i < at->len; i++)
      fail_unless_equals_int (g_array_index (at, guint, i), cases[c].step * i);
    if (c == 0)
      fail_unless (pkt_info (g_ptr_array_index (pkts, 0)).h.count > 1,
          "the config should be fragmented at mtu 120");
    g_array_unref (at);
    g_ptr_array_unref (pkts);
    gst_caps_unref (rtp_caps);
  }
  gst_caps_unref (coded);
  wftest_free_frames (f, 90);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_config_on_key_request)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded;
  GstBuffer **f = wftest_encode (scene, 10, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GstHarness *h = pay_harness (coded,
      "config-interval=0 config-min-interval=0");
  GPtrArray *pkts = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstEvent *e;
  gboolean forwarded = FALSE;
  GArray *at;

  pay_range (h, f, 0, 5, pkts);
  while ((e = gst_harness_try_pull_upstream_event (h)))
    gst_event_unref (e);
  fail_unless (gst_harness_push_upstream_event (h,
      gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE, TRUE,
          1)));
  /* the request goes on upstream to the encoder */
  while ((e = gst_harness_try_pull_upstream_event (h))) {
    forwarded |= gst_video_event_is_force_key_unit (e);
    gst_event_unref (e);
  }
  fail_unless (forwarded);
  pay_range (h, f, 5, 10, pkts);
  at = config_frames (pkts);
  fail_unless_equals_int (at->len, 2);
  fail_unless_equals_int (g_array_index (at, guint, 0), 0);
  fail_unless_equals_int (g_array_index (at, guint, 1), 5);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfpay", "configs-sent"), 2);

  /* a downstream force-key-unit (wfenc before its I-frame) does the same */
  fail_unless (gst_harness_push_event (h,
      gst_video_event_new_downstream_force_key_unit (wftest_pts (10),
          wftest_pts (10), wftest_pts (10), TRUE, 2)));
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[9])),
      GST_FLOW_OK);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfpay", "configs-sent"), 3);
  g_array_unref (at);
  g_ptr_array_unref (pkts);
  gst_harness_teardown (h);
  gst_caps_unref (coded);
  wftest_free_frames (f, 10);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 8 (9): key unit requests under sustained loss do not each bring a
 * config: at most one per config-min-interval (default 1 s). */
GST_START_TEST (test_config_request_rate)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded;
  GstBuffer **f = wftest_encode (scene, 45, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GstHarness *h = pay_harness (coded, "config-interval=0");
  GPtrArray *pkts = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  const guint req[] = { 5, 10, 15, 20, 40, 45 };
  guint i, from = 0;
  GstEvent *e;

  for (i = 0; i < G_N_ELEMENTS (req); i++) {
    pay_range (h, f, from, req[i], pkts);
    from = req[i];
    while ((e = gst_harness_try_pull_upstream_event (h)))
      gst_event_unref (e);
    fail_unless (gst_harness_push_upstream_event (h,
        gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE, TRUE,
            i + 1)));
  }
  /* the start, and the request at 1.33 s; not those at 0.17-0.67 s */
  fail_unless_equals_uint64 (stat_of (h, "rtpwfpay", "configs-sent"), 2);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (coded);
  wftest_free_frames (f, 45);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 7 (5): rtpwfpay reports the latency its empty-run grouping adds. */
GST_START_TEST (test_pay_latency)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded;
  GstBuffer **f = wftest_encode (scene, 2, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  const guint runs[] = { 1, 5 };
  guint i;

  for (i = 0; i < G_N_ELEMENTS (runs); i++) {
    gchar *props = g_strdup_printf ("max-empty-run=%u", runs[i]);
    GstHarness *h = pay_harness (coded, props);

    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[0])),
        GST_FLOW_OK);
    gst_harness_set_upstream_latency (h, 33 * GST_MSECOND);
    fail_unless_equals_uint64 (gst_harness_query_latency (h),
        33 * GST_MSECOND
            + gst_util_uint64_scale_ceil ((runs[i] - 1) * GST_SECOND, 1,
                TEST_FPS));
    gst_harness_teardown (h);
    g_free (props);
  }
  gst_caps_unref (coded);
  wftest_free_frames (f, 2);
  wf_scene_free (scene);
}

GST_END_TEST;

static guint64
element_stat (GstElement *pipe, const gchar *name, const gchar *prop,
    const gchar *field)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipe), name);
  GstStructure *s = NULL;
  guint64 v = G_MAXUINT64;

  fail_unless (e != NULL);
  g_object_get (e, prop, &s, NULL);
  fail_unless (s && gst_structure_get_uint64 (s, field, &v));
  gst_structure_free (s);
  gst_object_unref (e);
  return v;
}

GST_START_TEST (test_pipeline)
{
  GError *err = NULL;
  GstElement *pipe = gst_parse_launch (
      "wftestsrc num-buffers=60 ! "
      "wfenc key-int-max=15 ! rtpwfpay name=p mtu=400 config-interval=-1 ! "
      "rtpwfdepay name=d ! wfdec name=w ! fakesink",
      &err);
  GstBus *bus;
  GstMessage *msg;

  fail_unless (pipe != NULL, "%s", err ? err->message : "?");
  bus = gst_element_get_bus (pipe);
  fail_unless_equals_int (gst_element_set_state (pipe, GST_STATE_PLAYING),
      GST_STATE_CHANGE_ASYNC);
  msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (msg != NULL);
  fail_unless_equals_int (GST_MESSAGE_TYPE (msg), GST_MESSAGE_EOS);
  gst_message_unref (msg);
  fail_unless_equals_uint64 (element_stat (pipe, "w", "stats", "decoded"), 60);
  fail_unless_equals_uint64 (element_stat (pipe, "w", "stats", "concealed"), 0);
  fail_unless_equals_uint64 (element_stat (pipe, "d", "wf-stats", "frames"),
      60);
  fail_unless (element_stat (pipe, "p", "wf-stats", "fragmented-frames") > 0);
  /* config-interval -1: a config before every I-frame (wfenc codes more
   * than one every 15 when its adaptive range widens) */
  fail_unless (element_stat (pipe, "w", "stats", "i-frames") >= 4);
  fail_unless_equals_uint64 (element_stat (pipe, "p", "wf-stats",
                                 "configs-sent"),
      element_stat (pipe, "w", "stats", "i-frames"));
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (pipe);
}

GST_END_TEST;

static Suite *
rtpwf_suite (void)
{
  Suite *s = suite_create ("rtpwf");
  TCase *tc = tcase_create ("payload");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_roundtrip_small);
  tcase_add_test (tc, test_roundtrip_tiny_mtu);
  tcase_add_test (tc, test_caps_and_sdp_config);
  tcase_add_test (tc, test_empty_runs);
  tcase_add_test (tc, test_config_schedule);
  tcase_add_test (tc, test_config_on_key_request);
  tcase_add_test (tc, test_config_request_rate);
  tcase_add_test (tc, test_pay_latency);
  tcase_add_test (tc, test_pipeline);
  suite_add_tcase (s, rtpwf_loss_tcase ());
  suite_add_tcase (s, rtpwf_timing_tcase ());
  suite_add_tcase (s, rtpwf_slices_tcase ());
  return s;
}

GST_CHECK_MAIN (rtpwf);
