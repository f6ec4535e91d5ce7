/* rtpwfdepay (and wfdec behind it) under loss and hostile input: fragment
 * loss, GstRTPPacketLost, duplicates and reordering, joining mid-stream,
 * truncated and random packets, forged packets and configs, frames lost at
 * the end of a stream. */
#include "rtpwftest.h"

/* Events of type `type` the depay pushed downstream. */
static GPtrArray *
events_of (GstHarness *h, GstEventType type)
{
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_event_unref);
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
find_pts (GPtrArray *out, GstClockTime pts)
{
  guint i;

  for (i = 0; i < out->len; i++)
    if (GST_BUFFER_PTS (g_ptr_array_index (out, i)) == pts)
      return (gint) i;
  return -1;
}

GST_START_TEST (test_fragment_loss)
{
  Stream *ps = stream_new (12, 12, motion_all, 0, "mtu=200");
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out, *gaps;
  guint i, dropped = 0, count = 0;
  GstClockTime ts, dur;
  gint at;

  for (i = 0; i < ps->pkts->len; i++) {
    PktInfo pi = pkt_info (g_ptr_array_index (ps->pkts, i));

    /* lose the second fragment of frame 5 */
    if (pi.h.type == WF_RTP_FRAGMENT && pi.h.number == 5 && pi.h.index == 1) {
      dropped++;
      count = pi.h.count;
      continue;
    }
    push_pkt (h, g_ptr_array_index (ps->pkts, i));
  }
  fail_unless_equals_int (dropped, 1);
  fail_unless (count >= 2);
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 11);
  fail_unless_equals_int (find_pts (out, wftest_pts (5)), -1);
  at = find_pts (out, wftest_pts (6));
  fail_unless (at == 5);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    guint k = i < 5 ? i : i + 1;

    assert_same_frame (b, ps->f[k], k);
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
  stream_free (ps);
}

GST_END_TEST;

GST_START_TEST (test_packet_lost_event)
{
  Stream *ps = stream_new (4, 20, motion_all, 10, "config-interval=-1");
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out, *gaps;
  GstClockTime ts, dur;
  gboolean cfg_dropped = FALSE;
  guint i;

  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);
    PktInfo pi = pkt_info (p);
    guint k = (guint) gst_util_uint64_scale_round (GST_BUFFER_PTS (p), TEST_FPS,
        GST_SECOND);

    if (k == 7 && pi.h.type == WF_RTP_FRAME) {
      /* a whole frame lost: the jitterbuffer says so */
      fail_unless (gst_harness_push_event (h,
          packet_lost_event (wftest_pts (7), wftest_pts (1))));
      continue;
    }
    if (k == 10 && pi.h.type == WF_RTP_CONFIG && !cfg_dropped) {
      /* a config packet lost: its I-frame still arrives, no GAP for it */
      cfg_dropped = TRUE;
      fail_unless (
          gst_harness_push_event (h, packet_lost_event (wftest_pts (10), 0)));
      continue;
    }
    push_pkt (h, p);
  }
  fail_unless (cfg_dropped);
  out = wftest_pull_all (h);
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
  stream_free (ps);
}

GST_END_TEST;

GST_START_TEST (test_duplicates_and_reordering)
{
  Stream *ps = stream_new (12, 12, motion_all, 0, "mtu=200");
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out;
  guint i;

  /* every packet twice, and the fragments of each frame in reverse order */
  for (i = 0; i < ps->pkts->len;) {
    PktInfo pi = pkt_info (g_ptr_array_index (ps->pkts, i));
    guint n = pi.h.type == WF_RTP_FRAGMENT ? pi.h.count : 1, j;

    for (j = 0; j < n; j++) {
      GstBuffer *p = g_ptr_array_index (ps->pkts, i + n - 1 - j);

      push_pkt (h, p);
      push_pkt (h, p);
    }
    i += n;
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 12);
  for (i = 0; i < 12; i++)
    assert_same_frame (g_ptr_array_index (out, i), ps->f[i], i);
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "frames-lost"), 0);
  fail_unless (stat_of (h, "rtpwfdepay", "duplicates") >= ps->pkts->len / 2);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  stream_free (ps);

  /* whole frames out of order: the late one is dropped, output stays in
   * order */
  ps = stream_new (4, 10, motion_all, 0, NULL);
  h = depay_harness (ps->rtp_caps);
  fail_unless_equals_int (ps->pkts->len, 11); /* config + 10 frames */
  for (i = 0; i < ps->pkts->len; i++)
    push_pkt (h, g_ptr_array_index (ps->pkts, i == 5 ? 6 : i == 6 ? 5 : i));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 9);
  for (i = 1; i < out->len; i++)
    fail_unless (GST_BUFFER_PTS (g_ptr_array_index (out, i))
        > GST_BUFFER_PTS (g_ptr_array_index (out, i - 1)));
  fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "late"), 1);
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  stream_free (ps);
}

GST_END_TEST;

GST_START_TEST (test_join_mid_stream)
{
  Stream *ps = stream_new (8, 40, motion_all, 10,
      "config-interval=-1 caps-config-max=0 mtu=400");
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out;
  GstEvent *e;
  guint i, requests = 0, waiting = 0;

  g_object_set (h->element, "keyframe-request-interval", (guint64) 0, NULL);
  fail_unless (
      gst_structure_get_string (gst_caps_get_structure (ps->rtp_caps, 0),
          "config")
      == NULL);
  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (13))
      push_pkt (h, p);
  }
  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (13)
        && GST_BUFFER_PTS (p) < wftest_pts (20)
        && pkt_info (p).h.type != WF_RTP_CONFIG)
      waiting++;
  }
  fail_unless (waiting >= 7);
  out = wftest_pull_all (h);
  /* nothing before the config and the I-frame at 20 */
  fail_unless_equals_int (out->len, 20);
  for (i = 0; i < out->len; i++)
    assert_same_frame (g_ptr_array_index (out, i), ps->f[20 + i], 20 + i);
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
  stream_free (ps);
}

GST_END_TEST;

/* A copy of RTP packet p with its payload replaced by data. */
static GstBuffer *
with_payload (GstBuffer *p, const guint8 *data, guint size)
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
  Stream *ps = stream_new (8, 20, motion_all, 5, "mtu=300 config-interval=-1");
  guint64 rng = 20240501;
  GstHarness *joined = depay_harness (ps->rtp_caps);
  GstCaps *bare = gst_caps_from_string (
      "application/x-rtp, "
      "media=application, clock-rate=90000, encoding-name=X-WIREFRAME");
  GstHarness *fresh = depay_harness (bare);
  GstHarness *hs[2] = { joined, fresh };
  guint8 buf[1500];
  guint i, k, pushed = 0;

  /* the first harness has the stream (model and state) before the garbage */
  for (i = 0; i < ps->pkts->len; i++)
    push_pkt (joined, g_ptr_array_index (ps->pkts, i));
  g_ptr_array_unref (wftest_pull_all (joined));

  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);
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
          m[0] = (guint8) (0x40 | (wfrng_range (&rng, 0, 8) << 3) | (m[0] & 4));
        gst_harness_push (h, with_payload (p, m, len));
        pushed += 2;
      }
      g_ptr_array_unref (wftest_pull_all (h));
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
    g_ptr_array_unref (wftest_pull_all (hs[k]));
    gst_harness_teardown (hs[k]);
  }
  gst_caps_unref (bare);
  stream_free (ps);
}

GST_END_TEST;

/* Issue 8 (1): one forged 22-byte packet (a frame of another model) and one
 * frame with a flipped checksum bit: rtpwfdepay ! wfdec goes on, every
 * frame decoded, the two counted as foreign. Before, wfdec posted an error
 * and the flow stopped. */
GST_START_TEST (test_forged_packet)
{
  Stream *ps = stream_new (4, 20, motion_all, 10, NULL);
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  guint i, n;

  gst_harness_set_src_caps (h, gst_caps_ref (ps->rtp_caps));
  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);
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
  n = wftest_drain (h);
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
  stream_free (ps);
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
  GstBuffer *forged = NULL;
  GstHarness *h;
  guint i, n, refused = 0, runs_of_4 = 0;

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
  n = wftest_drain (h);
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
  n = wftest_drain (h);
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

/* Issue 8 (8): frames lost at the end of a stream (the jitterbuffer
 * reported their packets lost) are concealed: 20 frames out of 16 in
 * through rtpwfdepay ! wfdec, and frames-lost says 4 (it said 0: only
 * fragmented frames missing pieces were counted). */
GST_START_TEST (test_lost_at_end)
{
  Stream *ps = stream_new (4, 20, motion_all, 10, NULL);
  GstHarness *h = gst_harness_new_parse ("rtpwfdepay ! wfdec");
  guint i, n = 0;
  GstBuffer *b;

  gst_harness_set_src_caps (h, gst_caps_ref (ps->rtp_caps));
  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);

    if (GST_BUFFER_PTS (p) >= wftest_pts (16))
      continue;
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
        GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h,
      packet_lost_event (wftest_pts (16), wftest_pts (20) - wftest_pts (16))));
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
  stream_free (ps);
}

GST_END_TEST;

TCase *
rtpwf_loss_tcase (void)
{
  TCase *tc = tcase_create ("loss");

  tcase_add_test (tc, test_fragment_loss);
  tcase_add_test (tc, test_packet_lost_event);
  tcase_add_test (tc, test_duplicates_and_reordering);
  tcase_add_test (tc, test_join_mid_stream);
  tcase_add_test (tc, test_garbage);
  tcase_add_test (tc, test_forged_packet);
  tcase_add_test (tc, test_forged_config_and_run);
  tcase_add_test (tc, test_lost_at_end);
  return tc;
}
