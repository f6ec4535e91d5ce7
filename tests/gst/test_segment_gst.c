/* wfenc profile=segment through rtpwfpay ! rtpwfdepay ! wfdec: every frame
 * out with its source frame's PTS and within max-error, the partial last
 * segment flushed at EOS, the latency a segment's duration, a
 * force-key-unit request making the next segment a key unit, a receiver
 * joining mid-stream starting at the next key unit, a lost basis concealed
 * and counted until the next key unit, a lost frame concealed as
 * concealment= says (repeat, extrapolate). Harnesses only: nothing depends
 * on the clock. */
#include "wfgsttest.h"
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>
#include <gst/app/gstappsink.h>
#include <unistd.h>

#define SIDE 8
#define MAX_ERROR 0.002
#define SEG 8

/* Largest |decoded - original| of output buffer `b` against wave frame k. */
static double
frame_error (const WfScene *scene, GstBuffer *b, guint k)
{
  gsize n3 = (gsize) scene->num_vertices * 3, i;
  float *want = g_new (float, n3);
  GstMapInfo map;
  double e = 0;

  wftest_grid_frame (scene, k, want);
  fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
  fail_unless_equals_int (map.size, n3 * sizeof (float));
  for (i = 0; i < n3; i++)
    e = MAX (e, fabs ((double) ((float *) map.data)[i] - want[i]));
  gst_buffer_unmap (b, &map);
  g_free (want);
  return e;
}

/* Pushes frames [0, n) of the grid wave into h, then EOS when `eos`. */
static void
push_frames (GstHarness *h, const WfScene *scene, guint n, gboolean eos)
{
  guint k;

  for (k = 0; k < n; k++)
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_frame_buffer (scene, k)),
        GST_FLOW_OK);
  if (eos)
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
}

/* Frames [from, from + out->len) with their own PTS, within the bound. */
static void
check_frames (const WfScene *scene, GPtrArray *out, guint from)
{
  guint i;

  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    double e = frame_error (scene, b, from + i);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (from + i));
    fail_unless (e <= MAX_ERROR * 1.001 + 1e-6, "frame %u: error %g", from + i,
        e);
  }
}

GST_START_TEST (test_rtp_end_to_end)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  /* 30 frames: three segments of 8 and a last one of 6 at EOS; a small
   * MTU fragments the bases */
  GstHarness *h = gst_harness_new_parse (
      "wfenc profile=segment "
      "max-error=0.002 segment-frames=8 ! rtpwfpay mtu=400 ! rtpwfdepay ! "
      "wfdec");
  GPtrArray *out;
  GstElement *dec;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (h, scene, 7, FALSE);
  /* a segment is held until its last frame */
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  push_frames (h, scene, 0, FALSE);
  fail_unless_equals_int (gst_harness_push (h, wftest_frame_buffer (scene, 7)),
      GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), SEG);
  out = wftest_pull_all (h);
  check_frames (scene, out, 0);
  g_ptr_array_unref (out);
  {
    guint k;

    for (k = 8; k < 30; k++)
      fail_unless_equals_int (gst_harness_push (h,
                                  wftest_frame_buffer (scene, k)),
          GST_FLOW_OK);
  }
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 16);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 22);
  check_frames (scene, out, 8);
  g_ptr_array_unref (out);
  dec = gst_harness_find_element (h, "wfdec");
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "decoded"), 30);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "concealed"),
      0);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "i-frames"), 1);
  gst_object_unref (dec);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Without RTP, and a stream shorter than one segment. */
GST_START_TEST (test_short_stream)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=segment "
                                         "max-error=0.002 ! wfdec");
  GPtrArray *out;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (h, scene, 13, TRUE);
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 13);
  check_frames (scene, out, 0);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

static GstClockTime
enc_latency (const gchar *desc, GstClockTime upstream)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstHarness *h = gst_harness_new_parse (desc);
  GstQuery *q = gst_query_new_latency ();
  GstClockTime min, max;
  gboolean live;

  gst_harness_set_upstream_latency (h, upstream);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (h, scene, 1, FALSE);
  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  gst_query_unref (q);
  gst_harness_teardown (h);
  wf_scene_free (scene);
  return min;
}

GST_START_TEST (test_latency)
{
  const GstClockTime up = 10 * GST_MSECOND;

  /* a segment's duration on top of upstream's; the frame profiles add none */
  fail_unless_equals_uint64 (enc_latency ("wfenc profile=segment "
                                          "segment-frames=8",
                                 up),
      up + gst_util_uint64_scale_ceil (8, GST_SECOND, TEST_FPS));
  fail_unless_equals_uint64 (enc_latency ("wfenc profile=segment", up),
      up + GST_SECOND);
  fail_unless_equals_uint64 (enc_latency ("wfenc profile=lowdelay", up), up);
}

GST_END_TEST;

/* A force-key-unit request while a segment is held makes that segment a
 * key unit, announced downstream right before it. */
GST_START_TEST (test_force_key)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstHarness *h = gst_harness_new_parse ("wfenc profile=segment "
                                         "max-error=0.002 segment-frames=8");
  GPtrArray *out;
  GstEvent *e;
  guint k, fku = 0;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  for (k = 0; k < 24; k++) {
    if (k == 10)
      fail_unless (gst_harness_push_upstream_event (h,
          gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE,
              TRUE, 1)));
    fail_unless_equals_int (gst_harness_push (h,
                                wftest_frame_buffer (scene, k)),
        GST_FLOW_OK);
    if (k == 15) {
      /* the event came out before segment 8..15's first unit */
      while ((e = gst_harness_try_pull_event (h))) {
        if (gst_video_event_is_force_key_unit (e))
          fku++;
        gst_event_unref (e);
      }
      fail_unless_equals_int (fku, 1);
    }
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 24);
  for (k = 0; k < 24; k++) {
    GstBuffer *b = g_ptr_array_index (out, k);
    gboolean key = !GST_BUFFER_FLAG_IS_SET (b, GST_BUFFER_FLAG_DELTA_UNIT);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (k));
    /* the first segment, and the one held when the request came (the
     * default key every 10 segments is not due at 16) */
    fail_unless (key == (k == 0 || k == 8), "frame %u key %d", k, key);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* The RTP packets of n frames coded in segments of 8 with a key basis every
 * 3 segments (frames 0, 24), and the RTP caps. */
static GPtrArray *
segment_packets (const WfScene *scene, guint n, GstCaps **caps)
{
  GstHarness *h = gst_harness_new_parse (
      "wfenc profile=segment "
      "max-error=0.002 segment-frames=8 key-int-max=24 ! rtpwfpay mtu=400");
  GPtrArray *pkts;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (h, scene, n, TRUE);
  pkts = wftest_pull_all (h);
  *caps = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  return pkts;
}

/* The frame a packet belongs to, from its RTP timestamp. */
static guint
pkt_frame (GstBuffer *p, guint32 ts0)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  guint32 ts;

  fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp));
  ts = gst_rtp_buffer_get_timestamp (&rtp);
  gst_rtp_buffer_unmap (&rtp);
  return (ts - ts0 + 1500) / 3000;
}

static guint32
pkt_ts (GstBuffer *p)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  guint32 ts;

  fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp));
  ts = gst_rtp_buffer_get_timestamp (&rtp);
  gst_rtp_buffer_unmap (&rtp);
  return ts;
}

/* A receiver that gets the stream from frame 3 on starts at the key unit
 * of frame 24 and asks for a key unit meanwhile. */
GST_START_TEST (test_late_join)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstCaps *caps;
  GPtrArray *pkts = segment_packets (scene, 40, &caps), *out;
  guint32 ts0 = pkt_ts (g_ptr_array_index (pkts, 0));
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  guint i;

  gst_harness_set_src_caps (h, caps);
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (pkt_frame (p, ts0) >= 3)
      fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
          GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 16);
  check_frames (scene, out, 24);
  fail_unless (wftest_key_requests (h) > 0);
  g_ptr_array_unref (out);
  g_ptr_array_unref (pkts);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* The packets of frame 8 (its segment's delta basis) lost: frame 8 is
 * concealed as lost, frames 9..23 as undecodable (their basis is unknown,
 * and the delta basis of frame 16 updates it), every slot keeps its PTS,
 * a key unit is asked for, and from the key unit at frame 24 the frames
 * are within the bound again. */
GST_START_TEST (test_lost_basis)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstCaps *caps;
  GPtrArray *pkts = segment_packets (scene, 40, &caps), *out, *tail;
  guint32 ts0 = pkt_ts (g_ptr_array_index (pkts, 0));
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  GstElement *dec;
  guint i, dropped = 0;

  gst_harness_set_src_caps (h, caps);
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (pkt_frame (p, ts0) == 8) {
      dropped++;
      continue;
    }
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
        GST_FLOW_OK);
  }
  fail_unless (dropped >= 1);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 40);
  for (i = 0; i < out->len; i++)
    fail_unless_equals_uint64 (GST_BUFFER_PTS (g_ptr_array_index (out, i)),
        wftest_pts (i));
  tail = g_ptr_array_new ();
  for (i = 24; i < 40; i++)
    g_ptr_array_add (tail, g_ptr_array_index (out, i));
  check_frames (scene, tail, 24);
  g_ptr_array_unref (tail);
  tail = g_ptr_array_new ();
  for (i = 0; i < 8; i++)
    g_ptr_array_add (tail, g_ptr_array_index (out, i));
  check_frames (scene, tail, 0);
  g_ptr_array_unref (tail);
  dec = gst_harness_find_element (h, "wfdec");
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "decoded"), 24);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "concealed"),
      16);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "lost"), 1);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "undecodable"),
      15);
  gst_object_unref (dec);
  fail_unless (wftest_key_requests (h) > 0);
  g_ptr_array_unref (out);
  g_ptr_array_unref (pkts);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* The packets of frame 5 (inside a segment) lost: wfdec's concealment
 * applies to a segment stream too. repeat outputs frame 4 again;
 * extrapolate continues the motion of frames 3 to 4 (c + (c - p), c where
 * that is not finite, the frame decoder's rule), and the grid wave moves,
 * so the two differ. The other frames decode. */
static GPtrArray *
conceal_run (GPtrArray *pkts, GstCaps *caps, const gchar *mode)
{
  guint32 ts0 = pkt_ts (g_ptr_array_index (pkts, 0));
  gchar *line = g_strdup_printf ("rtpwfdepay ! wfdec concealment=%s", mode);
  GstHarness *h = gst_harness_new_parse (line);
  GstElement *dec;
  GPtrArray *out;
  guint i;

  gst_harness_set_src_caps (h, gst_caps_ref (caps));
  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);

    if (pkt_frame (p, ts0) != 5)
      fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
          GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 16);
  dec = gst_harness_find_element (h, "wfdec");
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "decoded"), 15);
  fail_unless_equals_uint64 (wftest_element_stat (dec, "stats", "lost"), 1);
  gst_object_unref (dec);
  gst_harness_teardown (h);
  g_free (line);
  return out;
}

GST_START_TEST (test_conceal_modes)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstCaps *caps;
  GPtrArray *pkts = segment_packets (scene, 16, &caps);
  GPtrArray *rep = conceal_run (pkts, caps, "repeat");
  GPtrArray *ext = conceal_run (pkts, caps, "extrapolate");
  gsize n3 = (gsize) scene->num_vertices * 3, i;
  GstMapInfo m3, m4, r5, e5;
  gboolean moved = FALSE;

  fail_unless (gst_buffer_map (g_ptr_array_index (ext, 3), &m3, GST_MAP_READ));
  fail_unless (gst_buffer_map (g_ptr_array_index (ext, 4), &m4, GST_MAP_READ));
  fail_unless (gst_buffer_map (g_ptr_array_index (rep, 5), &r5, GST_MAP_READ));
  fail_unless (gst_buffer_map (g_ptr_array_index (ext, 5), &e5, GST_MAP_READ));
  fail_unless (wftest_same_data (g_ptr_array_index (rep, 4),
      g_ptr_array_index (ext, 4)));
  fail_unless (memcmp (r5.data, m4.data, n3 * sizeof (float)) == 0);
  for (i = 0; i < n3; i++) {
    float c = ((float *) m4.data)[i], p = ((float *) m3.data)[i];
    float m = c - p, x = c + m;
    float want = fabsf (x) <= G_MAXFLOAT ? x : c;

    fail_unless (((float *) e5.data)[i] == want, "sample %" G_GSIZE_FORMAT, i);
    moved |= want != c;
  }
  fail_unless (moved);
  gst_buffer_unmap (g_ptr_array_index (ext, 3), &m3);
  gst_buffer_unmap (g_ptr_array_index (ext, 4), &m4);
  gst_buffer_unmap (g_ptr_array_index (rep, 5), &r5);
  gst_buffer_unmap (g_ptr_array_index (ext, 5), &e5);
  g_ptr_array_unref (rep);
  g_ptr_array_unref (ext);
  g_ptr_array_unref (pkts);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Truncated and bit-flipped access units straight into wfdec: counted and
 * concealed, never a crash; the stream goes on. */
GST_START_TEST (test_hostile_units)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstHarness *enc = gst_harness_new_parse ("wfenc profile=segment "
                                           "max-error=0.002 segment-frames=8");
  GstHarness *h = gst_harness_new ("wfdec");
  GPtrArray *units, *out;
  GstCaps *caps;
  guint i;

  gst_harness_set_src_caps (enc, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (enc, scene, 16, TRUE);
  units = wftest_pull_all (enc);
  fail_unless_equals_int (units->len, 16);
  caps = gst_pad_get_current_caps (enc->sinkpad);
  gst_harness_set_src_caps (h, caps);
  for (i = 0; i < units->len; i++) {
    GstBuffer *b = gst_buffer_copy_deep (g_ptr_array_index (units, i));
    GstMapInfo map;

    if (i == 2 || i == 8) {
      /* frame 2 cut short, frame 8's basis damaged */
      fail_unless (gst_buffer_map (b, &map, GST_MAP_WRITE));
      if (i == 8)
        map.data[20] ^= 0x5a;
      gst_buffer_unmap (b, &map);
      if (i == 2)
        gst_buffer_set_size (b, gst_buffer_get_size (b) - 3);
    }
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 16);
  fail_unless (wftest_harness_stat (h, "wfdec", "stats", "corrupt") >= 2);
  fail_unless_equals_uint64 (wftest_harness_stat (h, "wfdec", "stats",
                                 "concealed")
          + wftest_harness_stat (h, "wfdec", "stats", "decoded"),
      16);
  g_ptr_array_unref (out);
  g_ptr_array_unref (units);
  gst_harness_teardown (h);
  gst_harness_teardown (enc);
  wf_scene_free (scene);
}

GST_END_TEST;

/* wfcmux records a segment-mode stream as wfcodec writes it, one unit per
 * record (a basis and its frame as two records): the file reads back with
 * the core's container and segment decoder, frame for frame within the
 * bound. */
GST_START_TEST (test_wfc_file)
{
  WfScene *scene = wftest_grid_scene (SIDE, 1.0f);
  GstHarness *h = gst_harness_new_parse (
      "wfenc profile=segment "
      "max-error=0.002 segment-frames=8 ! wfcmux");
  GPtrArray *out;
  GByteArray *file = g_byte_array_new ();
  WfScene *back = NULL;
  WfSegmentDecoder *dec;
  double fps = 0;
  size_t pos = 0, n3 = (size_t) scene->num_vertices * 3;
  float *frame = g_new (float, n3), *want = g_new (float, n3);
  guint i, frames = 0, bases = 0;

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  push_frames (h, scene, 30, TRUE);
  out = wftest_pull_all (h);
  for (i = 0; i < out->len; i++) {
    GstMapInfo map;

    fail_unless (
        gst_buffer_map (g_ptr_array_index (out, i), &map, GST_MAP_READ));
    g_byte_array_append (file, map.data, map.size);
    gst_buffer_unmap (g_ptr_array_index (out, i), &map);
  }
  fail_unless_equals_int (wf_container_read_header (file->data, file->len,
                              &back, &fps, &pos),
      WF_OK);
  dec = wf_segment_decoder_new (back, NULL);
  fail_unless (dec != NULL);
  while (pos < file->len) {
    const uint8_t *rec;
    size_t rec_size = 0, used = 0;
    WfSegmentUnit unit;

    fail_unless_equals_int (wf_container_next_frame (file->data + pos,
                                file->len - pos, &rec, &rec_size, &used),
        WF_OK);
    fail_unless_equals_int (wf_segment_decoder_decode (dec, rec, rec_size,
                                frame, &unit),
        WF_OK);
    if (unit.type == WF_SEGMENT_UNIT_BASIS) {
      bases++;
    } else {
      double e = 0;
      size_t j;

      wftest_grid_frame (scene, frames, want);
      for (j = 0; j < n3; j++)
        e = MAX (e, fabs ((double) frame[j] - want[j]));
      fail_unless (e <= MAX_ERROR * 1.001 + 1e-6, "frame %u: %g", frames, e);
      frames++;
    }
    pos += used;
  }
  fail_unless_equals_int (frames, 30);
  fail_unless_equals_int (bases, 4);
  wf_segment_decoder_free (dec);

  /* wfcdemux plays it back, as a stream (push mode) ... */
  {
    GstHarness *d = gst_harness_new_parse ("wfcdemux ! wfdec");
    GPtrArray *frames_out;

    gst_harness_set_src_caps_str (d, "application/x-wfc");
    for (i = 0; i < out->len; i++)
      fail_unless_equals_int (gst_harness_push (d,
                                  gst_buffer_ref (g_ptr_array_index (out, i))),
          GST_FLOW_OK);
    fail_unless (gst_harness_push_event (d, gst_event_new_eos ()));
    frames_out = wftest_pull_all (d);
    fail_unless_equals_int (frames_out->len, 30);
    check_frames (scene, frames_out, 0);
    g_ptr_array_unref (frames_out);
    gst_harness_teardown (d);
  }
  /* ... and from a file (pull mode: indexed) */
  {
    gchar *path = NULL, *desc;
    gint fd = g_file_open_tmp ("segment-XXXXXX.wfc", &path, NULL);
    GstElement *pipe, *sink;
    GPtrArray *frames_out = g_ptr_array_new_with_free_func (
        (GDestroyNotify) gst_buffer_unref);
    GstSample *sample;

    fail_unless (fd >= 0);
    close (fd);
    fail_unless (g_file_set_contents (path, (const gchar *) file->data,
        file->len, NULL));
    desc = g_strdup_printf ("filesrc location=%s ! wfcdemux ! wfdec ! "
                            "appsink name=s sync=false",
        path);
    pipe = gst_parse_launch (desc, NULL);
    g_free (desc);
    fail_unless (pipe != NULL);
    sink = gst_bin_get_by_name (GST_BIN (pipe), "s");
    fail_unless_equals_int (gst_element_set_state (pipe, GST_STATE_PLAYING),
        GST_STATE_CHANGE_ASYNC);
    while ((sample = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
      g_ptr_array_add (frames_out,
          gst_buffer_ref (gst_sample_get_buffer (sample)));
      gst_sample_unref (sample);
    }
    fail_unless (gst_app_sink_is_eos (GST_APP_SINK (sink)));
    fail_unless_equals_int (frames_out->len, 30);
    check_frames (scene, frames_out, 0);
    gst_element_set_state (pipe, GST_STATE_NULL);
    gst_object_unref (sink);
    gst_object_unref (pipe);
    g_ptr_array_unref (frames_out);
    g_unlink (path);
    g_free (path);
  }
  wf_scene_free (back);
  g_free (frame);
  g_free (want);
  g_byte_array_unref (file);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

static Suite *
segment_gst_suite (void)
{
  Suite *s = suite_create ("segment_gst");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_rtp_end_to_end);
  tcase_add_test (tc, test_short_stream);
  tcase_add_test (tc, test_latency);
  tcase_add_test (tc, test_force_key);
  tcase_add_test (tc, test_late_join);
  tcase_add_test (tc, test_lost_basis);
  tcase_add_test (tc, test_hostile_units);
  tcase_add_test (tc, test_wfc_file);
  tcase_add_test (tc, test_conceal_modes);
  return s;
}

GST_CHECK_MAIN (segment_gst);
