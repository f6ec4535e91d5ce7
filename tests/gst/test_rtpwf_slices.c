/* Sliced frames over RTP: wfenc (sliced to the MTU) ! rtpwfpay !
 * rtpwfdepay ! wfdec with packets lost (each slice concealed alone), slices
 * larger than a packet, and the predictive profile's config and output. */
#include "rtpwftest.h"

/* Frame index of every packet (config packets: -1), from the timestamps. */
static gint *
packet_frames (GPtrArray *pkts)
{
  gint *idx = g_new (gint, pkts->len);
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = g_ptr_array_index (pkts, i);
    PktInfo pi = pkt_info (p);

    idx[i] = pi.h.type == WF_RTP_CONFIG
        ? -1
        : (gint) gst_util_uint64_scale_round (GST_BUFFER_PTS (p), TEST_FPS,
            GST_SECOND);
  }
  return idx;
}

/* What came out of rtpwfdepay ! wfdec for a set of dropped packets. */
typedef struct
{
  float *frames;    /* n * nf decoded */
  GPtrArray *coded; /* the depayloader's output buffers */
  guint gaps;
  guint64 partial, slices_lost, frames_lost, bad, concealed, decoded;
} Received;

static void
received_clear (Received *r)
{
  g_free (r->frames);
  g_ptr_array_unref (r->coded);
}

/* Keeps what the depayloader pushes: buffers (for their flags), GAPs. */
static GstPadProbeReturn
depay_probe (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Received *r = data;

  if (info->type & GST_PAD_PROBE_TYPE_BUFFER)
    g_ptr_array_add (r->coded,
        gst_buffer_ref (GST_PAD_PROBE_INFO_BUFFER (info)));
  else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) == GST_EVENT_GAP)
    r->gaps++;
  return GST_PAD_PROBE_OK;
}

/* Pushes pkts (minus those with drop[i]) through rtpwfdepay ! wfdec; for
 * each dropped packet a GstRTPPacketLost event as rtpjitterbuffer sends. */
static void
receive (const Seq *q, GPtrArray *pkts, GstCaps *rtp_caps, const gboolean *drop,
    Received *r)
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
  gst_pad_add_probe (depay_src,
      GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM,
      depay_probe, r, NULL);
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
frame_psnr (const Seq *q, const float *dec, guint at)
{
  WfMetrics *m = wf_metrics_new (q->scene, q->n);
  WfMetricsFrame mf;
  guint k;

  memset (&mf, 0, sizeof (mf));
  for (k = 0; k <= at; k++)
    fail_unless_equals_int (wf_metrics_add (m, q->frames + k * q->nf,
                                dec + k * q->nf, &mf),
        WF_OK);
  wf_metrics_free (m);
  fail_unless (mf.has_psnr);
  return mf.psnr_db;
}

static double
mean_psnr (const Seq *q, const float *dec)
{
  WfMetrics *m = wf_metrics_new (q->scene, q->n);
  WfMetricsSummary sum;
  guint k;

  for (k = 0; k < q->n; k++)
    fail_unless_equals_int (wf_metrics_add (m, q->frames + k * q->nf,
                                dec + k * q->nf, NULL),
        WF_OK);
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
sliced_loss (Seq *q)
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
           "(frame %u: %u), %" G_GUINT64_FORMAT
           " coded bytes, %" G_GUINT64_FORMAT
           " RTP bytes (headers included, configs excluded): overhead %.1f "
           "%%\n",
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
                                  GST_BUFFER_FLAG_DISCONT),
          k == 0 || k == at);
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
    const float *got = one.frames + at * q->nf,
                *want = full.frames + at * q->nf;
    const float *prev = full.frames + (at - 1) * q->nf;
    gsize j, differ = 0;

    for (j = 0; j < q->nf; j++) {
      if (j >= lo && j < hi) {
        /* concealed: wfdec's default repeats the previous frame */
        fail_unless (got[j] == prev[j],
            "sample %" G_GSIZE_FORMAT " not concealed", j);
        differ += got[j] != want[j];
      } else {
        fail_unless (got[j] == want[j],
            "sample %" G_GSIZE_FORMAT " of an arrived slice differs", j);
      }
    }
    fail_unless (differ > 0);
    /* frames before the loss are untouched */
    fail_unless (
        memcmp (one.frames, full.frames, at * q->nf * sizeof (float)) == 0);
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
  fail_unless_equals_uint64 (GST_BUFFER_PTS (
                                 g_ptr_array_index (whole.coded, at)),
      wftest_pts (at + 1));
  fail_unless (memcmp (whole.frames + at * q->nf,
                   full.frames + (at - 1) * q->nf, q->nf * sizeof (float))
      == 0);

  psnr_one = frame_psnr (q, one.frames, at);
  psnr_whole = frame_psnr (q, whole.frames, at);
  g_print ("%s frame %u: lossless %.2f dB, one of %u packets lost %.2f dB, "
           "whole frame lost %.2f dB\n",
      q->name, at, frame_psnr (q, full.frames, at), count[at], psnr_one,
      psnr_whole);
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
             "(lossless %.2f dB)\n",
        q->name, mean_psnr (q, one.frames), mean_psnr (q, full.frames));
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
  out = wftest_pull_all (h);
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
  fail_unless_equals_string (
      gst_structure_get_string (gst_caps_get_structure (coded, 0), "profile"),
      "predictive");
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
    GstCaps *bare = gst_caps_from_string (
        "application/x-rtp, "
        "media=application, clock-rate=90000, encoding-name=X-WIREFRAME");

    h = depay_harness (bare);
    gst_caps_unref (bare);
  }
  for (i = 0; i < pkts->len; i++)
    push_pkt (h, g_ptr_array_index (pkts, i));
  out = wftest_pull_all (h);
  fail_unless_equals_int (out->len, q.n);
  for (i = 0; i < q.n; i++)
    assert_same_frame (g_ptr_array_index (out, i), f[i], i);
  out_caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless_equals_string (
      gst_structure_get_string (gst_caps_get_structure (out_caps, 0),
          "profile"),
      "predictive");
  fail_unless (receiver_caps_equal (out_caps, coded));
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

TCase *
rtpwf_slices_tcase (void)
{
  TCase *tc = tcase_create ("slices");

  tcase_add_test (tc, test_slices_synth);
  tcase_add_test (tc, test_slices_horse);
  tcase_add_test (tc, test_slices_too_large);
  tcase_add_test (tc, test_profile_predictive);
  return tc;
}
