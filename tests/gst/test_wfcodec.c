/* wfenc and wfdec under GstHarness: caps, I/P flags, force-key-unit,
 * concealment of lost frames (PTS jumps, GAP, corrupt frames), key unit
 * requests, model mismatch, and the round trip against the core. */
#include "wfgsttest.h"
#include <gst/video/video.h>

static GstCaps *
grid_caps (const WfScene *scene)
{
  return wf_gst_caps_new_raw (scene, TEST_FPS, 1);
}

static GstHarness *
enc_harness (const WfScene *scene, const gchar *desc)
{
  GstHarness *h = gst_harness_new_parse (desc);

  gst_harness_set_src_caps (h, grid_caps (scene));
  return h;
}

/* A counter of wfdec's stats. */
static guint64
stat_of (GstHarness *h, const gchar *field)
{
  return wftest_harness_stat (h, "wfdec", "stats", field);
}

/* Counts upstream force-key-unit events seen at the harness source. */
GST_START_TEST (test_enc_caps)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstHarness *h = enc_harness (scene, "wfenc levels=128");
  GstBuffer *buf;
  GstCaps *caps;
  GstStructure *s;
  WfScene *parsed;
  gchar *err = NULL;
  gint n, d, levels;

  fail_unless_equals_int (gst_harness_push (h, wftest_frame_buffer (scene, 0)),
      GST_FLOW_OK);
  buf = gst_harness_pull (h);
  fail_unless (buf != NULL);
  fail_if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT));
  fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), 0);
  fail_unless_equals_uint64 (GST_BUFFER_DURATION (buf), wftest_pts (1));
  gst_buffer_unref (buf);

  caps = gst_pad_get_current_caps (h->sinkpad);
  s = gst_caps_get_structure (caps, 0);
  fail_unless (gst_structure_has_name (s, WF_CAPS_CODED_NAME));
  fail_unless_equals_string (gst_structure_get_string (s, "profile"), "paper");
  fail_unless_equals_string (gst_structure_get_string (s, "range"), "adaptive");
  fail_unless (gst_structure_get_int (s, "levels", &levels));
  fail_unless_equals_int (levels, 128);
  parsed = wf_gst_caps_parse (caps, WF_CAPS_CODED_NAME, &n, &d, &err);
  fail_unless (parsed != NULL, "%s", err);
  fail_unless_equals_int (n, TEST_FPS);
  fail_unless_equals_int (d, 1);
  fail_unless_equals_int (wf_scene_checksum (parsed),
      wf_scene_checksum (scene));
  wf_scene_free (parsed);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_flags)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, 12, NULL, FALSE, &caps,
      "wfenc key-int-max=5");
  guint k;

  for (k = 0; k < 12; k++) {
    gboolean key = (k % 5) == 0;
    WfFrameType type;
    guint32 number;
    GstMapInfo map;

    fail_unless (GST_BUFFER_FLAG_IS_SET (f[k], GST_BUFFER_FLAG_DELTA_UNIT)
            == !key,
        "frame %u", k);
    gst_buffer_map (f[k], &map, GST_MAP_READ);
    fail_unless_equals_int (wf_frame_peek (map.data, map.size, &type, &number),
        WF_OK);
    gst_buffer_unmap (f[k], &map);
    fail_unless_equals_int (type == WF_FRAME_I, key);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (f[k]), wftest_pts (k));
  }
  wftest_free_frames (f, 12);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Only the first frame is an I-frame by default (the paper's I, P, P, ...). */
GST_START_TEST (test_enc_default_only_first_key)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, 40, NULL, FALSE, &caps, "wfenc");
  guint k;

  fail_if (GST_BUFFER_FLAG_IS_SET (f[0], GST_BUFFER_FLAG_DELTA_UNIT));
  for (k = 1; k < 40; k++)
    fail_unless (GST_BUFFER_FLAG_IS_SET (f[k], GST_BUFFER_FLAG_DELTA_UNIT),
        "frame %u", k);
  wftest_free_frames (f, 40);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_force_key_unit)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstHarness *h = enc_harness (scene, "wfenc");
  GstBuffer *buf;
  GstEvent *e;
  gboolean seen_fku = FALSE;
  guint k, count = 0;

  for (k = 0; k < 3; k++) {
    gst_harness_push (h, wftest_frame_buffer (scene, k));
    gst_buffer_unref (gst_harness_pull (h));
  }
  /* drain the events so far */
  while ((e = gst_harness_try_pull_event (h)))
    gst_event_unref (e);

  fail_unless (gst_harness_push_upstream_event (h,
      gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE, TRUE,
          7)));
  gst_harness_push (h, wftest_frame_buffer (scene, 3));
  /* the downstream force-key-unit event precedes the I-frame */
  while ((e = gst_harness_try_pull_event (h))) {
    if (gst_video_event_is_force_key_unit (e)) {
      GstClockTime ts, running;
      gboolean all;

      fail_unless (gst_video_event_parse_downstream_force_key_unit (e, &ts,
          NULL, &running, &all, &count));
      fail_unless_equals_uint64 (ts, wftest_pts (3));
      fail_unless_equals_uint64 (running, wftest_pts (3));
      fail_unless (all);
      seen_fku = TRUE;
    }
    gst_event_unref (e);
  }
  fail_unless (seen_fku);
  fail_unless_equals_int (count, 7);
  buf = gst_harness_pull (h);
  fail_if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT));
  gst_buffer_unref (buf);

  /* and the stream goes on with P-frames */
  gst_harness_push (h, wftest_frame_buffer (scene, 4));
  buf = gst_harness_pull (h);
  fail_unless (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT));
  gst_buffer_unref (buf);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_levels_live_change)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstHarness *h = enc_harness (scene, "wfenc");
  GstBuffer *buf;
  GstCaps *caps;
  gint levels = 0;
  guint k;

  gst_harness_play (h);
  for (k = 0; k < 3; k++) {
    gst_harness_push (h, wftest_frame_buffer (scene, k));
    gst_buffer_unref (gst_harness_pull (h));
  }
  gst_harness_set (h, "wfenc", "levels", 64, NULL);
  gst_harness_push (h, wftest_frame_buffer (scene, 3));
  buf = gst_harness_pull (h);
  /* a change of levels comes with an I-frame and new caps */
  fail_if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT));
  gst_buffer_unref (buf);
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (gst_structure_get_int (gst_caps_get_structure (caps, 0),
      "levels", &levels));
  fail_unless_equals_int (levels, 64);
  gst_caps_unref (caps);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_clipping_warned)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  guint variant, k;

  /* range=fixed with a range-limit far below the motion: counted in
   * "clipped" and one warning; the default adaptive range never clips */
  for (variant = 0; variant < 2; variant++) {
    GstHarness *h = enc_harness (scene,
        variant == 0 ? "wfenc range=fixed range-limit=0.001 key-int-max=1"
                     : "wfenc");
    GstBus *bus = wftest_attach_bus (h);
    GstMessage *msg;
    guint64 clipped = G_MAXUINT64;
    guint warnings = 0;

    gst_harness_play (h);
    for (k = 0; k < 6; k++) {
      fail_unless_equals_int (gst_harness_push (h,
                                  wftest_frame_buffer (scene, k)),
          GST_FLOW_OK);
      gst_buffer_unref (gst_harness_pull (h));
    }
    GstElement *enc = gst_harness_find_element (h, "wfenc");

    g_object_get (enc, "clipped", &clipped, NULL);
    gst_object_unref (enc);
    while ((msg = wftest_pop (bus, GST_MESSAGE_WARNING))) {
      warnings++;
      gst_message_unref (msg);
    }
    if (variant == 0) {
      fail_unless (clipped > 0);
      fail_unless_equals_int (warnings, 1);
    } else {
      fail_unless (clipped == 0);
      fail_unless_equals_int (warnings, 0);
    }
    wftest_detach_bus (h, bus);
    gst_harness_teardown (h);
  }
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_bad_caps)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstHarness *h = gst_harness_new ("wfenc");
  GstBus *bus = wftest_attach_bus (h);
  GstMessage *msg;
  GstBuffer *buf;
  GstCaps *caps;
  GError *err = NULL;

  gst_harness_play (h);
  /* no model in the caps (a sticky event: the push itself may succeed) */
  caps = gst_caps_from_string (WF_CAPS_RAW_NAME ",framerate=30/1");
  gst_harness_push_event (h, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  msg = wftest_pop (bus, GST_MESSAGE_ERROR);
  fail_unless (msg != NULL);
  gst_message_parse_error (msg, &err, NULL);
  fail_unless (strstr (err->message, "model") != NULL, "%s", err->message);
  g_error_free (err);
  gst_message_unref (msg);

  /* good caps, then a frame of the wrong size */
  gst_harness_set_src_caps (h, grid_caps (scene));
  buf = gst_buffer_new_allocate (NULL, 12, NULL);
  gst_buffer_memset (buf, 0, 0, 12);
  fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_ERROR);
  msg = wftest_pop (bus, GST_MESSAGE_ERROR);
  fail_unless (msg != NULL);
  gst_message_unref (msg);

  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* profile=lowdelay through wfdec: every coordinate within max-error, and a
 * change of max-error while playing applies from the next frame (an
 * I-frame); the caps say the profile. */
GST_START_TEST (test_enc_lowdelay_max_error)
{
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = enc_harness (scene,
      "wfenc profile=lowdelay max-error=0.001 ! wfdec");
  gsize floats = (gsize) scene->num_vertices * 3;
  float *orig = g_new (float, floats);
  GstElement *enc = gst_harness_find_element (h, "wfenc");
  gfloat me = 0.0f;
  guint k;

  g_object_get (enc, "max-error", &me, NULL);
  fail_unless (me == 0.001f);
  gst_harness_play (h);
  for (k = 0; k < 12; k++) {
    GstBuffer *out;
    GstMapInfo map;
    gdouble bound = k < 6 ? 0.001 : 0.0001, worst = 0.0;
    gsize j;

    if (k == 6)
      gst_harness_set (h, "wfenc", "max-error", 0.0001f, NULL);
    wftest_grid_frame (scene, k, orig);
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_frame_buffer (scene, k)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless (out != NULL);
    fail_unless (gst_buffer_map (out, &map, GST_MAP_READ));
    fail_unless_equals_int (map.size, floats * sizeof (float));
    for (j = 0; j < floats; j++) {
      gdouble d = fabs ((gdouble) ((float *) map.data)[j] - orig[j]);
      worst = d > worst ? d : worst;
    }
    fail_unless (worst <= bound * (1.0 + 1e-5), "frame %u: error %g > %g", k,
        worst, bound);
    gst_buffer_unmap (out, &map);
    gst_buffer_unref (out);
  }
  gst_object_unref (enc);
  g_free (orig);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_enc_latency)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstHarness *h = enc_harness (scene, "wfenc");
  GstQuery *q = gst_query_new_latency ();
  gboolean live;
  GstClockTime min, max;

  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  fail_unless_equals_uint64 (min, 0);
  gst_query_unref (q);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* The element pair gives exactly what the core's decoder gives for the same
 * stream, and the PSNR the core computes on it. */
GST_START_TEST (test_roundtrip_matches_core)
{
  const guint n = 60;
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = enc_harness (scene, "wfenc key-int-max=20 ! wfdec");
  WfEncoderParams params;
  WfEncoder *enc;
  WfDecoder *dec;
  WfMetrics *m_elem, *m_core;
  WfMetricsSummary s_elem, s_core;
  gsize floats = (gsize) scene->num_vertices * 3;
  float *orig = g_new (float, floats), *core = g_new (float, floats);
  guint8 *coded;
  guint k;
  int st;

  wf_encoder_params_default (&params);
  params.levels = 256;
  params.key_int = 20;
  params.range_mode = WF_RANGE_ADAPTIVE;
  enc = wf_encoder_new (scene, &params, &st);
  dec = wf_decoder_new (scene, &st);
  fail_unless (enc && dec);
  coded = g_malloc (wf_encoder_frame_bound (enc));
  m_elem = wf_metrics_new (scene, n);
  m_core = wf_metrics_new (scene, n);

  for (k = 0; k < n; k++) {
    GstBuffer *out;
    GstMapInfo map;
    size_t written;

    wftest_grid_frame (scene, k, orig);
    fail_unless_equals_int (wf_encoder_encode (enc, orig, coded,
                                wf_encoder_frame_bound (enc), &written, NULL),
        WF_OK);
    fail_unless_equals_int (wf_decoder_decode (dec, coded, written, core, NULL),
        WF_OK);

    fail_unless_equals_int (gst_harness_push (h,
                                wftest_frame_buffer (scene, k)),
        GST_FLOW_OK);
    out = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), wftest_pts (k));
    gst_buffer_map (out, &map, GST_MAP_READ);
    fail_unless_equals_int (map.size, floats * sizeof (float));
    fail_unless (memcmp (map.data, core, map.size) == 0, "frame %u", k);
    wf_metrics_add (m_elem, orig, (const float *) map.data, NULL);
    gst_buffer_unmap (out, &map);
    gst_buffer_unref (out);
    wf_metrics_add (m_core, orig, core, NULL);
  }
  wf_metrics_summary (m_elem, &s_elem);
  wf_metrics_summary (m_core, &s_core);
  fail_unless_equals_int (s_elem.frames, n);
  fail_unless_equals_float (s_elem.mean_psnr_db, s_core.mean_psnr_db);
  fail_unless (s_elem.mean_psnr_db > 35.0, "PSNR %f", s_elem.mean_psnr_db);
  GST_INFO ("round trip PSNR %.2f dB", s_elem.mean_psnr_db);

  wf_metrics_free (m_elem);
  wf_metrics_free (m_core);
  g_free (coded);
  g_free (orig);
  g_free (core);
  wf_encoder_free (enc);
  wf_decoder_free (dec);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* A wfdec harness (the element itself when `dec` has no properties) fed
 * with n frames of the 8 x 8 grid wave coded by `enc`; with `bus`, a bus
 * attached before the caps. */
typedef struct
{
  WfScene *scene;
  GstBuffer **f;
  guint n;
  GstHarness *h;
} DecRun;

static void
dec_run_start (DecRun *r, const gchar *enc, guint n, const gchar *dec,
    GstBus **bus)
{
  GstCaps *caps;

  r->scene = wftest_grid_scene (8, 1.0f);
  r->n = n;
  r->f = wftest_encode (r->scene, n, NULL, FALSE, &caps, "%s", enc);
  r->h = strchr (dec, ' ') ? gst_harness_new_parse (dec)
                           : gst_harness_new (dec);
  if (bus)
    *bus = wftest_attach_bus (r->h);
  gst_harness_set_src_caps (r->h, caps);
}

static void
dec_run_end (DecRun *r)
{
  gst_harness_teardown (r->h);
  wftest_free_frames (r->f, r->n);
  wf_scene_free (r->scene);
}

/* Expected values of wfdec's counters, in the order they are checked. */
typedef struct
{
  const gchar *field;
  guint64 value;
} StatWant;

static void
check_stats (GstHarness *h, const StatWant *want, guint n)
{
  guint i;

  for (i = 0; i < n; i++)
    fail_unless_equals_uint64 (stat_of (h, want[i].field), want[i].value);
}

/* Pulls the n frames of a regular output timeline: PTS (and duration) of
 * frame k. */
static void
check_timeline (GstHarness *h, guint n, gboolean durations)
{
  guint k;

  fail_unless_equals_int (gst_harness_buffers_in_queue (h), n);
  for (k = 0; k < n; k++) {
    GstBuffer *out = gst_harness_pull (h);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), wftest_pts (k));
    if (durations)
      fail_unless_equals_uint64 (GST_BUFFER_DURATION (out),
          wftest_pts (k + 1) - wftest_pts (k));
    gst_buffer_unref (out);
  }
}

/* One warning on the bus and no error. */
static void
check_one_warning (GstBus *bus)
{
  GstMessage *msg = wftest_pop (bus, GST_MESSAGE_WARNING);

  fail_unless (msg != NULL);
  gst_message_unref (msg);
  fail_unless (wftest_pop (bus, GST_MESSAGE_ERROR) == NULL);
}

/* A PTS jump of 3 intervals: 2 frames concealed, timeline kept regular, a
 * key unit requested. */
GST_START_TEST (test_dec_conceal_pts_jump)
{
  static const guint pushed[] = { 0, 1, 2, 5, 6, 7 };
  static const StatWant want[] = { { "decoded", 6 }, { "concealed", 2 },
    { "corrupt", 0 } };
  DecRun r;
  guint k;

  dec_run_start (&r, "wfenc", 8, "wfdec", NULL);
  for (k = 0; k < G_N_ELEMENTS (pushed); k++) {
    GstBuffer *b = gst_buffer_ref (r.f[pushed[k]]);

    if (pushed[k] == 5) {
      b = gst_buffer_make_writable (b);
      GST_BUFFER_FLAG_SET (b, GST_BUFFER_FLAG_DISCONT);
    }
    fail_unless_equals_int (gst_harness_push (r.h, b), GST_FLOW_OK);
  }
  check_timeline (r.h, 8, TRUE);
  check_stats (r.h, want, G_N_ELEMENTS (want));
  fail_unless (wftest_key_requests (r.h) >= 1);
  dec_run_end (&r);
}

GST_END_TEST;

GST_START_TEST (test_dec_conceal_gap_event)
{
  static const StatWant want[] = { { "concealed", 2 }, { "decoded", 4 } };
  DecRun r;

  dec_run_start (&r, "wfenc", 6, "wfdec concealment=extrapolate", NULL);
  gst_harness_push (r.h, gst_buffer_ref (r.f[0]));
  gst_harness_push (r.h, gst_buffer_ref (r.f[1]));
  fail_unless (gst_harness_push_event (r.h,
      gst_event_new_gap (wftest_pts (2), wftest_pts (4) - wftest_pts (2))));
  gst_harness_push (r.h, gst_buffer_ref (r.f[4]));
  gst_harness_push (r.h, gst_buffer_ref (r.f[5]));
  check_timeline (r.h, 6, FALSE);
  check_stats (r.h, want, G_N_ELEMENTS (want));
  dec_run_end (&r);
}

GST_END_TEST;

/* Concealment by repetition outputs the last good frame. */
GST_START_TEST (test_dec_conceal_repeat)
{
  DecRun r;
  GstBuffer *a, *b;

  dec_run_start (&r, "wfenc", 3, "wfdec concealment=repeat", NULL);
  gst_harness_push (r.h, gst_buffer_ref (r.f[0]));
  gst_harness_push (r.h, gst_buffer_ref (r.f[2]));
  a = gst_harness_pull (r.h);
  b = gst_harness_pull (r.h);
  fail_unless (wftest_same_data (a, b));
  fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (1));
  gst_buffer_unref (a);
  gst_buffer_unref (b);
  dec_run_end (&r);
}

GST_END_TEST;

GST_START_TEST (test_dec_corrupt_frame)
{
  DecRun r;
  GstBus *bus;
  GstBuffer *bad;
  GstMapInfo map;
  guint k;

  dec_run_start (&r, "wfenc", 4, "wfdec", &bus);
  gst_harness_push (r.h, gst_buffer_ref (r.f[0]));
  /* frame 1 truncated to half its size */
  bad = gst_buffer_copy_region (r.f[1], GST_BUFFER_COPY_ALL, 0,
      gst_buffer_get_size (r.f[1]) / 2);
  fail_unless_equals_int (gst_harness_push (r.h, bad), GST_FLOW_OK);
  /* frame 2 with garbage after the header */
  bad = gst_buffer_copy_deep (r.f[2]);
  gst_buffer_map (bad, &map, GST_MAP_WRITE);
  for (k = 6; k < map.size; k++)
    map.data[k] = (guint8) (k * 151u + 7u);
  gst_buffer_unmap (bad, &map);
  fail_unless_equals_int (gst_harness_push (r.h, bad), GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_push (r.h, gst_buffer_ref (r.f[3])),
      GST_FLOW_OK);

  fail_unless_equals_int (gst_harness_buffers_in_queue (r.h), 4);
  fail_unless (stat_of (r.h, "corrupt") >= 1);
  fail_unless_equals_uint64 (stat_of (r.h, "decoded")
          + stat_of (r.h, "concealed"),
      4);
  check_one_warning (bus);
  fail_unless (wftest_key_requests (r.h) >= 1);

  wftest_detach_bus (r.h, bus);
  dec_run_end (&r);
}

GST_END_TEST;

/* While concealing, at most one key unit request per interval of stream
 * time; none once an I-frame arrived. */
GST_START_TEST (test_dec_request_rate_limit)
{
  static const StatWant want[] = { { "keyframe-requests", 4 },
    { "i-frames", 2 } };
  DecRun r;
  GstBuffer *out;
  guint k;

  dec_run_start (&r, "wfenc key-int-max=50", 70,
      "wfdec keyframe-request-interval=500000000", NULL);
  /* frame 1 lost; P-frames 2..49 then the I-frame 50 */
  for (k = 0; k < 70; k++) {
    if (k == 1)
      continue;
    fail_unless_equals_int (gst_harness_push (r.h, gst_buffer_ref (r.f[k])),
        GST_FLOW_OK);
    while ((out = gst_harness_try_pull (r.h)))
      gst_buffer_unref (out);
  }
  /* concealing from frame 1 (t=33 ms) to 49 (1.63 s): requests at frames
   * 1, 16, 31 and 46 (every 15 frames = 500 ms) */
  fail_unless_equals_int (wftest_key_requests (r.h), 4);
  check_stats (r.h, want, G_N_ELEMENTS (want));
  dec_run_end (&r);
}

GST_END_TEST;

/* P-frames before any I-frame (joining a stream): the reference model is
 * shown and key units are asked for; not counted as corrupt. */
GST_START_TEST (test_dec_join_mid_stream)
{
  static const StatWant want[] = { { "corrupt", 0 }, { "concealed", 3 },
    { "decoded", 2 } };
  DecRun r;
  guint k;

  dec_run_start (&r, "wfenc key-int-max=4", 6, "wfdec", NULL);
  for (k = 1; k < 6; k++)
    fail_unless_equals_int (gst_harness_push (r.h, gst_buffer_ref (r.f[k])),
        GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (r.h), 5);
  check_stats (r.h, want, G_N_ELEMENTS (want));
  fail_unless (wftest_key_requests (r.h) >= 1);
  dec_run_end (&r);
}

GST_END_TEST;

/* Frames of another model than the caps say: refused (counted, one
 * warning, no error, no output), and the caps' own frames still decode. */
GST_START_TEST (test_dec_model_mismatch)
{
  WfScene *b = wftest_grid_scene (8, 2.0f);
  GstCaps *caps_b;
  GstBuffer **fb = wftest_encode (b, 1, NULL, FALSE, &caps_b, "wfenc");
  DecRun r;
  GstBus *bus;

  dec_run_start (&r, "wfenc", 1, "wfdec", &bus);
  fail_unless_equals_int (gst_harness_push (r.h, gst_buffer_ref (fb[0])),
      GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (r.h), 0);
  fail_unless_equals_uint64 (stat_of (r.h, "foreign"), 1);
  check_one_warning (bus);
  fail_unless_equals_int (gst_harness_push (r.h, gst_buffer_ref (r.f[0])),
      GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (r.h), 1);
  fail_unless_equals_uint64 (stat_of (r.h, "decoded"), 1);

  wftest_detach_bus (r.h, bus);
  dec_run_end (&r);
  gst_caps_unref (caps_b);
  wftest_free_frames (fb, 1);
  wf_scene_free (b);
}

GST_END_TEST;

GST_START_TEST (test_dec_bad_caps)
{
  GstHarness *h = gst_harness_new ("wfdec");
  GstBus *bus = wftest_attach_bus (h);
  GstBuffer *junk = gst_buffer_new_wrapped (g_strdup ("not a model"), 11);
  GstCaps *caps = gst_caps_new_simple (WF_CAPS_CODED_NAME, "profile",
      G_TYPE_STRING, "paper", "framerate", GST_TYPE_FRACTION, 30, 1,
      "codec_data", GST_TYPE_BUFFER, junk, NULL);
  GstMessage *msg;

  gst_harness_play (h);
  gst_harness_push_event (h, gst_event_new_caps (caps));
  msg = wftest_pop (bus, GST_MESSAGE_ERROR);
  fail_unless (msg != NULL);
  gst_message_unref (msg);
  gst_caps_unref (caps);
  gst_buffer_unref (junk);
  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
}

GST_END_TEST;

static Suite *
wfcodec_suite (void)
{
  Suite *s = suite_create ("wfcodec");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_enc_caps);
  tcase_add_test (tc, test_enc_flags);
  tcase_add_test (tc, test_enc_default_only_first_key);
  tcase_add_test (tc, test_enc_force_key_unit);
  tcase_add_test (tc, test_enc_levels_live_change);
  tcase_add_test (tc, test_enc_clipping_warned);
  tcase_add_test (tc, test_enc_lowdelay_max_error);
  tcase_add_test (tc, test_enc_bad_caps);
  tcase_add_test (tc, test_enc_latency);
  tcase_add_test (tc, test_roundtrip_matches_core);
  tcase_add_test (tc, test_dec_conceal_pts_jump);
  tcase_add_test (tc, test_dec_conceal_gap_event);
  tcase_add_test (tc, test_dec_conceal_repeat);
  tcase_add_test (tc, test_dec_corrupt_frame);
  tcase_add_test (tc, test_dec_request_rate_limit);
  tcase_add_test (tc, test_dec_join_mid_stream);
  tcase_add_test (tc, test_dec_model_mismatch);
  tcase_add_test (tc, test_dec_bad_caps);
  return s;
}

GST_CHECK_MAIN (wfcodec);
