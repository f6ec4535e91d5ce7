/* Helpers shared by the rtpwfpay / rtpwfdepay tests (rtpwftest.h). */
#include "rtpwftest.h"

gboolean
seq_horse (Seq *q, guint max_frames)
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
  if (g_file_test (obj, G_FILE_TEST_EXISTS)
      && g_file_test (pc2, G_FILE_TEST_EXISTS)) {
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

void
seq_synth (Seq *q, WfPattern pattern, guint size, guint n)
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
                                  nd->num_vertices, nd->positions,
                                  nd->num_faces, nd->face_start,
                                  nd->face_index),
          WF_OK);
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

void
seq_clear (Seq *q)
{
  wf_scene_free (q->scene);
  g_free (q->frames);
}

/* Codes the sequence with wfenc `props`. */
GstBuffer **
encode_seq (const Seq *q, const gchar *props, GstCaps **caps)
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

guint
motion_all (guint k)
{
  return k;
}

/* moving 0..9, frozen 10..24, moving again from 25 */
guint
motion_pause (guint k)
{
  return k < 10 ? k : (k < 25 ? 9 : k - 15);
}

/* The coded caps a receiver gets: the encoder's without its informative
 * levels and range (the config record carries the model, the profile and
 * the frame rate only). */
gboolean
receiver_caps_equal (GstCaps *received, GstCaps *sent)
{
  GstCaps *expected = gst_caps_copy (sent);
  gboolean equal;

  gst_structure_remove_fields (gst_caps_get_structure (expected, 0), "levels",
      "range", NULL);
  equal = gst_caps_is_equal (received, expected);
  gst_caps_unref (expected);
  return equal;
}

GstHarness *
pay_harness (GstCaps *coded, const gchar *props)
{
  gchar *desc = g_strdup_printf ("rtpwfpay %s", props ? props : "");
  GstHarness *h = gst_harness_new_parse (desc);

  g_free (desc);
  gst_harness_set_src_caps (h, gst_caps_ref (coded));
  return h;
}

/* Pays frames [from, to) and appends every packet to pkts. */
void
pay_range (GstHarness *h, GstBuffer **f, guint from, guint to, GPtrArray *pkts)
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
GPtrArray *
pay_all (GstCaps *coded, GstBuffer **f, guint n, const gchar *props,
    GstCaps **rtp_caps)
{
  GstHarness *h = pay_harness (coded, props);
  GPtrArray *pkts = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstBuffer *b;

  pay_range (h, f, 0, n, pkts);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (pkts, b);
  *rtp_caps = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  return pkts;
}

PktInfo
pkt_info (GstBuffer *b)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  PktInfo pi;

  memset (&pi, 0, sizeof (pi));
  fail_unless (gst_rtp_buffer_map (b, GST_MAP_READ, &rtp));
  pi.size = gst_rtp_buffer_get_payload_len (&rtp);
  fail_unless_equals_int (wf_rtp_header_parse (gst_rtp_buffer_get_payload (
                                                   &rtp),
                              pi.size, &pi.h, &pi.hsize),
      WF_OK);
  pi.marker = gst_rtp_buffer_get_marker (&rtp);
  pi.ts = gst_rtp_buffer_get_timestamp (&rtp);
  pi.seq = gst_rtp_buffer_get_seq (&rtp);
  gst_rtp_buffer_unmap (&rtp);
  return pi;
}

GstHarness *
depay_harness (GstCaps *rtp_caps)
{
  GstHarness *h = gst_harness_new ("rtpwfdepay");

  gst_harness_set_src_caps (h, gst_caps_ref (rtp_caps));
  return h;
}

void
push_pkt (GstHarness *h, GstBuffer *p)
{
  fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (p)),
      GST_FLOW_OK);
}

guint64
stat_of (GstHarness *h, const gchar *element, const gchar *field)
{
  return wftest_harness_stat (h, element, "wf-stats", field);
}

void
assert_same_frame (GstBuffer *got, GstBuffer *want, guint k)
{
  GstMapInfo a, b;

  gst_buffer_map (got, &a, GST_MAP_READ);
  gst_buffer_map (want, &b, GST_MAP_READ);
  fail_unless (a.size == b.size && memcmp (a.data, b.data, a.size) == 0,
      "frame %u differs (%" G_GSIZE_FORMAT " vs %" G_GSIZE_FORMAT " bytes)", k,
      a.size, b.size);
  gst_buffer_unmap (got, &a);
  gst_buffer_unmap (want, &b);
  fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (got,
                              GST_BUFFER_FLAG_DELTA_UNIT),
      GST_BUFFER_FLAG_IS_SET (want, GST_BUFFER_FLAG_DELTA_UNIT));
  /* empty runs carry 90 kHz offsets: within a nanosecond */
  fail_unless (ABS ((gint64) GST_BUFFER_PTS (got)
                   - (gint64) GST_BUFFER_PTS (want))
          <= 1,
      "frame %u pts %" GST_TIME_FORMAT " vs %" GST_TIME_FORMAT, k,
      GST_TIME_ARGS (GST_BUFFER_PTS (got)),
      GST_TIME_ARGS (GST_BUFFER_PTS (want)));
}

GstEvent *
packet_lost_event (GstClockTime ts, GstClockTime dur)
{
  return gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
      gst_structure_new ("GstRTPPacketLost", "seqnum", G_TYPE_UINT, 0,
          "timestamp", G_TYPE_UINT64, ts, "duration", G_TYPE_UINT64, dur,
          "retry", G_TYPE_UINT, 0, NULL));
}

/* A copy of packet p with its RTP timestamp moved by dts and its PTS set. */
GstBuffer *
retime (GstBuffer *p, gint64 dts, GstClockTime pts)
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

Stream *
stream_new (guint side, guint n, WfTestMotion motion, guint key_int,
    const gchar *pay_props)
{
  Stream *st = g_new0 (Stream, 1);

  st->scene = wftest_grid_scene (side, 1.0f);
  st->n = n;
  st->f = wftest_encode (st->scene, n, motion, FALSE, &st->coded,
      "wfenc key-int-max=%u", key_int);
  st->pkts = pay_all (st->coded, st->f, n, pay_props, &st->rtp_caps);
  return st;
}

void
stream_free (Stream *st)
{
  g_ptr_array_unref (st->pkts);
  gst_caps_unref (st->rtp_caps);
  gst_caps_unref (st->coded);
  wftest_free_frames (st->f, st->n);
  wf_scene_free (st->scene);
  g_free (st);
}
