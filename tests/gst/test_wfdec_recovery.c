/* wfdec against hostile input: a P-frame with a bit flipped, forged frames
 * and RTP packets of another model, caps beyond the receiver limits, gaps
 * beyond max-gap, timestamps jumping back, lost frames at both ends, and the
 * counters adding up under loss. Every test checks the recovery against a
 * clean decode of the same stream, not only that nothing crashed. */
#include "wfgsttest.h"
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>

#define N_FRAMES 40
#define KEY_INT 10

static guint64
stat_of (GstElement *dec, const gchar *field)
{
  return wftest_element_stat (dec, "stats", field);
}

/* The counters' identities (documented in wfdec's stats blurb). */
static void
check_counters (GstElement *dec, guint64 out_frames)
{
  guint64 received = stat_of (dec, "received");
  guint64 decoded = stat_of (dec, "decoded");
  guint64 undecodable = stat_of (dec, "undecodable");
  guint64 refused = stat_of (dec, "refused");
  guint64 concealed = stat_of (dec, "concealed");
  guint64 lost = stat_of (dec, "lost");

  fail_unless_equals_uint64 (received, decoded + undecodable + refused);
  fail_unless_equals_uint64 (refused,
      stat_of (dec, "late") + stat_of (dec, "foreign")
          + stat_of (dec, "beyond-limits") + stat_of (dec, "stray"));
  fail_unless_equals_uint64 (concealed, undecodable + lost);
  fail_unless_equals_uint64 (out_frames, decoded + concealed);
}

/* Output of a wfdec run: frames (floats) and their PTS. */
typedef struct
{
  GArray *data; /* float */
  GArray *pts;  /* GstClockTime */
  guint nf;     /* floats per frame */
  guint errors, warnings;
  GstElement *dec; /* ref, for the stats */
} Out;

static void
out_clear (Out *o)
{
  g_array_unref (o->data);
  g_array_unref (o->pts);
  gst_object_unref (o->dec);
}

static void
collect (GstHarness *h, Out *o)
{
  GstBuffer *b;

  while ((b = gst_harness_try_pull (h))) {
    GstMapInfo map;

    gst_buffer_map (b, &map, GST_MAP_READ);
    fail_unless_equals_int (map.size, o->nf * sizeof (float));
    g_array_append_vals (o->data, map.data, o->nf);
    gst_buffer_unmap (b, &map);
    g_array_append_val (o->pts, GST_BUFFER_PTS (b));
    gst_buffer_unref (b);
  }
}

static void
count_messages (GstBus *bus, Out *o)
{
  GstMessage *m;

  while ((m = gst_bus_pop (bus))) {
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
      o->errors++;
    else if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_WARNING)
      o->warnings++;
    gst_message_unref (m);
  }
}

/* Pushes bufs[0..n) (each must return FLOW_OK) through `desc` (ending in
 * wfdec) with src caps, then EOS; collects everything. */
static void
run_dec (const gchar *desc, GstCaps *caps, GstBuffer **bufs, guint n, guint nf,
    Out *o)
{
  GstHarness *h = gst_harness_new_parse (desc);
  GstBus *bus = wftest_attach_bus (h);
  guint k;

  memset (o, 0, sizeof (*o));
  o->data = g_array_new (FALSE, FALSE, sizeof (float));
  o->pts = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  o->nf = nf;
  o->dec = gst_harness_find_element (h, "wfdec");
  gst_harness_set_src_caps (h, gst_caps_ref (caps));
  for (k = 0; k < n; k++) {
    GstFlowReturn r = gst_harness_push (h, gst_buffer_ref (bufs[k]));

    fail_unless (r == GST_FLOW_OK, "buffer %u: %s", k, gst_flow_get_name (r));
    collect (h, o);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  collect (h, o);
  count_messages (bus, o);
  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
}

static const float *
frame_of (const Out *o, guint k)
{
  return &g_array_index (o->data, float, (gsize) k * o->nf);
}

/* The output recovered: no error, timestamps strictly increasing, and
 * from the clean run's frame `from` on the same frames with the same
 * timestamps, one to one. Before that a damaged frame may cost a short
 * hole (a damaged counter: the frames it made look late are dropped). */
static void
check_recovered (const Out *clean, const Out *o, guint from)
{
  guint k, j;
  GstClockTime t0 = g_array_index (clean->pts, GstClockTime, from);

  fail_unless_equals_int (o->errors, 0);
  for (j = 1; j < o->pts->len; j++)
    fail_unless (g_array_index (o->pts, GstClockTime, j)
            > g_array_index (o->pts, GstClockTime, j - 1),
        "timestamp %u not after "
        "the one before",
        j);
  for (j = 0; j < o->pts->len && g_array_index (o->pts, GstClockTime, j) < t0;
       j++)
    ;
  fail_unless_equals_int (o->pts->len - j, clean->pts->len - from);
  for (k = from; k < clean->pts->len; k++, j++) {
    fail_unless_equals_uint64 (g_array_index (o->pts, GstClockTime, j),
        g_array_index (clean->pts, GstClockTime, k));
    fail_unless (memcmp (frame_of (o, j), frame_of (clean, k),
                     o->nf * sizeof (float))
            == 0,
        "frame %u differs", k);
  }
}

/* A copy of the frames with bufs[at] replaced by `bad` (owned). */
static GstBuffer **
with_replaced (GstBuffer **f, guint n, guint at, GstBuffer *bad)
{
  GstBuffer **b = g_new (GstBuffer *, n);
  guint k;

  for (k = 0; k < n; k++)
    b[k] = k == at ? bad : gst_buffer_ref (f[k]);
  return b;
}

/* The original fault: one bit flipped in one P-frame made wfdec post an
 * error ("another model") and stop. Every bit of the header and a spread
 * of body bits of P-frame 13: no error, the whole timeline comes out, and
 * from the next I-frame (20) on the output equals the clean decode. */
GST_START_TEST (test_bitflip_pframe_recovers)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  guint nf = scene->num_vertices * 3, bit, bits, tried = 0, foreign = 0;
  Out clean;
  gsize size = gst_buffer_get_size (f[13]);

  run_dec ("wfdec", caps, f, N_FRAMES, nf, &clean);
  fail_unless_equals_int (clean.pts->len, N_FRAMES);
  fail_unless_equals_uint64 (stat_of (clean.dec, "decoded"), N_FRAMES);
  bits = (guint) size * 8;
  for (bit = 0; bit < bits; bit += bit < 64 ? 1 : 7) {
    GstBuffer *bad = gst_buffer_copy_deep (f[13]), **b;
    GstMapInfo map;
    Out o;

    gst_buffer_map (bad, &map, GST_MAP_WRITE);
    map.data[bit / 8] ^= (guint8) (1u << (bit % 8));
    gst_buffer_unmap (bad, &map);
    b = with_replaced (f, N_FRAMES, 13, bad);
    run_dec ("wfdec", caps, b, N_FRAMES, nf, &o);
    check_recovered (&clean, &o, 2 * KEY_INT);
    /* frames before the damage are untouched */
    fail_unless (
        memcmp (frame_of (&o, 12), frame_of (&clean, 12), nf * sizeof (float))
        == 0);
    check_counters (o.dec, o.pts->len);
    foreign += stat_of (o.dec, "foreign") > 0;
    tried++;
    out_clear (&o);
    wftest_free_frames (b, N_FRAMES);
  }
  /* the 16 bits of the model checksum make a frame of another model */
  fail_unless (foreign >= 16, "%u of %u flips foreign", foreign, tried);
  out_clear (&clean);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* A forged 22-byte frame with another model's checksum, sent before the
 * real frame 13 with its timestamp, far ahead of it, or far behind: it is
 * refused without taking a slot, so the output equals the clean decode in
 * every frame. Before: an element error and a dead receiver. */
GST_START_TEST (test_forged_foreign_frame)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  guint nf = scene->num_vertices * 3, v;
  const GstClockTime when[] = { wftest_pts (13),
    wftest_pts (13) + 60 * GST_SECOND, 0 };
  Out clean;

  run_dec ("wfdec", caps, f, N_FRAMES, nf, &clean);
  for (v = 0; v < G_N_ELEMENTS (when); v++) {
    GstBuffer **b = g_new (GstBuffer *, N_FRAMES + 1), *forged;
    GstMapInfo map;
    guint k, i = 0;
    Out o;

    forged = gst_buffer_copy_region (f[13], GST_BUFFER_COPY_ALL, 0, 22);
    forged = gst_buffer_make_writable (forged);
    gst_buffer_map (forged, &map, GST_MAP_WRITE);
    map.data[3] ^= 0x5a; /* model checksum, low byte */
    map.data[4] ^= 0xa5;
    gst_buffer_unmap (forged, &map);
    GST_BUFFER_PTS (forged) = when[v];
    for (k = 0; k < N_FRAMES; k++) {
      if (k == 13)
        b[i++] = forged;
      b[i++] = gst_buffer_ref (f[k]);
    }
    run_dec ("wfdec", caps, b, N_FRAMES + 1, nf, &o);
    check_recovered (&clean, &o, 0);
    fail_unless_equals_uint64 (stat_of (o.dec, "foreign"), 1);
    fail_unless_equals_int (o.warnings, 1);
    check_counters (o.dec, o.pts->len);
    out_clear (&o);
    wftest_free_frames (b, N_FRAMES + 1);
  }
  out_clear (&clean);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* A forged frame with the right checksum and a garbage body: at the real
 * frame's timestamp it is concealed in that slot (the real frame is then
 * late) and the stream is back at the next I-frame; 5 s ahead (within
 * max-gap: before, 150 concealed frames and every real frame late for 5 s)
 * or 60 s ahead it is refused as stray: an undecodable frame does not move
 * the timeline, and nothing is lost. */
GST_START_TEST (test_forged_corrupt_frame)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  guint nf = scene->num_vertices * 3, v;
  Out clean;

  run_dec ("wfdec", caps, f, N_FRAMES, nf, &clean);
  for (v = 0; v < 3; v++) {
    GstBuffer **b = g_new (GstBuffer *, N_FRAMES + 1), *forged;
    GstMapInfo map;
    guint k, i = 0;
    Out o;

    forged = gst_buffer_copy_deep (f[13]);
    gst_buffer_map (forged, &map, GST_MAP_WRITE);
    for (k = 6; k < map.size; k++)
      map.data[k] = (guint8) (k * 151u + 7u);
    gst_buffer_unmap (forged, &map);
    if (v > 0)
      GST_BUFFER_PTS (forged) += (v == 1 ? 60 : 5) * GST_SECOND;
    for (k = 0; k < N_FRAMES; k++) {
      if (k == 13)
        b[i++] = forged;
      b[i++] = gst_buffer_ref (f[k]);
    }
    run_dec ("wfdec", caps, b, N_FRAMES + 1, nf, &o);
    check_recovered (&clean, &o, v == 0 ? 2 * KEY_INT : 0);
    if (v > 0)
      fail_unless_equals_uint64 (stat_of (o.dec, "stray"), 1);
    check_counters (o.dec, o.pts->len);
    out_clear (&o);
    wftest_free_frames (b, N_FRAMES + 1);
  }
  out_clear (&clean);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Renumbers the packets' sequence numbers from 0 (the forged ones take a
 * number of their own, as a packet injected on the path would). */
static void
renumber (GPtrArray *pkts)
{
  guint i;

  for (i = 0; i < pkts->len; i++) {
    GstBuffer *p = gst_buffer_make_writable (g_ptr_array_index (pkts, i));
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;

    g_ptr_array_index (pkts, i) = p;
    fail_unless (gst_rtp_buffer_map (p, GST_MAP_WRITE, &rtp));
    gst_rtp_buffer_set_seq (&rtp, (guint16) (1000 + i));
    gst_rtp_buffer_unmap (&rtp);
  }
}

/* Through the real path: rtpwfpay ! (forged packet) ! rtpwfdepay ! wfdec.
 * The forged RTP packet is 22 bytes (12 RTP + 4 payload header + a 6-byte
 * frame) carrying the stream's 8-bit config tag but another 16-bit model
 * checksum, with the timestamp of a real frame. Before: the receiver
 * stopped with an error. */
GST_START_TEST (test_forged_rtp_packet)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps, *rtp_caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstHarness *pay = gst_harness_new ("rtpwfpay");
  GPtrArray *pkts = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  guint nf = scene->num_vertices * 3, k, i, forged_at = 0, pass;
  GstBuffer *b;
  Out res[2];

  gst_harness_set_src_caps (pay, gst_caps_ref (caps));
  for (k = 0; k < N_FRAMES; k++) {
    fail_unless_equals_int (gst_harness_push (pay, gst_buffer_ref (f[k])),
        GST_FLOW_OK);
    while ((b = gst_harness_try_pull (pay)))
      g_ptr_array_add (pkts, b);
  }
  fail_unless (gst_harness_push_event (pay, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (pay)))
    g_ptr_array_add (pkts, b);
  rtp_caps = gst_pad_get_current_caps (pay->sinkpad);
  gst_harness_teardown (pay);

  /* the first FRAME packet of frame 13 */
  for (i = 0; i < pkts->len && !forged_at; i++) {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    WfRtpHeader h;
    gsize hs;

    fail_unless (
        gst_rtp_buffer_map (g_ptr_array_index (pkts, i), GST_MAP_READ, &rtp));
    if (wf_rtp_header_parse (gst_rtp_buffer_get_payload (&rtp),
            gst_rtp_buffer_get_payload_len (&rtp), &h, &hs)
            == WF_OK
        && h.type == WF_RTP_FRAME && h.number == 13)
      forged_at = i;
    gst_rtp_buffer_unmap (&rtp);
  }
  fail_unless (forged_at > 0);

  for (pass = 0; pass < 2; pass++) {
    GPtrArray *seq = g_ptr_array_new_with_free_func (
        (GDestroyNotify) gst_buffer_unref);

    for (i = 0; i < pkts->len; i++) {
      GstBuffer *p = g_ptr_array_index (pkts, i);

      if (pass == 1 && i == forged_at) {
        GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
        GstBuffer *fp = gst_rtp_buffer_new_allocate (10, 0, 0);
        GstRTPBuffer src = GST_RTP_BUFFER_INIT;
        guint8 *pl;

        fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &src));
        fail_unless (gst_rtp_buffer_map (fp, GST_MAP_WRITE, &rtp));
        gst_rtp_buffer_set_ssrc (&rtp, gst_rtp_buffer_get_ssrc (&src));
        gst_rtp_buffer_set_timestamp (&rtp,
            gst_rtp_buffer_get_timestamp (&src));
        gst_rtp_buffer_set_payload_type (&rtp,
            gst_rtp_buffer_get_payload_type (&src));
        gst_rtp_buffer_set_marker (&rtp, TRUE);
        pl = gst_rtp_buffer_get_payload (&rtp);
        /* payload header (4) as the real one, then a 6-byte EMPTY frame
         * of another model */
        memcpy (pl, gst_rtp_buffer_get_payload (&src), 4);
        memcpy (pl + 4, (guint8 *) gst_rtp_buffer_get_payload (&src) + 4, 6);
        pl[4] = (guint8) ((pl[4] & ~3u) | WF_FRAME_EMPTY);
        pl[4 + 3] ^= 0x5a;
        pl[4 + 4] ^= 0xa5;
        gst_rtp_buffer_unmap (&rtp);
        gst_rtp_buffer_unmap (&src);
        GST_BUFFER_PTS (fp) = GST_BUFFER_PTS (p);
        fail_unless_equals_int (gst_buffer_get_size (fp), 22);
        g_ptr_array_add (seq, fp);
      }
      g_ptr_array_add (seq, gst_buffer_ref (p));
    }
    renumber (seq);
    run_dec ("rtpwfdepay ! wfdec", rtp_caps, (GstBuffer **) seq->pdata,
        seq->len, nf, &res[pass]);
    g_ptr_array_unref (seq);
  }
  fail_unless_equals_int (res[0].pts->len, N_FRAMES);
  /* rtpwfdepay takes the first packet of a timestamp and frame number and
   * drops the real one as its duplicate; wfdec refuses the forged frame and
   * conceals slot 13, and the stream is back at the I-frame 20 */
  check_recovered (&res[0], &res[1], 2 * KEY_INT);
  check_counters (res[1].dec, res[1].pts->len);
  out_clear (&res[0]);
  out_clear (&res[1]);
  g_ptr_array_unref (pkts);
  gst_caps_unref (rtp_caps);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

static GstCaps *
caps_with_rate (GstCaps *caps, gint n, gint d)
{
  caps = gst_caps_copy (caps);
  gst_caps_set_simple (caps, "framerate", GST_TYPE_FRACTION, n, d, NULL);
  return caps;
}

/* Caps at 2^31-1 frames per second (the fault: 10 frames in, a million
 * concealed frames out and counting): refused by max-framerate, reported
 * once, the frames refused, no error, nothing out; the model there was
 * keeps decoding. */
GST_START_TEST (test_limit_framerate)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps, *fast;
  GstBuffer **f = wftest_encode (scene, 10, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstHarness *h = gst_harness_new ("wfdec");
  GstBus *bus = wftest_attach_bus (h);
  GstElement *dec = gst_harness_find_element (h, "wfdec");
  guint k;
  Out o = { 0 };

  fast = caps_with_rate (caps, G_MAXINT32, 1);
  gst_harness_set_src_caps (h, gst_caps_ref (fast));
  for (k = 0; k < 10; k++) {
    GstBuffer *b = gst_buffer_copy (f[k]);

    GST_BUFFER_PTS (b) = k * 100 * GST_MSECOND;
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  }
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  fail_unless_equals_uint64 (stat_of (dec, "configs-refused"), 1);
  fail_unless_equals_uint64 (stat_of (dec, "beyond-limits"), 10);
  check_counters (dec, 0);
  /* the same caps again: counted, not reported again */
  fail_unless (gst_harness_push_event (h, gst_event_new_caps (fast)));
  fail_unless_equals_uint64 (stat_of (dec, "configs-refused"), 2);
  count_messages (bus, &o);
  fail_unless_equals_int (o.errors, 0);
  fail_unless_equals_int (o.warnings, 1);

  /* good caps: decoding starts; then refused caps keep that model */
  fail_unless (gst_harness_push_event (h, gst_event_new_caps (caps)));
  for (k = 0; k < 5; k++)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[k])),
        GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_caps (fast)));
  for (k = 5; k < 10; k++)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[k])),
        GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 10);
  fail_unless_equals_uint64 (stat_of (dec, "decoded"), 10);
  check_counters (dec, 10);

  gst_caps_unref (fast);
  gst_object_unref (dec);
  wftest_detach_bus (h, bus);
  gst_harness_teardown (h);
  wftest_free_frames (f, 10);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* max-framerate raised by the user: the gap filled is still bounded by
 * max-gap (frames = max-gap x rate), a longer counter jump restarts. */
GST_START_TEST (test_limit_gap)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps, *fast;
  GstBuffer **f = wftest_encode (scene, 9501, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstHarness *h = gst_harness_new_parse (
      "wfdec max-framerate=100000 max-gap=50000000 "
      "max-vertex-rate=0");
  GstElement *dec = gst_harness_find_element (h, "wfdec");
  GstBuffer *b;
  guint64 n;

  /* 100000 fps: 50 ms = 5000 frames at most */
  fast = caps_with_rate (caps, 100000, 1);
  gst_harness_set_src_caps (h, fast);
  b = gst_buffer_copy (f[0]);
  GST_BUFFER_PTS (b) = 0;
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  b = gst_buffer_copy (f[4000]);
  GST_BUFFER_PTS (b) = 40 * GST_MSECOND; /* 3999 lost: filled */
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 4001);
  b = gst_buffer_copy (f[9500]);
  GST_BUFFER_PTS (b) = 30 * GST_SECOND; /* 5499 lost: restart, not filled */
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  n = gst_harness_buffers_in_queue (h);
  fail_unless_equals_uint64 (n, 4002);
  check_counters (dec, n);

  gst_object_unref (dec);
  gst_harness_teardown (h);
  wftest_free_frames (f, 9501);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* A model above max-vertices, max-model-bytes, max-face-indices, or too
 * many vertices for its frame rate (max-vertex-rate): refused before it is
 * decoded, no error; a model within the limits is taken. */
GST_START_TEST (test_limit_model)
{
  WfScene *big = wftest_grid_scene (16, 1.0f),
          *small = wftest_grid_scene (8, 1.0f);
  GstCaps *cbig, *csmall;
  GstBuffer **fb = wftest_encode (big, 3, NULL, TRUE, &cbig,
      "wfenc key-int-max=%u", KEY_INT);
  GstBuffer **fs = wftest_encode (small, 3, NULL, TRUE, &csmall,
      "wfenc key-int-max=%u", KEY_INT);
  const gchar *props[] = { "wfdec max-vertices=300", "wfdec max-model-bytes=64",
    "wfdec max-face-indices=1000", "wfdec max-vertex-rate=9000" };
  guint p, k;

  fail_unless (big->num_vertices > 300 && small->num_vertices <= 300);
  for (p = 0; p < G_N_ELEMENTS (props); p++) {
    GstHarness *h = gst_harness_new_parse (props[p]);
    GstBus *bus = wftest_attach_bus (h);
    GstElement *dec = gst_harness_find_element (h, "wfdec");
    Out o = { 0 };

    gst_harness_set_src_caps (h, gst_caps_ref (cbig));
    for (k = 0; k < 3; k++)
      fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (fb[k])),
          GST_FLOW_OK);
    fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
    fail_unless_equals_uint64 (stat_of (dec, "configs-refused"), 1);
    count_messages (bus, &o);
    fail_unless_equals_int (o.errors, 0);
    fail_unless_equals_int (o.warnings, 1);
    if (p != 1) {
      fail_unless (gst_harness_push_event (h, gst_event_new_caps (csmall)));
      for (k = 0; k < 3; k++)
        fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (fs[k])),
            GST_FLOW_OK);
      fail_unless_equals_int (gst_harness_buffers_in_queue (h), 3);
      check_counters (dec, 3);
    }
    gst_object_unref (dec);
    wftest_detach_bus (h, bus);
    gst_harness_teardown (h);
  }
  wftest_free_frames (fb, 3);
  wftest_free_frames (fs, 3);
  gst_caps_unref (cbig);
  gst_caps_unref (csmall);
  wf_scene_free (big);
  wf_scene_free (small);
}

GST_END_TEST;

/* The input PTS of frames 0 .. moved-1 `shift` later than the rest, the
 * frame counter unchanged: every frame decodes as in a clean run. With
 * keep_pts each frame keeps its own PTS; else the timeline restarts and
 * frame `moved` is at its grid time. */
static void
check_moved_back (GstClockTime shift, guint moved, gboolean keep_pts)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstBuffer **b = g_new (GstBuffer *, N_FRAMES);
  guint nf = scene->num_vertices * 3, k;
  Out clean, o;

  run_dec ("wfdec", caps, f, N_FRAMES, nf, &clean);
  for (k = 0; k < N_FRAMES; k++) {
    b[k] = gst_buffer_copy (f[k]);
    GST_BUFFER_PTS (b[k]) += k < moved ? shift : 0;
  }
  run_dec ("wfdec", caps, b, N_FRAMES, nf, &o);
  fail_unless_equals_int (o.pts->len, N_FRAMES);
  for (k = 0; k < N_FRAMES; k++) {
    fail_unless (memcmp (frame_of (&o, k), frame_of (&clean, k),
                     nf * sizeof (float))
            == 0,
        "frame %u", k);
    if (keep_pts)
      fail_unless_equals_uint64 (g_array_index (o.pts, GstClockTime, k),
          GST_BUFFER_PTS (b[k]));
  }
  if (!keep_pts)
    fail_unless_equals_uint64 (g_array_index (o.pts, GstClockTime, moved),
        wftest_pts (moved));
  check_counters (o.dec, o.pts->len);
  out_clear (&o);
  out_clear (&clean);
  wftest_free_frames (b, N_FRAMES);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

/* Timestamps jumping back by a minute (a sender restart with a new random
 * origin): before, every later frame was "late" and dropped; now the
 * timeline restarts and the frames decode as in a clean run. */
GST_START_TEST (test_timestamps_jump_back)
{
  check_moved_back (60 * GST_SECOND, 20, FALSE);
}

GST_END_TEST;

/* The sender's clock steps back by 2 s (less than max-gap) while its frame
 * counter goes on: nothing is lost or late (loss is told by the counter),
 * every frame decodes and keeps its own timestamp; before, every frame was
 * dropped as late until the clock caught up. */
GST_START_TEST (test_timestamps_step_back)
{
  check_moved_back (2 * GST_SECOND, 15, TRUE);
}

GST_END_TEST;

/* Frames 0-1 and 38-39 lost: the segment (0 .. 40 frames) says where the
 * stream starts and ends, so all 40 come out, on the grid. Before: 36. */
GST_START_TEST (test_lost_at_both_ends)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, N_FRAMES, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstHarness *h = gst_harness_new ("wfdec");
  GstElement *dec = gst_harness_find_element (h, "wfdec");
  GstSegment seg;
  guint k;

  gst_harness_set_src_caps (h, gst_caps_ref (caps));
  gst_segment_init (&seg, GST_FORMAT_TIME);
  seg.stop = wftest_pts (N_FRAMES);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  for (k = 2; k < N_FRAMES - 2; k++)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (f[k])),
        GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), N_FRAMES);
  for (k = 0; k < N_FRAMES; k++) {
    GstBuffer *out = gst_harness_pull (h);

    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), wftest_pts (k));
    gst_buffer_unref (out);
  }
  fail_unless_equals_uint64 (stat_of (dec, "lost"), 4);
  check_counters (dec, N_FRAMES);
  gst_object_unref (dec);
  gst_harness_teardown (h);
  wftest_free_frames (f, N_FRAMES);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Without offsets (as from a depayloader) nothing says a frame was lost
 * before the first: the first frame out is the first that arrived. */
GST_START_TEST (test_start_unnumbered_not_filled)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, 6, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  GstHarness *h = gst_harness_new ("wfdec");
  GstBuffer *b;

  gst_harness_set_src_caps (h, gst_caps_ref (caps));
  b = gst_buffer_copy (f[3]);
  GST_BUFFER_OFFSET (b) = GST_BUFFER_OFFSET_NONE;
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 1);
  gst_harness_teardown (h);
  wftest_free_frames (f, 6);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

/* wfenc ! gilbertloss ! (bit flips) ! wfdec over several seeds: the
 * counters add up and every frame of the timeline comes out. */
GST_START_TEST (test_counters_under_loss)
{
  WfScene *scene = wftest_grid_scene (8, 1.0f);
  GstCaps *caps;
  GstBuffer **f = wftest_encode (scene, 120, NULL, TRUE, &caps,
      "wfenc key-int-max=%u", KEY_INT);
  guint seed;

  for (seed = 1; seed <= 5; seed++) {
    gchar *desc = g_strdup_printf ("gilbertloss loss-rate=20 burst-length=3 "
                                   "seed=%u ! wfdec",
        seed);
    GstHarness *h = gst_harness_new_parse (desc);
    GstElement *dec = gst_harness_find_element (h, "wfdec");
    GstSegment seg;
    guint k;
    guint64 n;

    g_free (desc);
    gst_harness_set_src_caps (h, gst_caps_ref (caps));
    gst_segment_init (&seg, GST_FORMAT_TIME);
    seg.stop = wftest_pts (120);
    fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
    for (k = 0; k < 120; k++) {
      GstBuffer *b = gst_buffer_copy_deep (f[k]);

      if (k % 17 == 5) { /* a flipped bit now and then */
        GstMapInfo map;

        gst_buffer_map (b, &map, GST_MAP_WRITE);
        map.data[(k * 7) % map.size] ^= (guint8) (1u << (k % 8));
        gst_buffer_unmap (b, &map);
      }
      fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
    }
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    n = gst_harness_buffers_in_queue (h);
    fail_unless_equals_uint64 (n, 120);
    fail_unless (stat_of (dec, "lost") > 0);
    check_counters (dec, n);
    gst_object_unref (dec);
    gst_harness_teardown (h);
  }
  wftest_free_frames (f, 120);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

static Suite *
wfdec_recovery_suite (void)
{
  Suite *s = suite_create ("wfdec_recovery");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 240);
  tcase_add_test (tc, test_bitflip_pframe_recovers);
  tcase_add_test (tc, test_forged_foreign_frame);
  tcase_add_test (tc, test_forged_corrupt_frame);
  tcase_add_test (tc, test_forged_rtp_packet);
  tcase_add_test (tc, test_limit_framerate);
  tcase_add_test (tc, test_limit_gap);
  tcase_add_test (tc, test_limit_model);
  tcase_add_test (tc, test_timestamps_jump_back);
  tcase_add_test (tc, test_timestamps_step_back);
  tcase_add_test (tc, test_lost_at_both_ends);
  tcase_add_test (tc, test_start_unnumbered_not_filled);
  tcase_add_test (tc, test_counters_under_loss);
  return s;
}

GST_CHECK_MAIN (wfdec_recovery);
