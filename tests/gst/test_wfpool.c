/* wfenc and wfdec allocate nothing per frame: their output buffers come
 * from a buffer pool and are recycled once downstream drops them (the same
 * GstBuffer objects over and over), carry exactly what the core codes, keep
 * their flags right after reuse, and survive a change of the buffer size
 * (max-slice-size) with buffers of the old pool still held downstream. */
#include "wfgsttest.h"

#define FRAMES 40
#define KEY_INT 10

static GstHarness *
harness (const WfScene *scene, const gchar *desc)
{
  GstHarness *h = gst_harness_new_parse (desc);

  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  return h;
}

static WfEncoder *
core_encoder (const WfScene *scene)
{
  WfEncoderParams params;
  WfEncoder *enc;
  int st;

  wf_encoder_params_default (&params);
  params.key_int = KEY_INT;
  params.range_mode = WF_RANGE_ADAPTIVE; /* wfenc's default */
  enc = wf_encoder_new (scene, &params, &st);
  fail_unless (enc != NULL);
  return enc;
}

/* Pushes frame k and pulls what comes out. */
static GstBuffer *
push_pull (GstHarness *h, const WfScene *scene, guint k)
{
  GstBuffer *out;

  fail_unless_equals_int (gst_harness_push (h, wftest_frame_buffer (scene, k)),
      GST_FLOW_OK);
  out = gst_harness_pull (h);
  fail_unless (out != NULL);
  return out;
}

GST_START_TEST (test_enc_recycles)
{
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = harness (scene, "wfenc key-int-max=10");
  WfEncoder *enc = core_encoder (scene);
  gsize floats = (gsize) scene->num_vertices * 3;
  float *frame = g_new (float, floats);
  guint8 *coded = g_malloc (wf_encoder_frame_bound (enc));
  GHashTable *seen = g_hash_table_new (NULL, NULL);
  guint k;

  for (k = 0; k < FRAMES; k++) {
    GstBuffer *out = push_pull (h, scene, k);
    size_t written;
    GstMapInfo map;

    fail_unless (out->pool != NULL, "frame %u: not from a pool", k);
    g_hash_table_add (seen, out);
    wftest_grid_frame (scene, k, frame);
    fail_unless_equals_int (wf_encoder_encode (enc, frame, coded,
                                wf_encoder_frame_bound (enc), &written, NULL),
        WF_OK);
    fail_unless (gst_buffer_map (out, &map, GST_MAP_READ));
    fail_unless_equals_int (map.size, written);
    fail_unless (memcmp (map.data, coded, written) == 0, "frame %u", k);
    gst_buffer_unmap (out, &map);
    /* a reused buffer loses the flags of its last frame */
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (out,
                                GST_BUFFER_FLAG_DELTA_UNIT),
        k % KEY_INT != 0);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), wftest_pts (k));
    gst_buffer_unref (out);
  }
  /* one buffer downstream at a time: the pool's two are all it takes */
  fail_unless (g_hash_table_size (seen) <= 2, "%u buffers for %u frames",
      g_hash_table_size (seen), FRAMES);

  g_hash_table_destroy (seen);
  g_free (coded);
  g_free (frame);
  wf_encoder_free (enc);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_dec_recycles)
{
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = harness (scene, "wfenc key-int-max=10 ! wfdec");
  WfEncoder *enc = core_encoder (scene);
  WfDecoder *dec;
  gsize floats = (gsize) scene->num_vertices * 3;
  float *frame = g_new (float, floats), *core = g_new (float, floats);
  guint8 *coded = g_malloc (wf_encoder_frame_bound (enc));
  GHashTable *seen = g_hash_table_new (NULL, NULL);
  guint k;
  int st;

  dec = wf_decoder_new (scene, &st);
  fail_unless (dec != NULL);
  for (k = 0; k < FRAMES; k++) {
    GstBuffer *out = push_pull (h, scene, k);
    size_t written;
    GstMapInfo map;

    fail_unless (out->pool != NULL, "frame %u: not from a pool", k);
    g_hash_table_add (seen, out);
    wftest_grid_frame (scene, k, frame);
    fail_unless_equals_int (wf_encoder_encode (enc, frame, coded,
                                wf_encoder_frame_bound (enc), &written, NULL),
        WF_OK);
    fail_unless_equals_int (wf_decoder_decode (dec, coded, written, core, NULL),
        WF_OK);
    fail_unless (gst_buffer_map (out, &map, GST_MAP_READ));
    fail_unless_equals_int (map.size, floats * sizeof (float));
    fail_unless (memcmp (map.data, core, map.size) == 0, "frame %u", k);
    gst_buffer_unmap (out, &map);
    gst_buffer_unref (out);
  }
  fail_unless (g_hash_table_size (seen) <= 2, "%u buffers for %u frames",
      g_hash_table_size (seen), FRAMES);

  g_hash_table_destroy (seen);
  g_free (coded);
  g_free (core);
  g_free (frame);
  wf_decoder_free (dec);
  wf_encoder_free (enc);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Downstream holding several buffers: the pool grows (acquiring never
 * waits) and recycles them once they come back. */
GST_START_TEST (test_held_buffers)
{
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = harness (scene, "wfenc ! wfdec");
  GHashTable *seen = g_hash_table_new (NULL, NULL);
  GstBuffer *held[5];
  guint k, j;

  for (k = 0; k < FRAMES; k += G_N_ELEMENTS (held)) {
    for (j = 0; j < G_N_ELEMENTS (held); j++) {
      held[j] = push_pull (h, scene, k + j);
      fail_unless (held[j]->pool != NULL);
      g_hash_table_add (seen, held[j]);
    }
    for (j = 0; j < G_N_ELEMENTS (held); j++)
      gst_buffer_unref (held[j]);
  }
  fail_unless (g_hash_table_size (seen) >= G_N_ELEMENTS (held));
  fail_unless (g_hash_table_size (seen) <= G_N_ELEMENTS (held) + 1,
      "%u buffers for %u frames", g_hash_table_size (seen), FRAMES);

  g_hash_table_destroy (seen);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Slicing changes the worst case while playing: a new pool of the new
 * size, and a buffer of the old one released later is simply freed. */
GST_START_TEST (test_enc_size_change)
{
  WfScene *scene = wftest_grid_scene (10, 1.0f);
  GstHarness *h = harness (scene, "wfenc name=enc");
  GstElement *e = gst_harness_find_element (h, "wfenc");
  GstBuffer *old, *out;
  GstBufferPool *first;
  guint k;

  old = push_pull (h, scene, 0);
  first = old->pool;
  fail_unless (first != NULL);
  g_object_set (e, "max-slice-size", 300, NULL);
  for (k = 1; k < 10; k++) {
    out = push_pull (h, scene, k);
    fail_unless (out->pool != NULL && out->pool != first, "frame %u", k);
    gst_buffer_unref (out);
  }
  gst_buffer_unref (old);
  out = push_pull (h, scene, 10);
  fail_unless (out->pool != NULL);
  gst_buffer_unref (out);

  gst_object_unref (e);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

static Suite *
wfpool_suite (void)
{
  Suite *s = suite_create ("wfpool");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_enc_recycles);
  tcase_add_test (tc, test_dec_recycles);
  tcase_add_test (tc, test_held_buffers);
  tcase_add_test (tc, test_enc_size_change);
  return s;
}

GST_CHECK_MAIN (wfpool);
