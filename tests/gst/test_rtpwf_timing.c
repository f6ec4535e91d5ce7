/* rtpwfdepay's timestamps: reference timestamp meta, PTS clamped by a
 * jitterbuffer, jittered and shuffled packets (lip sync), sender restarts,
 * a first frame early in RTP time. */
#include "rtpwftest.h"

GST_START_TEST (test_reference_timestamp_meta)
{
  Stream *ps = stream_new (12, 35, motion_pause, 0, "mtu=200 max-empty-run=4");
  GstHarness *h = depay_harness (ps->rtp_caps);
  GstCaps *ntp = gst_caps_from_string ("timestamp/x-ntp");
  const GstClockTime base = 3900000000ull * GST_SECOND;
  GPtrArray *out;
  guint i;

  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = gst_buffer_copy (g_ptr_array_index (ps->pkts, i));

    /* as rtpbin does: the sender's NTP time of the packet's RTP time */
    gst_buffer_add_reference_timestamp_meta (p, ntp, base + GST_BUFFER_PTS (p),
        GST_CLOCK_TIME_NONE);
    fail_unless_equals_int (gst_harness_push (h, p), GST_FLOW_OK);
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 35);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    GstReferenceTimestampMeta *m = gst_buffer_get_reference_timestamp_meta (b,
        ntp);
    guint count = 0;
    gpointer state = NULL;
    GstMeta *meta;

    fail_unless (m != NULL, "frame %u has no reference timestamp", i);
    fail_unless (ABS ((gint64) m->timestamp - (gint64) (base + wftest_pts (i)))
            <= 1,
        "frame %u: %" GST_TIME_FORMAT, i, GST_TIME_ARGS (m->timestamp - base));
    while ((meta = gst_buffer_iterate_meta_filtered (b, &state,
                GST_REFERENCE_TIMESTAMP_META_API_TYPE)))
      count++;
    fail_unless_equals_int (count, 1);
  }
  g_ptr_array_unref (out);
  gst_caps_unref (ntp);
  gst_harness_teardown (h);
  stream_free (ps);
}

GST_END_TEST;

/* rtpjitterbuffer clamps the PTS of a packet that would go backwards to
 * the previous one: the frame keeps the PTS it was given (the depayloader
 * passes the jitterbuffer's timing on), and no later frame moves. */
GST_START_TEST (test_clamped_pts)
{
  Stream *ps = stream_new (4, 10, motion_all, 0, NULL);
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out;
  guint i;

  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = gst_buffer_copy (g_ptr_array_index (ps->pkts, i));

    /* packet 7 is frame 6 (after the config): stamped like frame 5 */
    if (i == 7)
      GST_BUFFER_PTS (p) = wftest_pts (5);
    fail_unless_equals_int (gst_harness_push (h, p), GST_FLOW_OK);
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 10);
  for (i = 0; i < 10; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);

    if (i == 6) {
      fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (5));
      GST_BUFFER_PTS (b) = wftest_pts (6);
    }
    assert_same_frame (b, ps->f[i], i);
  }
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  stream_free (ps);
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
jittered_pts (const gchar *name, guint vertices, const gchar *enc_props,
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

      while (
          end < pkts->len && pkt_info (g_ptr_array_index (pkts, end)).ts == ts)
        end++;
      for (j = end - 1; j > start; j--) {
        guint o = start
            + (guint) wfrng_range (&rng, 0, (gint32) (j - start + 1));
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
    GST_BUFFER_PTS (p) = (GstClockTime) ((gint64) wftest_pts (k)
        + 100 * GST_MSECOND + (gint64) k * 500 * GST_USECOND + j);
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
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, q.n);
  for (i = 0; i < out->len; i++) {
    GstBuffer *b = g_ptr_array_index (out, i);
    gdouble d = ((gdouble) GST_BUFFER_PTS (b) - (gdouble) first_pts[i])
        / GST_MSECOND;

    worst = MAX (worst, ABS (d));
    fail_unless (ABS (d) <= 1.0,
        "%s%s: frame %u at %+.3f ms from its "
        "first packet",
        name, shuffle ? " (shuffled)" : "", i, d);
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

/* Issue 8 (3): a sender restart whose RTP timestamps start lower (or
 * higher) than the old stream's is followed from its first I-frame; before
 * the receiver object, every frame of the new stream was "late". */
GST_START_TEST (test_restart_timestamps)
{
  Stream *ps = stream_new (4, 30, motion_all, 10, "config-interval=-1");
  const gint64 jumps[] = { -10 * 90000, +20 * 90000 };
  guint w, i;

  for (w = 0; w < G_N_ELEMENTS (jumps); w++) {
    GstHarness *h = depay_harness (ps->rtp_caps);
    GPtrArray *out;

    for (i = 0; i < ps->pkts->len; i++)
      push_pkt (h, g_ptr_array_index (ps->pkts, i));
    /* the restarted sender: the same packets, timestamps moved, PTS later */
    for (i = 0; i < ps->pkts->len; i++) {
      GstBuffer *p = g_ptr_array_index (ps->pkts, i);

      fail_unless_equals_int (gst_harness_push (h,
                                  retime (p, jumps[w],
                                      GST_BUFFER_PTS (p) + wftest_pts (30))),
          GST_FLOW_OK);
    }
    out = wftest_pull_all (h);
    fail_unless_equals_int (out->len, 60);
    fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 30),
        GST_BUFFER_FLAG_RESYNC));
    fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "restarts"), 1);
    fail_unless_equals_uint64 (stat_of (h, "rtpwfdepay", "late"), 0);
    g_ptr_array_unref (out);
    gst_harness_teardown (h);
  }
  stream_free (ps);
}

GST_END_TEST;

/* Issue 8 (5): a first frame one frame early in RTP time does not move the
 * later frames: each keeps its packet's PTS. */
GST_START_TEST (test_first_frame_early)
{
  Stream *ps = stream_new (4, 20, motion_all, 0, NULL);
  GstHarness *h = depay_harness (ps->rtp_caps);
  GPtrArray *out;
  guint i;

  for (i = 0; i < ps->pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (ps->pkts, i);

    if (GST_BUFFER_PTS (p) == wftest_pts (0)) {
      fail_unless_equals_int (gst_harness_push (h,
                                  retime (p, -3000, GST_BUFFER_PTS (p))),
          GST_FLOW_OK);
    } else {
      push_pkt (h, p);
    }
  }
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, 20);
  for (i = 0; i < out->len; i++)
    fail_unless_equals_uint64 (GST_BUFFER_PTS (g_ptr_array_index (out, i)),
        wftest_pts (i));
  g_ptr_array_unref (out);
  gst_harness_teardown (h);
  stream_free (ps);
}

GST_END_TEST;

TCase *
rtpwf_timing_tcase (void)
{
  TCase *tc = tcase_create ("timing");

  tcase_add_test (tc, test_reference_timestamp_meta);
  tcase_add_test (tc, test_clamped_pts);
  tcase_add_test (tc, test_jittered_pts);
  tcase_add_test (tc, test_restart_timestamps);
  tcase_add_test (tc, test_first_frame_early);
  return tc;
}
