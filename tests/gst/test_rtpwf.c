/* rtpwfpay and rtpwfdepay under GstHarness: bit-exact round trips (small
 * frames and frames above a tiny MTU), empty-frame runs and the marker bit,
 * config packets at the start / every interval / before I-frames / on a key
 * unit request, fragment loss, GstRTPPacketLost, duplicates, reordering,
 * joining mid-stream, truncated and random packets, reference timestamp
 * meta, and a full wftestsrc ! wfenc ! rtpwfpay ! rtpwfdepay ! wfdec
 * pipeline. */
#include "wfgsttest.h"
#include "wfmeshio.h"
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>

static guint
motion_all (guint k)
{
  return k;
}

/* moving 0..9, frozen 10..24, moving again from 25 */
static guint
motion_pause (guint k)
{
  return k < 10 ? k : (k < 25 ? 9 : k - 15);
}

static WfFrameType
frame_type (GstBuffer * b)
{
  GstMapInfo map;
  WfFrameType t = WF_FRAME_P;

  gst_buffer_map (b, &map, GST_MAP_READ);
  fail_unless_equals_int (wf_frame_peek (map.data, map.size, &t, NULL), WF_OK);
  gst_buffer_unmap (b, &map);
  return t;
}

static GstHarness *
pay_harness (GstCaps * coded, const gchar * props)
{
  gchar *desc = g_strdup_printf ("rtpwfpay %s", props ? props : "");
  GstHarness *h = gst_harness_new_parse (desc);

  g_free (desc);
  gst_harness_set_src_caps (h, gst_caps_ref (coded));
  return h;
}

/* Pays frames [from, to) and appends every packet to pkts. */
static void
pay_range (GstHarness * h, GstBuffer ** f, guint from, guint to,
    GPtrArray * pkts)
{
  GstBuffer *b;
  guint k;

  for (k = from; k < to; k++)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[k])),
        GST_FLOW_OK);
  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (pkts, b);
}

/* Pays all frames (and EOS, to flush a pending empty run). */
static GPtrArray *
pay_all (GstCaps * coded, GstBuffer ** f, guint n, const gchar * props,
    GstCaps ** rtp_caps)
{
  GstHarness *h = pay_harness (coded, props);
  GPtrArray *pkts = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  GstBuffer *b;

  pay_range (h, f, 0, n, pkts);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (pkts, b);
  *rtp_caps = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  return pkts;
}

typedef struct
{
  WfRtpHeader h;
  gsize hsize, size;
  gboolean marker;
  guint32 ts;
  guint16 seq;
} PktInfo;

static PktInfo
pkt_info (GstBuffer * b)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  PktInfo pi;

  memset (&pi, 0, sizeof (pi));
  fail_unless (gst_rtp_buffer_map (b, GST_MAP_READ, &rtp));
  pi.size = gst_rtp_buffer_get_payload_len (&rtp);
  fail_unless_equals_int (wf_rtp_header_parse (gst_rtp_buffer_get_payload
          (&rtp), pi.size, &pi.h, &pi.hsize), WF_OK);
  pi.marker = gst_rtp_buffer_get_marker (&rtp);
  pi.ts = gst_rtp_buffer_get_timestamp (&rtp);
  pi.seq = gst_rtp_buffer_get_seq (&rtp);
  gst_rtp_buffer_unmap (&rtp);
  return pi;
}

static GstHarness *
depay_harness (GstCaps * rtp_caps)
{
  GstHarness *h = gst_harness_new ("rtpwfdepay");

  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  return h;
}

static void
push_pkt (GstHarness * h, GstBuffer * p)
{
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
      GST_FLOW_OK);
}

static GPtrArray *
pull_all (GstHarness * h)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  GstBuffer *b;

  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (out, b);
  return out;
}

static guint64
stat_of (GstHarness * h, const gchar * element, const gchar * field)
{
  return wftest_harness_stat (h, element, "wf-stats", field);
}

static void
assert_same_frame (GstBuffer * got, GstBuffer * want, guint k)
{
  GstMapInfo a, b;

  gst_buffer_map (got, &a, GST_MAP_READ);
  gst_buffer_map (want, &b, GST_MAP_READ);
  fail_unless (a.size == b.size && memcmp (a.data, b.data, a.size) == 0,
      "frame %u differs (%" G_GSIZE_FORMAT " vs %" G_GSIZE_FORMAT " bytes)",
      k, a.size, b.size);
  gst_buffer_unmap (got, &a);
  gst_buffer_unmap (want, &b);
  fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (got,
          GST_BUFFER_FLAG_DELTA_UNIT), GST_BUFFER_FLAG_IS_SET (want,
          GST_BUFFER_FLAG_DELTA_UNIT));
  /* empty runs carry 90 kHz offsets: within a nanosecond */
  fail_unless (ABS ((gint64) GST_BUFFER_PTS (got) -
          (gint64) GST_BUFFER_PTS (want)) <= 1, "frame %u pts %"
      GST_TIME_FORMAT " vs %" GST_TIME_FORMAT, k,
      GST_TIME_ARGS (GST_BUFFER_PTS (got)),
      GST_TIME_ARGS (GST_BUFFER_PTS (want)));
}

/* The whole stream through pay ! depay; checks every frame bit-exact. */
static void
roundtrip (const WfScene * scene, guint n, guint key_int, WfTestMotion motion,
    const gchar * props, guint max_packet, guint * fragments)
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
      fail_unless (gst_buffer_get_size (p) <= max_packet, "packet %u: %"
          G_GSIZE_FORMAT " bytes", i, gst_buffer_get_size (p));
    if (pi.h.type == WF_RTP_FRAGMENT)
      frag++;
    push_pkt (h, p);
  }
  out = pull_all (h);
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
  fail_unless (gst_caps_is_equal (out_caps, coded));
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
  fail_unless_equals_int (wf_scene_checksum (parsed), wf_scene_checksum (scene));
  fail_unless_equals_int (cfg.fps_n, TEST_FPS);
  fail_unless_equals_int (cfg.levels, 256);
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
        gint32 d = (gint32) (pi.ts - first_empty * 3000 -
            pkt_info (g_ptr_array_index (pkts, 0)).ts);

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
config_frames (GPtrArray * pkts)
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
      while (j < pkts->len && (next = pkt_info (g_ptr_array_index (pkts,
                      j))).h.type == WF_RTP_CONFIG)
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
  WfScene *scene = wftest_grid_scene (6, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 90, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts;
  GArray *at;
  guint i;

  /* 0: only at the start */
  pkts = pay_all (coded, f, 90, "config-interval=0 mtu=120", &rtp_caps);
  at = config_frames (pkts);
  fail_unless_equals_int (at->len, 1);
  fail_unless_equals_int (g_array_index (at, guint, 0), 0);
  fail_unless (pkt_info (g_ptr_array_index (pkts, 0)).h.count > 1,
      "the config should be fragmented at mtu 120");
  g_array_unref (at);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);

  /* -1: before every I-frame */
  pkts = pay_all (coded, f, 90, "config-interval=-1", &rtp_caps);
  at = config_frames (pkts);
  fail_unless_equals_int (at->len, 9);
  for (i = 0; i < at->len; i++)
    fail_unless_equals_int (g_array_index (at, guint, i), 10 * i);
  g_array_unref (at);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);

  /* 1 s at 30 fps: frames 0, 30, 60 */
  pkts = pay_all (coded, f, 90, "config-interval=1", &rtp_caps);
  at = config_frames (pkts);
  fail_unless_equals_int (at->len, 3);
  for (i = 0; i < at->len; i++)
    fail_unless_equals_int (g_array_index (at, guint, i), 30 * i);
  g_array_unref (at);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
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
  GPtrArray *pkts = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  GstEvent *e;
  gboolean forwarded = FALSE;
  GArray *at;

  pay_range (h, f, 0, 5, pkts);
  while ((e = gst_harness_try_pull_upstream_event (h)))
    gst_event_unref (e);
  fail_unless (gst_harness_push_upstream_event (h,
          gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE,
              TRUE, 1)));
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

/* Events of type `type` the depay pushed downstream. */
static GPtrArray *
events_of (GstHarness * h, GstEventType type)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_event_unref);
  GstEvent *e;

  while ((e = gst_harness_try_pull_event (h))) {
    if (GST_EVENT_TYPE (e) == type)
      g_ptr_array_add (out, e);
    else
      gst_event_unref (e);
  }
  return out;
}

/* Index of the output buffer with this PTS, or -1. */
static gint
find_pts (GPtrArray * out, GstClockTime pts)
{
  guint i;

  for (i = 0; i < out->len; i++)
    if (GST_BUFFER_PTS (g_ptr_array_index (out, i)) == pts)
      return (gint) i;
  return -1;
}

GST_START_TEST (test_fragment_loss)
{
  WfScene *scene = wftest_grid_scene (12, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 12, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 12, "mtu=200", &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out, *gaps;
  guint i, dropped = 0, count = 0;
  GstClockTime ts, dur;
  gint at;

  for (i = 0; i < pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));

    /* lose the second fragment of frame 5 */
    if (pi.h.type == WF_RTP_FRAGMENT && pi.h.number == 5 && pi.h.index == 1) {
      dropped++;
      count = pi.h.count;
      continue;
    }
    push_pkt (h, g_ptr_array_index (pkts, i));
  }
  fail_unless_equals_int (dropped, 1);
  fail_unless (count >= 2);
  out = pull_all (h);
  fail_unless_equals_int (out->len, 11);
  fail_unless_equals_int (find_pts (out, wftest_pts (5)), -1);
  at = find_pts (out, wftest_pts (6));
  fail_unless (at == 5);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    guint k = i < 5 ? i : i + 1;

    assert_same_frame (b, f[k], k);
    /* DISCONT on the first output and on the one after the loss only */
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (b, GST_BUFFER_FLAG_DISCONT),
        i == 0 || k == 6);
  }
  /* the loss reaches wfdec by the frame counter of frame 6, no GAP */
  gaps = events_of (h, GST_EVENT_GAP);
  fail_unless_equals_int (gaps->len, 0);
  (void) ts;
  (void) dur;
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames-lost"), 1);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "fragments-lost"), 1);
  g_ptr_array_unref (gaps);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 12);
  wf_scene_free (scene);
}

GST_END_TEST;

static GstEvent *
packet_lost_event (GstClockTime ts, GstClockTime dur)
{
  return gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
      gst_structure_new ("GstRTPPacketLost",
          "seqnum", G_TYPE_UINT, 0,
          "timestamp", G_TYPE_UINT64, ts,
          "duration", G_TYPE_UINT64, dur,
          "retry", G_TYPE_UINT, 0, NULL));
}

GST_START_TEST (test_packet_lost_event)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 20, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts = pay_all (coded, f, 20, "config-interval=-1", &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out, *gaps;
  GstClockTime ts, dur;
  gboolean cfg_dropped = FALSE;
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);
    guint k = (guint) gst_util_uint64_scale_round (GST_BUFFER_PTS (p),
        TEST_FPS, GST_SECOND);

    if (k == 7 && pi.h.type == WF_RTP_FRAME) {
      /* a whole frame lost: the jitterbuffer says so */
      fail_unless (gst_harness_push_event (h,
              packet_lost_event (wftest_pts (7), wftest_pts (1))));
      continue;
    }
    if (k == 10 && pi.h.type == WF_RTP_CONFIG && !cfg_dropped) {
      /* a config packet lost: its I-frame still arrives, no GAP for it */
      cfg_dropped = TRUE;
      fail_unless (gst_harness_push_event (h,
              packet_lost_event (wftest_pts (10), 0)));
      continue;
    }
    push_pkt (h, p);
  }
  fail_unless (cfg_dropped);
  out = pull_all (h);
  fail_unless_equals_int (out->len, 19);
  fail_unless_equals_int (find_pts (out, wftest_pts (7)), -1);
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 7),
          GST_BUFFER_FLAG_DISCONT));
  fail_unless (find_pts (out, wftest_pts (10)) == 9);
  /* no GAP: frame 8's counter tells wfdec; the lost config costs nothing */
  gaps = events_of (h, GST_EVENT_GAP);
  fail_unless_equals_int (gaps->len, 0);
  (void) ts;
  (void) dur;
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "lost-events"), 2);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames-lost"), 1);
  g_ptr_array_unref (gaps);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 20);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_duplicates_and_reordering)
{
  WfScene *scene = wftest_grid_scene (12, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 12, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 12, "mtu=200", &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out;
  guint i;

  /* every packet twice, and the fragments of each frame in reverse order */
  for (i = 0; i < pkts->len;) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));
    guint n = pi.h.type == WF_RTP_FRAGMENT ? pi.h.count : 1, j;

    for (j = 0; j < n; j++) {
      GstBuffer *p = g_ptr_array_index (pkts, i + n - 1 - j);

      push_pkt (h, p);
      push_pkt (h, p);
    }
    i += n;
  }
  out = pull_all (h);
  fail_unless_equals_int (out->len, 12);
  for (i = 0; i < 12; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[i], i);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames-lost"), 0);
  fail_unless (stat_of (h, "rtpwfdepay", "duplicates") >= pkts->len / 2);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 12);
  wf_scene_free (scene);

  /* whole frames out of order: the late one is dropped, output stays in
   * order */
  scene = wftest_grid_scene (4, 1.0f);
  f = wftest_encode (scene, 10, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  pkts = pay_all (coded, f, 10, NULL, &rtp_caps);
  h = depay_harness (rtp_caps);
  fail_unless_equals_int (pkts->len, 11);       /* config + 10 frames */
  for (i = 0; i < pkts->len; i++)
    push_pkt (h, g_ptr_array_index (pkts, i == 5 ? 6 : i == 6 ? 5 : i));
  out = pull_all (h);
  fail_unless_equals_int (out->len, 9);
  for (i = 1; i < out->len; i++)
    fail_unless (GST_BUFFER_PTS (g_ptr_array_index (out, i)) >
        GST_BUFFER_PTS (g_ptr_array_index (out, i - 1)));
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "late"), 1);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 10);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_join_mid_stream)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 40, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts = pay_all (coded, f, 40,
      "config-interval=-1 caps-config-max=0 mtu=400", &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out;
  GstEvent *e;
  guint i, requests = 0, waiting = 0;

  g_object_set (h->element, "keyframe-request-interval", (guint64) 0, NULL);
  fail_unless (gst_structure_get_string (gst_caps_get_structure (rtp_caps, 0),
          "config") == NULL);
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (13))
      push_pkt (h, p);
  }
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (13)
        && GST_BUFFER_PTS (p) < wftest_pts (20)
        && pkt_info (p).h.type != WF_RTP_CONFIG)
      waiting++;
  }
  fail_unless (waiting >= 7);
  out = pull_all (h);
  /* nothing before the config and the I-frame at 20 */
  fail_unless_equals_int (out->len, 20);
  for (i = 0; i < out->len; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[20 + i], 20 + i);
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 0),
          GST_BUFFER_FLAG_DISCONT));
  /* every packet while waiting is skipped and asks for a key unit */
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "skipped"), waiting);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "config-received"), 2);
  while ((e = gst_harness_try_pull_upstream_event (h))) {
    requests += gst_video_event_is_force_key_unit (e);
    gst_event_unref (e);
  }
  fail_unless_equals_int (requests, waiting);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "keyframe-requests"),
      waiting);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 40);
  wf_scene_free (scene);
}

GST_END_TEST;

/* A copy of RTP packet p with its payload replaced by data. */
static GstBuffer *
with_payload (GstBuffer * p, const guint8 * data, guint size)
{
  GstRTPBuffer in = GST_RTP_BUFFER_INIT, out = GST_RTP_BUFFER_INIT;
  GstBuffer *b = gst_rtp_buffer_new_allocate (size, 0, 0);

  fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &in));
  fail_unless (gst_rtp_buffer_map (b, GST_MAP_WRITE, &out));
  gst_rtp_buffer_set_payload_type (&out, gst_rtp_buffer_get_payload_type (&in));
  gst_rtp_buffer_set_seq (&out, gst_rtp_buffer_get_seq (&in));
  gst_rtp_buffer_set_timestamp (&out, gst_rtp_buffer_get_timestamp (&in));
  gst_rtp_buffer_set_ssrc (&out, gst_rtp_buffer_get_ssrc (&in));
  if (size)
    memcpy (gst_rtp_buffer_get_payload (&out), data, size);
  gst_rtp_buffer_unmap (&out);
  gst_rtp_buffer_unmap (&in);
  GST_BUFFER_PTS (b) = GST_BUFFER_PTS (p);
  return b;
}

GST_START_TEST (test_garbage)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 20, motion_all, FALSE, &coded,
      "wfenc key-int-max=5");
  GPtrArray *pkts = pay_all (coded, f, 20, "mtu=300 config-interval=-1",
      &rtp_caps);
  guint64 rng = 20240501;
  GstHarness *joined = depay_harness (rtp_caps);
  GstCaps *bare = gst_caps_from_string ("application/x-rtp, "
      "media=application, clock-rate=90000, encoding-name=X-WIREFRAME");
  GstHarness *fresh = depay_harness (bare);
  GstHarness *hs[2] = { joined, fresh };
  guint8 buf[1500];
  guint i, k, pushed = 0;

  /* the first harness has the stream (model and state) before the garbage */
  for (i = 0; i < pkts->len; i++)
    push_pkt (joined, g_ptr_array_index (pkts, i));
  g_ptr_array_unref (pull_all (joined));

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    guint size;

    fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp));
    size = gst_rtp_buffer_get_payload_len (&rtp);
    memcpy (buf, gst_rtp_buffer_get_payload (&rtp), size);
    gst_rtp_buffer_unmap (&rtp);
    for (k = 0; k < 2; k++) {
      GstHarness *h = hs[k];
      guint len, j, n;

      /* every truncated payload */
      for (len = 0; len < size; len++) {
        gst_harness_push (h, with_payload (p, buf, len));
        pushed++;
      }
      /* bit flips and random bytes after a valid first byte */
      for (n = 0; n < 20; n++) {
        guint8 m[1500];

        memcpy (m, buf, size);
        for (j = 0; j < 1 + n % 4; j++) {
          guint bit = wfrng_range (&rng, 0, 8 * size);

          m[bit / 8] ^= (guint8) (1u << (bit % 8));
        }
        gst_harness_push (h, with_payload (p, m, size));
        len = wfrng_range (&rng, 0, 400);
        for (j = 0; j < len; j++)
          m[j] = (guint8) wfrng_next (&rng);
        if (len)
          m[0] = (guint8) (0x40 | (wfrng_range (&rng, 0, 8) << 3)
              | (m[0] & 4));
        gst_harness_push (h, with_payload (p, m, len));
        pushed += 2;
      }
      g_ptr_array_unref (pull_all (h));
    }
  }
  /* not even RTP */
  for (k = 0; k < 2; k++)
    for (i = 0; i < 50; i++) {
      guint len = wfrng_range (&rng, 0, 40), j;
      GstBuffer *b = gst_buffer_new_allocate (NULL, len, NULL);
      GstMapInfo map;

      gst_buffer_map (b, &map, GST_MAP_WRITE);
      for (j = 0; j < len; j++)
        map.data[j] = (guint8) wfrng_next (&rng);
      gst_buffer_unmap (b, &map);
      gst_harness_push (hs[k], b);
    }
  fail_unless (pushed > 1000);
  for (k = 0; k < 2; k++) {
    fail_unless (stat_of (hs[k], "rtpwfdepay", "bad-packets") > pushed / 8,
        "harness %u: %" G_GUINT64_FORMAT " bad of %u", k,
        stat_of (hs[k], "rtpwfdepay", "bad-packets"), pushed / 2);
    g_ptr_array_unref (pull_all (hs[k]));
    gst_harness_teardown (hs[k]);
  }
  gst_caps_unref (bare);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 20);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_reference_timestamp_meta)
{
  WfScene *scene = wftest_grid_scene (12, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 35, motion_pause, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 35, "mtu=200 max-empty-run=4",
      &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GstCaps *ntp = gst_caps_from_string ("timestamp/x-ntp");
  const GstClockTime base = 3900000000ull * GST_SECOND;
  GPtrArray *out;
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = gst_buffer_copy (g_ptr_array_index (pkts, i));

    /* as rtpbin does: the sender's NTP time of the packet's RTP time */
    gst_buffer_add_reference_timestamp_meta (p, ntp, base + GST_BUFFER_PTS (p),
        GST_CLOCK_TIME_NONE);
    fail_unless_equals_int (gst_harness_push (h, p), GST_FLOW_OK);
  }
  out = pull_all (h);
  fail_unless_equals_int (out->len, 35);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    GstReferenceTimestampMeta *m =
        gst_buffer_get_reference_timestamp_meta (b, ntp);
    guint count = 0;
    gpointer state = NULL;
    GstMeta *meta;

    fail_unless (m != NULL, "frame %u has no reference timestamp", i);
    fail_unless (ABS ((gint64) m->timestamp - (gint64) (base +
                wftest_pts (i))) <= 1, "frame %u: %" GST_TIME_FORMAT, i,
        GST_TIME_ARGS (m->timestamp - base));
    while ((meta = gst_buffer_iterate_meta_filtered (b, &state,
                GST_REFERENCE_TIMESTAMP_META_API_TYPE)))
      count++;
    fail_unless_equals_int (count, 1);
  }
  g_ptr_array_unref (out);
  gst_caps_unref (ntp);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 35);
  wf_scene_free (scene);
}

GST_END_TEST;

/* rtpjitterbuffer clamps the PTS of a packet that would go backwards to
 * the previous one: the frame keeps the PTS it was given (the depayloader
 * passes the jitterbuffer's timing on), and no later frame moves. */
GST_START_TEST (test_clamped_pts)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 10, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 10, NULL, &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out;
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = gst_buffer_copy (g_ptr_array_index (pkts, i));

    /* packet 7 is frame 6 (after the config): stamped like frame 5 */
    if (i == 7)
      GST_BUFFER_PTS (p) = wftest_pts (5);
    fail_unless_equals_int (gst_harness_push (h, p), GST_FLOW_OK);
  }
  out = pull_all (h);
  fail_unless_equals_int (out->len, 10);
  for (i = 0; i < 10; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);

    if (i == 6) {
      fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (5));
      GST_BUFFER_PTS (b) = wftest_pts (6);
    }
    assert_same_frame (b, f[i], i);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 10);
  wf_scene_free (scene);
}

GST_END_TEST;

static guint64
element_stat (GstElement * pipe, const gchar * name, const gchar * prop,
    const gchar * field)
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
  GstElement *pipe = gst_parse_launch ("wftestsrc num-buffers=60 ! "
      "wfenc key-int-max=15 ! rtpwfpay name=p mtu=400 config-interval=-1 ! "
      "rtpwfdepay name=d ! wfdec name=w ! fakesink", &err);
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
          "configs-sent"), element_stat (pipe, "w", "stats", "i-frames"));
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (pipe);
}

GST_END_TEST;

/* ------------------------------------------------------------ slices */

/* A sequence of raw frames: the shared horse-gallop or a synthetic mesh. */
typedef struct
{
  WfScene *scene;
  guint n;
  gsize nf;                     /* floats per frame */
  float *frames;                /* n * nf */
  const gchar *name;
} Seq;

static gboolean
seq_horse (Seq * q, guint max_frames)
{
  const gchar *dir = g_getenv ("WF_DATA_DIR");
  gchar *obj, *pc2;
  WfAnim *anim = NULL;
  gboolean ok = FALSE;
  guint k;

  memset (q, 0, sizeof (*q));
  if (!dir || !*dir)
    return FALSE;
  obj = g_build_filename (dir, "horse-gallop", "mesh.obj", NULL);
  pc2 = g_build_filename (dir, "horse-gallop", "anim.pc2", NULL);
  if (g_file_test (obj, G_FILE_TEST_EXISTS) && g_file_test (pc2,
          G_FILE_TEST_EXISTS)) {
    fail_unless_equals_int (wf_mesh_read (obj, &q->scene), WF_OK);
    fail_unless_equals_int (wf_anim_open (pc2, q->scene, &anim), WF_OK);
    q->n = MIN (wf_anim_num_frames (anim), max_frames);
    q->nf = 3 * (gsize) q->scene->num_vertices;
    q->frames = g_new (float, q->n * q->nf);
    for (k = 0; k < q->n; k++)
      fail_unless_equals_int (wf_anim_read (anim, k, q->frames + k * q->nf),
          WF_OK);
    wf_anim_close (anim);
    q->name = "horse-gallop";
    ok = TRUE;
  }
  g_free (obj);
  g_free (pc2);
  return ok;
}

static void
seq_synth (Seq * q, WfPattern pattern, guint size, guint n)
{
  WfSynth *syn = wf_synth_new (pattern, size, 7, TEST_FPS, NULL);
  guint k;

  fail_unless (syn != NULL);
  memset (q, 0, sizeof (*q));
  q->scene = wf_scene_new ();
  {
    /* a copy of the synth's scene, so that the sequence owns it */
    const WfScene *src = wf_synth_scene (syn);
    guint i;

    for (i = 0; i < src->num_nodes; i++) {
      const WfNode *nd = &src->nodes[i];

      fail_unless_equals_int (wf_scene_add_node (q->scene, nd->name,
              nd->num_vertices, nd->positions, nd->num_faces, nd->face_start,
              nd->face_index), WF_OK);
    }
  }
  q->n = n;
  q->nf = 3 * (gsize) q->scene->num_vertices;
  q->frames = g_new (float, q->n * q->nf);
  for (k = 0; k < n; k++)
    wf_synth_frame (syn, k, q->frames + k * q->nf);
  wf_synth_free (syn);
  q->name = pattern == WF_PATTERN_CLOTH ? "cloth" : "sphere";
}

static void
seq_clear (Seq * q)
{
  wf_scene_free (q->scene);
  g_free (q->frames);
}

/* Codes the sequence with wfenc `props`. */
static GstBuffer **
encode_seq (const Seq * q, const gchar * props, GstCaps ** caps)
{
  gchar *desc = g_strdup_printf ("wfenc %s", props);
  GstHarness *h = gst_harness_new_parse (desc);
  GstBuffer **out = g_new0 (GstBuffer *, q->n);
  guint k;

  g_free (desc);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (q->scene, TEST_FPS, 1));
  for (k = 0; k < q->n; k++) {
    GstBuffer *in = gst_buffer_new_memdup (q->frames + k * q->nf,
        q->nf * sizeof (float));

    GST_BUFFER_PTS (in) = wftest_pts (k);
    GST_BUFFER_DURATION (in) = wftest_pts (k + 1) - wftest_pts (k);
    fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
    out[k] = gst_harness_pull (h);
    fail_unless (out[k] != NULL);
  }
  *caps = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  return out;
}

/* Frame index of every packet (config packets: -1), from the timestamps. */
static gint *
packet_frames (GPtrArray * pkts)
{
  gint *idx = g_new (gint, pkts->len);
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);

    idx[i] = pi.h.type == WF_RTP_CONFIG ? -1 :
        (gint) gst_util_uint64_scale_round (GST_BUFFER_PTS (p), TEST_FPS,
        GST_SECOND);
  }
  return idx;
}

/* What came out of rtpwfdepay ! wfdec for a set of dropped packets. */
typedef struct
{
  float *frames;                /* n * nf decoded */
  GPtrArray *coded;             /* the depayloader's output buffers */
  guint gaps;
  guint64 partial, slices_lost, frames_lost, bad, concealed, decoded;
} Received;

static void
received_clear (Received * r)
{
  g_free (r->frames);
  g_ptr_array_unref (r->coded);
}

/* Keeps what the depayloader pushes: buffers (for their flags), GAPs. */
static GstPadProbeReturn
depay_probe (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Received *r = data;

  if (info->type & GST_PAD_PROBE_TYPE_BUFFER)
    g_ptr_array_add (r->coded, gst_buffer_ref (GST_PAD_PROBE_INFO_BUFFER
            (info)));
  else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) == GST_EVENT_GAP)
    r->gaps++;
  return GST_PAD_PROBE_OK;
}

/* Pushes pkts (minus those with drop[i]) through rtpwfdepay ! wfdec; for
 * each dropped packet a GstRTPPacketLost event as rtpjitterbuffer sends. */
static void
receive (const Seq * q, GPtrArray * pkts, GstCaps * rtp_caps,
    const gboolean * drop, Received * r)
{
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  GstElement *d = gst_harness_find_element (h, "rtpwfdepay");
  GstBuffer *b;
  GstEvent *e;
  guint i, k = 0;
  GstPad *depay_src = gst_element_get_static_pad (d, "src");

  memset (r, 0, sizeof (*r));
  r->frames = g_new0 (float, q->n * q->nf);
  r->coded = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  /* keep what the depayloader pushes, to check flags */
  gst_pad_add_probe (depay_src, GST_PAD_PROBE_TYPE_BUFFER |
      GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, depay_probe, r, NULL);
  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (drop && drop[i]) {
      fail_unless (gst_harness_push_event (h,
              packet_lost_event (GST_BUFFER_PTS (p), 0)));
      continue;
    }
    push_pkt (h, p);
    while ((b = gst_harness_try_pull (h))) {
      GstMapInfo map;

      fail_unless (k < q->n);
      gst_buffer_map (b, &map, GST_MAP_READ);
      fail_unless_equals_int (map.size, q->nf * sizeof (float));
      memcpy (r->frames + k * q->nf, map.data, map.size);
      gst_buffer_unmap (b, &map);
      gst_buffer_unref (b);
      k++;
    }
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h))) {
    GstMapInfo map;

    fail_unless (k < q->n);
    gst_buffer_map (b, &map, GST_MAP_READ);
    memcpy (r->frames + k * q->nf, map.data, map.size);
    gst_buffer_unmap (b, &map);
    gst_buffer_unref (b);
    k++;
  }
  while ((e = gst_harness_try_pull_event (h)))
    gst_event_unref (e);
  fail_unless_equals_int (k, q->n);
  r->partial = stat_of (h, "rtpwfdepay", "partial-frames");
  r->slices_lost = stat_of (h, "rtpwfdepay", "slices-lost");
  r->frames_lost = stat_of (h, "rtpwfdepay", "frames-lost");
  r->bad = stat_of (h, "rtpwfdepay", "bad-packets");
  {
    GstElement *w = gst_harness_find_element (h, "wfdec");
    GstStructure *st = NULL;

    g_object_get (w, "stats", &st, NULL);
    fail_unless (gst_structure_get_uint64 (st, "concealed", &r->concealed));
    fail_unless (gst_structure_get_uint64 (st, "decoded", &r->decoded));
    gst_structure_free (st);
    gst_object_unref (w);
  }
  gst_object_unref (depay_src);
  gst_object_unref (d);
  gst_harness_teardown (h);
}

/* PSNR of frame `at` of a decoded sequence (WfMetrics over frames 0..at). */
static double
frame_psnr (const Seq * q, const float *dec, guint at)
{
  WfMetrics *m = wf_metrics_new (q->scene, q->n);
  WfMetricsFrame mf;
  guint k;

  memset (&mf, 0, sizeof (mf));
  for (k = 0; k <= at; k++)
    fail_unless_equals_int (wf_metrics_add (m, q->frames + k * q->nf,
            dec + k * q->nf, &mf), WF_OK);
  wf_metrics_free (m);
  fail_unless (mf.has_psnr);
  return mf.psnr_db;
}

static double
mean_psnr (const Seq * q, const float *dec)
{
  WfMetrics *m = wf_metrics_new (q->scene, q->n);
  WfMetricsSummary sum;
  guint k;

  for (k = 0; k < q->n; k++)
    fail_unless_equals_int (wf_metrics_add (m, q->frames + k * q->nf,
            dec + k * q->nf, NULL), WF_OK);
  wf_metrics_summary (m, &sum);
  wf_metrics_free (m);
  return sum.mean_psnr_db;
}

/* wfenc (sliced to the MTU) ! rtpwfpay mtu=1400 ! rtpwfdepay ! wfdec with
 * one SLICE packet of a frame dropped: the frame still comes out of the
 * depayloader (partial, DISCONT, no GAP), its other vertex ranges equal the
 * lossless decode exactly and only the dropped range is concealed; its
 * PSNR beats dropping the whole frame, which is a lost frame (no output
 * from the depayloader, a GAP, wfdec conceals it). */
static void
sliced_loss (Seq * q)
{
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = encode_seq (q, "max-slice-size=1372", &coded);
  GPtrArray *pkts = pay_all (coded, f, q->n, "mtu=1400", &rtp_caps);
  gint *pf = packet_frames (pkts);
  gboolean *drop = g_new0 (gboolean, pkts->len);
  guint *pkt0 = g_new0 (guint, q->n), *count = g_new0 (guint, q->n);
  guint i, k, at = q->n / 2, lost_pkt = 0, media_pkts = 0;
  guint64 coded_bytes = 0, rtp_bytes = 0;
  Received full, one, whole;
  double psnr_one, psnr_whole;
  WfRtpHeader lh;
  guint64 rng = 1400;

  /* packets per frame; all within the MTU; large frames go as slices */
  for (k = 0; k < q->n; k++)
    coded_bytes += gst_buffer_get_size (f[k]);
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);

    fail_unless (gst_buffer_get_size (p) <= 1400);
    if (pf[i] < 0)
      continue;
    fail_unless (pf[i] < (gint) q->n);
    fail_unless (pi.h.type != WF_RTP_FRAGMENT, "frame %d fragmented", pf[i]);
    if (count[pf[i]]++ == 0)
      pkt0[pf[i]] = i;
    rtp_bytes += gst_buffer_get_size (p);
    media_pkts++;
  }
  fail_unless (gst_buffer_get_size (f[at]) > 1400);
  fail_unless (count[at] >= 3, "frame %u in %u packets", at, count[at]);
  g_print ("%s: %u vertices, %u frames, mtu 1400: %.2f packets per frame "
      "(frame %u: %u), %" G_GUINT64_FORMAT " coded bytes, %" G_GUINT64_FORMAT
      " RTP bytes (headers included, configs excluded): overhead %.1f %%\n",
      q->name, q->scene->num_vertices, q->n, (double) media_pkts / q->n, at,
      count[at], coded_bytes, rtp_bytes,
      100.0 * ((double) rtp_bytes / coded_bytes - 1.0));

  /* lossless: bit-exact frames */
  receive (q, pkts, rtp_caps, NULL, &full);
  fail_unless_equals_int (full.coded->len, q->n);
  for (k = 0; k < q->n; k++)
    assert_same_frame (g_ptr_array_index (full.coded, k), f[k], k);
  fail_unless_equals_uint64 (full.partial, 0);
  fail_unless_equals_uint64 (full.concealed, 0);
  fail_unless_equals_uint64 (full.bad, 0);

  /* one packet (the middle one) of frame `at` dropped */
  lost_pkt = pkt0[at] + count[at] / 2;
  lh = pkt_info (g_ptr_array_index (pkts, lost_pkt)).h;
  fail_unless_equals_int (lh.type, WF_RTP_SLICE);
  drop[lost_pkt] = TRUE;
  receive (q, pkts, rtp_caps, drop, &one);
  fail_unless_equals_int (one.coded->len, q->n);
  fail_unless_equals_uint64 (one.partial, 1);
  fail_unless_equals_uint64 (one.frames_lost, 0);
  fail_unless_equals_uint64 (one.bad, 0);
  fail_unless_equals_uint64 (one.concealed, 0);
  fail_unless_equals_uint64 (one.decoded, q->n);
  fail_unless_equals_int (one.gaps, 0);
  {
    gsize ns = 0;
    GstBuffer *b = g_ptr_array_index (one.coded, at);
    GstMapInfo map;

    for (k = 0; k < q->n; k++) {
      GstBuffer *o = g_ptr_array_index (one.coded, k);

      fail_unless_equals_uint64 (GST_BUFFER_PTS (o), wftest_pts (k));
      fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (o,
              GST_BUFFER_FLAG_DISCONT), k == 0 || k == at);
      if (k != at)
        assert_same_frame (o, f[k], k);
    }
    /* the partial frame: every slice but those of the lost packet */
    gst_buffer_map (b, &map, GST_MAP_READ);
    fail_unless_equals_int (wf_frame_slices (map.data, map.size, NULL, 0, &ns),
        WF_OK);
    gst_buffer_unmap (b, &map);
    fail_unless_equals_uint64 (one.slices_lost, lh.count - ns);
    fail_unless (one.slices_lost >= 1);
  }
  {
    const gsize lo = 3 * (gsize) lh.first_vertex;
    const gsize hi = lo + 3 * (gsize) lh.num_vertices;
    const float *got = one.frames + at * q->nf, *want = full.frames + at * q->nf;
    const float *prev = full.frames + (at - 1) * q->nf;
    gsize j, differ = 0;

    for (j = 0; j < q->nf; j++) {
      if (j >= lo && j < hi) {
        /* concealed: wfdec's default repeats the previous frame */
        fail_unless (got[j] == prev[j], "sample %" G_GSIZE_FORMAT
            " not concealed", j);
        differ += got[j] != want[j];
      } else {
        fail_unless (got[j] == want[j], "sample %" G_GSIZE_FORMAT
            " of an arrived slice differs", j);
      }
    }
    fail_unless (differ > 0);
    /* frames before the loss are untouched */
    fail_unless (memcmp (one.frames, full.frames,
            at * q->nf * sizeof (float)) == 0);
  }

  /* every packet of frame `at` dropped: a lost frame */
  for (i = pkt0[at]; i < pkt0[at] + count[at]; i++)
    drop[i] = TRUE;
  receive (q, pkts, rtp_caps, drop, &whole);
  fail_unless_equals_int (whole.coded->len, q->n - 1);
  fail_unless_equals_uint64 (whole.partial, 0);
  fail_unless_equals_uint64 (whole.concealed, 1);
  /* by the frame counter, not a GAP */
  fail_unless_equals_int (whole.gaps, 0);
  fail_unless_equals_uint64 (whole.frames_lost, 1);
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (whole.coded, at),
          GST_BUFFER_FLAG_DISCONT));
  fail_unless_equals_uint64 (GST_BUFFER_PTS (g_ptr_array_index (whole.coded,
              at)), wftest_pts (at + 1));
  fail_unless (memcmp (whole.frames + at * q->nf, full.frames + (at - 1) *
          q->nf, q->nf * sizeof (float)) == 0);

  psnr_one = frame_psnr (q, one.frames, at);
  psnr_whole = frame_psnr (q, whole.frames, at);
  g_print ("%s frame %u: lossless %.2f dB, one of %u packets lost %.2f dB, "
      "whole frame lost %.2f dB\n", q->name, at,
      frame_psnr (q, full.frames, at), count[at], psnr_one, psnr_whole);
  fail_unless (psnr_one > psnr_whole + 3.0, "%.2f vs %.2f dB", psnr_one,
      psnr_whole);
  received_clear (&one);
  received_clear (&whole);

  /* one packet of every frame in several packets dropped at random: every
   * frame still comes out of the depayloader, those partial */
  memset (drop, 0, pkts->len * sizeof (gboolean));
  {
    guint sliced = 0;

    for (k = 0; k < q->n; k++)
      if (count[k] > 1) {
        drop[pkt0[k] + wfrng_range (&rng, 0, count[k])] = TRUE;
        sliced++;
      }
    fail_unless (sliced > q->n / 2);
    receive (q, pkts, rtp_caps, drop, &one);
    fail_unless_equals_int (one.coded->len, q->n);
    fail_unless_equals_uint64 (one.partial, sliced);
    fail_unless_equals_uint64 (one.concealed, 0);
    g_print ("%s, one random packet of every frame lost: mean PSNR %.2f dB "
        "(lossless %.2f dB)\n", q->name, mean_psnr (q, one.frames),
        mean_psnr (q, full.frames));
    received_clear (&one);
  }

  /* per frame: one packet lost alone vs the whole frame lost alone */
  if (g_getenv ("WF_SLICE_FIGURES")) {
    double sum_one = 0, sum_whole = 0;
    guint m = 0;

    for (k = 1; k < q->n; k++) {
      if (count[k] < 2)
        continue;
      memset (drop, 0, pkts->len * sizeof (gboolean));
      drop[pkt0[k] + wfrng_range (&rng, 0, count[k])] = TRUE;
      receive (q, pkts, rtp_caps, drop, &one);
      for (i = pkt0[k]; i < pkt0[k] + count[k]; i++)
        drop[i] = TRUE;
      receive (q, pkts, rtp_caps, drop, &whole);
      sum_one += frame_psnr (q, one.frames, k);
      sum_whole += frame_psnr (q, whole.frames, k);
      m++;
      received_clear (&one);
      received_clear (&whole);
    }
    g_print ("%s, over %u frames, each alone: one random packet lost "
        "%.2f dB, the whole frame lost %.2f dB (mean frame PSNR)\n",
        q->name, m, sum_one / m, sum_whole / m);
  }

  received_clear (&full);
  g_free (pkt0);
  g_free (count);
  g_free (drop);
  g_free (pf);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, q->n);
}

GST_START_TEST (test_slices_synth)
{
  Seq q;

  seq_synth (&q, WF_PATTERN_CLOTH, 8431, 16);
  sliced_loss (&q);
  seq_clear (&q);
}

GST_END_TEST;

GST_START_TEST (test_slices_horse)
{
  Seq q;

  if (!seq_horse (&q, 48)) {
    g_print ("horse-gallop: skipped (WF_DATA_DIR unset or data absent)\n");
    return;
  }
  sliced_loss (&q);
  seq_clear (&q);
}

GST_END_TEST;

/* Sliced frames whose slices do not fit the packets: byte-range fragments,
 * still bit-exact. */
GST_START_TEST (test_slices_too_large)
{
  Seq q;
  GstCaps *coded, *rtp_caps;
  GstBuffer **f;
  GPtrArray *pkts;
  GstHarness *h;
  GPtrArray *out;
  guint i, frag = 0;

  seq_synth (&q, WF_PATTERN_SPHERE, 3000, 6);
  f = encode_seq (&q, "max-slice-size=2000", &coded);
  pkts = pay_all (coded, f, q.n, "mtu=1400", &rtp_caps);
  h = depay_harness (rtp_caps);
  for (i = 0; i < pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));

    fail_unless (pi.h.type != WF_RTP_SLICE);
    frag += pi.h.type == WF_RTP_FRAGMENT;
    push_pkt (h, g_ptr_array_index (pkts, i));
  }
  fail_unless (frag > q.n);
  out = pull_all (h);
  fail_unless_equals_int (out->len, q.n);
  for (i = 0; i < q.n; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[i], i);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, q.n);
  seq_clear (&q);
}

GST_END_TEST;

/* The predictive profile: the config record and the depayloader's output
 * caps name it. */
GST_START_TEST (test_profile_predictive)
{
  Seq q;
  GstCaps *coded, *rtp_caps, *out_caps;
  GstBuffer **f;
  GPtrArray *pkts, *out;
  GstHarness *h;
  const gchar *b64;
  guchar *rec;
  gsize rec_size = 0;
  guint i;

  seq_synth (&q, WF_PATTERN_CLOTH, 1500, 8);
  f = encode_seq (&q, "profile=predictive max-slice-size=600", &coded);
  fail_unless_equals_string (gst_structure_get_string
      (gst_caps_get_structure (coded, 0), "profile"), "predictive");
  pkts = pay_all (coded, f, q.n, "mtu=628", &rtp_caps);
  b64 = gst_structure_get_string (gst_caps_get_structure (rtp_caps, 0),
      "config");
  fail_unless (b64 != NULL);
  rec = g_base64_decode (b64, &rec_size);
  fail_unless (rec_size > WF_RTP_CONFIG_RECORD_HEADER);
  fail_unless_equals_int (rec[1], WF_PROFILE_PREDICTIVE);
  g_free (rec);
  /* in-band config only: a receiver without SDP */
  {
    GstCaps *bare = gst_caps_from_string ("application/x-rtp, "
        "media=application, clock-rate=90000, encoding-name=X-WIREFRAME");

    h = depay_harness (bare);
    gst_caps_unref (bare);
  }
  for (i = 0; i < pkts->len; i++)
    push_pkt (h, g_ptr_array_index (pkts, i));
  out = pull_all (h);
  fail_unless_equals_int (out->len, q.n);
  for (i = 0; i < q.n; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[i], i);
  out_caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless_equals_string (gst_structure_get_string
      (gst_caps_get_structure (out_caps, 0), "profile"), "predictive");
  fail_unless (gst_caps_is_equal (out_caps, coded));
  gst_caps_unref (out_caps);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, q.n);
  seq_clear (&q);
}

GST_END_TEST;

/* Output PTS under jitter (lip sync): every frame leaves rtpwfdepay with
 * the PTS of the first of its packets to arrive, within 1 ms, for whole
 * frames, fragments and slices, the packets of a frame in order and
 * shuffled. Each packet is stamped on a drifting frame grid (0.5 ms per
 * frame, as a jitterbuffer's skew estimate moves) +-6 ms of its own, so
 * that two frames stay less than half a frame from the RTP clock's
 * distance, where the depayloader keeps the packet PTS (test_clamped_pts
 * has a PTS beyond that). */
static void
jittered_pts (const gchar * name, guint vertices, const gchar * enc_props,
    WfRtpType want, gboolean shuffle)
{
  Seq q;
  GstCaps *coded, *rtp_caps;
  GstBuffer **f;
  GPtrArray *pkts, *out;
  GstHarness *h;
  guint64 rng = 8431 + (shuffle ? 1 : 0);
  GstClockTime *first_pts;
  guint i, k, typed = 0;
  gdouble worst = 0.0;

  seq_synth (&q, WF_PATTERN_CLOTH, vertices, 20);
  f = encode_seq (&q, enc_props, &coded);
  pkts = pay_all (coded, f, q.n, "mtu=1400", &rtp_caps);
  first_pts = g_new (GstClockTime, q.n);
  for (k = 0; k < q.n; k++)
    first_pts[k] = GST_CLOCK_TIME_NONE;
  if (shuffle) {
    /* shuffle the packets of each frame among themselves */
    guint start = 0;

    while (start < pkts->len) {
      guint32 ts = pkt_info (g_ptr_array_index (pkts, start)).ts;
      guint end = start + 1, j;

      while (end < pkts->len
          && pkt_info (g_ptr_array_index (pkts, end)).ts == ts)
        end++;
      for (j = end - 1; j > start; j--) {
        guint o = start + (guint) wfrng_range (&rng, 0, (gint32) (j -
                start + 1));
        gpointer t = pkts->pdata[j];

        pkts->pdata[j] = pkts->pdata[o];
        pkts->pdata[o] = t;
      }
      start = end;
    }
  }
  h = depay_harness (rtp_caps);
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = gst_buffer_copy (g_ptr_array_index (pkts, i));
    PktInfo pi = pkt_info (p);
    gint64 j = (gint64) wfrng_range (&rng, -6000, 6001) * GST_USECOND;

    k = (guint) gst_util_uint64_scale_round (GST_BUFFER_PTS (p), TEST_FPS,
        GST_SECOND);
    /* a skew drift of 0.5 ms per frame and +-6 ms per packet */
    GST_BUFFER_PTS (p) = (GstClockTime) ((gint64) wftest_pts (k) + 100 *
        GST_MSECOND + (gint64) k * 500 * GST_USECOND + j);
    if (pi.h.type != WF_RTP_CONFIG) {
      fail_unless (pi.h.type == (guint) want, "%s: packet type %d", name,
          pi.h.type);
      typed++;
      fail_unless (k < q.n);
      if (!GST_CLOCK_TIME_IS_VALID (first_pts[k]))
        first_pts[k] = GST_BUFFER_PTS (p);
    }
    fail_unless_equals_int (gst_harness_push (h, p), GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless (want == WF_RTP_FRAME ? typed == q.n : typed > 2 * q.n,
      "%s: %u packets", name, typed);
  out = pull_all (h);
  fail_unless_equals_int (out->len, q.n);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    gdouble d = ((gdouble) GST_BUFFER_PTS (b) - (gdouble) first_pts[i]) /
        GST_MSECOND;

    worst = MAX (worst, ABS (d));
    fail_unless (ABS (d) <= 1.0, "%s%s: frame %u at %+.3f ms from its "
        "first packet", name, shuffle ? " (shuffled)" : "", i, d);
    GST_BUFFER_PTS (b) = GST_BUFFER_PTS (f[i]);
    assert_same_frame (b, f[i], i);
  }
  g_print ("%s%s: worst PTS offset from the first packet %.3f ms\n", name,
      shuffle ? " (shuffled)" : "", worst);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, q.n);
  g_free (first_pts);
  seq_clear (&q);
}

GST_START_TEST (test_jittered_pts)
{
  jittered_pts ("whole", 300, "", WF_RTP_FRAME, FALSE);
  jittered_pts ("fragments", 8431, "", WF_RTP_FRAGMENT, FALSE);
  jittered_pts ("fragments", 8431, "", WF_RTP_FRAGMENT, TRUE);
  jittered_pts ("slices", 8431, "max-slice-size=1372", WF_RTP_SLICE, FALSE);
  jittered_pts ("slices", 8431, "max-slice-size=1372", WF_RTP_SLICE, TRUE);
}

GST_END_TEST;

/* A copy of packet p with its RTP timestamp moved by dts and its PTS set. */
static GstBuffer *
retime (GstBuffer * p, gint64 dts, GstClockTime pts)
{
  GstBuffer *b = gst_buffer_copy_deep (p);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;

  fail_unless (gst_rtp_buffer_map (b, GST_MAP_WRITE, &rtp));
  gst_rtp_buffer_set_timestamp (&rtp,
      (guint32) (gst_rtp_buffer_get_timestamp (&rtp) + dts));
  gst_rtp_buffer_unmap (&rtp);
  GST_BUFFER_PTS (b) = pts;
  return b;
}

/* Issue 8 (3): a sender restart whose RTP timestamps start lower (or
 * higher) than the old stream's is followed from its first I-frame; before
 * the receiver object, every frame of the new stream was "late". */
GST_START_TEST (test_restart_timestamps)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 30, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts = pay_all (coded, f, 30, "config-interval=-1", &rtp_caps);
  const gint64 jumps[] = { -10 * 90000, +20 * 90000 };
  guint w, i;

  for (w = 0; w < G_N_ELEMENTS (jumps); w++) {
    GstHarness *h = depay_harness (rtp_caps);
    GPtrArray *out;

    for (i = 0; i < pkts->len; i++)
      push_pkt (h, g_ptr_array_index (pkts, i));
    /* the restarted sender: the same packets, timestamps moved, PTS later */
    for (i = 0; i < pkts->len; i++) {
      GstBuffer *p = g_ptr_array_index (pkts, i);

      fail_unless_equals_int (gst_harness_push (h, retime (p, jumps[w],
                  GST_BUFFER_PTS (p) + wftest_pts (30))), GST_FLOW_OK);
    }
    out = pull_all (h);
    fail_unless_equals_int (out->len, 60);
    fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 30),
            GST_BUFFER_FLAG_RESYNC));
    fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "restarts"), 1);
    fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "late"), 0);
    g_ptr_array_unref (out);
    gst_harness_teardown (h);
  }
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 30);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 8 (5): a first frame one frame early in RTP time does not move the
 * later frames: each keeps its packet's PTS. */
GST_START_TEST (test_first_frame_early)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 20, motion_all, FALSE, &coded,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 20, NULL, &rtp_caps);
  GstHarness *h = depay_harness (rtp_caps);
  GPtrArray *out;
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (GST_BUFFER_PTS (p) == wftest_pts (0)) {
      fail_unless_equals_int (gst_harness_push (h, retime (p, -3000,
                  GST_BUFFER_PTS (p))), GST_FLOW_OK);
    } else {
      push_pkt (h, p);
    }
  }
  out = pull_all (h);
  fail_unless_equals_int (out->len, 20);
  for (i = 0; i < out->len; i++)
    fail_unless_equals_uint64 (GST_BUFFER_PTS (g_ptr_array_index (out, i)),
        wftest_pts (i));
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 20);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 8 (1): one forged 22-byte packet (a frame of another model) and one
 * frame with a flipped checksum bit: rtpwfdepay ! wfdec goes on, every
 * frame decoded, the two counted as foreign. Before, wfdec posted an error
 * and the flow stopped. */
GST_START_TEST (test_forged_packet)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 20, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts = pay_all (coded, f, 20, NULL, &rtp_caps);
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  guint i, n = 0;
  GstBuffer *b;

  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);

    if (pi.h.type == WF_RTP_FRAME && (pi.h.number == 7 || pi.h.number == 12)) {
      /* the packet with the frame's model checksum changed, sent first */
      GstBuffer *bad = gst_buffer_copy_deep (p);
      GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
      guint8 *pl;

      fail_unless (gst_rtp_buffer_map (bad, GST_MAP_WRITE, &rtp));
      pl = gst_rtp_buffer_get_payload (&rtp);
      pl[pi.hsize + 3] ^= pi.h.number == 7 ? 0xff : 0x01;
      gst_rtp_buffer_unmap (&rtp);
      if (pi.h.number == 7) {
        /* forged: 12-byte RTP header + 4-byte payload header + 6 bytes */
        gst_buffer_resize (bad, 0, 12 + pi.hsize + 6);
        fail_unless_equals_int (gst_buffer_get_size (bad), 22);
      }
      fail_unless_equals_int (gst_harness_push (h, bad), GST_FLOW_OK);
    }
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
        GST_FLOW_OK);
  }
  while ((b = gst_harness_try_pull (h))) {
    n++;
    gst_buffer_unref (b);
  }
  fail_unless_equals_int (n, 20);
  {
    GstElement *d = gst_bin_get_by_name (GST_BIN (h->element), "rtpwfdepay0");
    GstStructure *st = NULL;
    guint64 foreign = 0;

    fail_unless (d != NULL);
    g_object_get (d, "wf-stats", &st, NULL);
    fail_unless (gst_structure_get_uint64 (st, "foreign-frames", &foreign));
    fail_unless_equals_uint64 (foreign, 2);
    gst_structure_free (st);
    gst_object_unref (d);
  }
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 20);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 8: a forged config of another model with the stream's SSRC in the
 * middle of the stream is held (configs-held), every frame still decodes;
 * before, the frames up to the next config were refused as foreign. An
 * empty run above max-empty-run is dropped whole (runs-refused). */
GST_START_TEST (test_forged_config_and_run)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  WfScene *other = wftest_grid_scene (5, 1.0f);
  GstCaps *coded, *rtp_caps, *coded_b, *rtp_caps_b;
  GstBuffer **f = wftest_encode (scene, 35, motion_pause, FALSE, &coded,
      "wfenc key-int-max=0");
  GstBuffer **fb = wftest_encode (other, 2, motion_all, FALSE, &coded_b,
      "wfenc key-int-max=0");
  GPtrArray *pkts = pay_all (coded, f, 35, "max-empty-run=4", &rtp_caps);
  GPtrArray *pkts_b = pay_all (coded_b, fb, 2, NULL, &rtp_caps_b);
  GstBuffer *forged = NULL, *b;
  GstHarness *h;
  guint i, n = 0, refused = 0, runs_of_4 = 0;

  for (i = 0; i < pkts_b->len && !forged; i++)
    if (pkt_info (g_ptr_array_index (pkts_b, i)).h.type == WF_RTP_CONFIG
        && pkt_info (g_ptr_array_index (pkts_b, i)).h.count == 1)
      forged = gst_buffer_copy_deep (g_ptr_array_index (pkts_b, i));
  fail_unless (forged != NULL);
  {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT, src = GST_RTP_BUFFER_INIT;
    GstBuffer *at = g_ptr_array_index (pkts, 5);

    fail_unless (gst_rtp_buffer_map (at, GST_MAP_READ, &src));
    fail_unless (gst_rtp_buffer_map (forged, GST_MAP_WRITE, &rtp));
    gst_rtp_buffer_set_ssrc (&rtp, gst_rtp_buffer_get_ssrc (&src));
    gst_rtp_buffer_set_timestamp (&rtp, gst_rtp_buffer_get_timestamp (&src));
    gst_rtp_buffer_set_seq (&rtp, gst_rtp_buffer_get_seq (&src));
    gst_rtp_buffer_unmap (&rtp);
    gst_rtp_buffer_unmap (&src);
    GST_BUFFER_PTS (forged) = GST_BUFFER_PTS (at);
  }
  h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  for (i = 0; i < pkts->len; i++) {
    if (i == 5)
      push_pkt (h, forged);
    push_pkt (h, g_ptr_array_index (pkts, i));
  }
  while ((b = gst_harness_try_pull (h))) {
    n++;
    gst_buffer_unref (b);
  }
  fail_unless_equals_int (n, 35);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "configs-held"), 1);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "foreign-frames"), 0);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "runs-refused"), 0);
  gst_harness_teardown (h);

  /* the runs of 4 above max-empty-run=3 are dropped, the rest go out */
  h = gst_harness_new_parse ("rtpwfdepay max-empty-run=3");
  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  for (i = 0; i < pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (pkts, i));

    if (pi.h.type == WF_RTP_EMPTY_RUN && pi.h.count > 3) {
      runs_of_4++;
      refused += pi.h.count;
    }
    push_pkt (h, g_ptr_array_index (pkts, i));
  }
  fail_unless (runs_of_4 > 0);
  n = 0;
  while ((b = gst_harness_try_pull (h))) {
    n++;
    gst_buffer_unref (b);
  }
  fail_unless_equals_int (n, 35 - refused);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "runs-refused"),
      runs_of_4);
  gst_harness_teardown (h);

  gst_buffer_unref (forged);
  g_ptr_array_unref (pkts);
  g_ptr_array_unref (pkts_b);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (rtp_caps_b);
  gst_caps_unref (coded);
  gst_caps_unref (coded_b);
  wftest_free_frames (f, 35);
  wftest_free_frames (fb, 2);
  wf_scene_free (scene);
  wf_scene_free (other);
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
  GPtrArray *pkts = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  const guint req[] = { 5, 10, 15, 20, 40, 45 };
  guint i, from = 0;
  GstEvent *e;

  for (i = 0; i < G_N_ELEMENTS (req); i++) {
    pay_range (h, f, from, req[i], pkts);
    from = req[i];
    while ((e = gst_harness_try_pull_upstream_event (h)))
      gst_event_unref (e);
    fail_unless (gst_harness_push_upstream_event (h,
            gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE,
                TRUE, i + 1)));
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
        33 * GST_MSECOND + gst_util_uint64_scale_ceil ((runs[i] - 1) *
            GST_SECOND, 1, TEST_FPS));
    gst_harness_teardown (h);
    g_free (props);
  }
  gst_caps_unref (coded);
  wftest_free_frames (f, 2);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Issue 8 (8): frames lost at the end of a stream (the jitterbuffer
 * reported their packets lost) are concealed: 20 frames out of 16 in
 * through rtpwfdepay ! wfdec, and frames-lost says 4 (it said 0: only
 * fragmented frames missing pieces were counted). */
GST_START_TEST (test_lost_at_end)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *coded, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, 20, motion_all, FALSE, &coded,
      "wfenc key-int-max=10");
  GPtrArray *pkts = pay_all (coded, f, 20, NULL, &rtp_caps);
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  guint i, n = 0;
  GstBuffer *b;

  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (16))
      continue;
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
        GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h,
          packet_lost_event (wftest_pts (16), wftest_pts (20) -
              wftest_pts (16))));
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h))) {
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (n));
    n++;
    gst_buffer_unref (b);
  }
  fail_unless_equals_int (n, 20);
  {
    GstElement *d = gst_bin_get_by_name (GST_BIN (h->element), "rtpwfdepay0");
    GstStructure *st = NULL;
    guint64 lost = 0;

    g_object_get (d, "wf-stats", &st, NULL);
    fail_unless (gst_structure_get_uint64 (st, "frames-lost", &lost));
    fail_unless_equals_uint64 (lost, 4);
    gst_structure_free (st);
    gst_object_unref (d);
  }
  gst_harness_teardown (h);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  gst_caps_unref (coded);
  wftest_free_frames (f, 20);
  wf_scene_free (scene);
}

GST_END_TEST;

static Suite *
rtpwf_suite (void)
{
  Suite *s = suite_create ("rtpwf");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_roundtrip_small);
  tcase_add_test (tc, test_roundtrip_tiny_mtu);
  tcase_add_test (tc, test_caps_and_sdp_config);
  tcase_add_test (tc, test_empty_runs);
  tcase_add_test (tc, test_config_schedule);
  tcase_add_test (tc, test_config_on_key_request);
  tcase_add_test (tc, test_fragment_loss);
  tcase_add_test (tc, test_packet_lost_event);
  tcase_add_test (tc, test_clamped_pts);
  tcase_add_test (tc, test_duplicates_and_reordering);
  tcase_add_test (tc, test_join_mid_stream);
  tcase_add_test (tc, test_garbage);
  tcase_add_test (tc, test_reference_timestamp_meta);
  tcase_add_test (tc, test_pipeline);
  tcase_add_test (tc, test_slices_synth);
  tcase_add_test (tc, test_slices_horse);
  tcase_add_test (tc, test_slices_too_large);
  tcase_add_test (tc, test_profile_predictive);
  tcase_add_test (tc, test_jittered_pts);
  tcase_add_test (tc, test_restart_timestamps);
  tcase_add_test (tc, test_first_frame_early);
  tcase_add_test (tc, test_forged_packet);
  tcase_add_test (tc, test_config_request_rate);
  tcase_add_test (tc, test_forged_config_and_run);
  tcase_add_test (tc, test_pay_latency);
  tcase_add_test (tc, test_lost_at_end);
  return s;
}

GST_CHECK_MAIN (rtpwf);
