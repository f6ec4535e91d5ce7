/* libgstwireframe-1.0: models from arrays (faces included), caps with only
 * the model, errors naming the wrong field, frame views, and the frame
 * number + meta on every buffer wfdec pushes. */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/wireframe/gstwireframe.h>
#include <math.h>
#include <string.h>

/* A quad strip node (polygons) and a triangle node. */
static WfGstModel *
two_node_model (void)
{
  static const gfloat quad_pos[] = { 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0,
    0, 2, 1, 0 };
  static const guint32 quads[] = { 0, 1, 2, 3, 1, 4, 5, 2 };
  static const guint32 quad_sizes[] = { 4, 4 };
  static const gfloat tri_pos[] = { 0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1 };
  static const guint32 tris[] = { 0, 1, 2, 1, 3, 2 };
  WfGstModel *m = wf_gst_model_new ();
  GError *err = NULL;

  fail_unless (wf_gst_model_add_node (m, "quads", quad_pos, 18, quads, 8,
      quad_sizes, 2, &err));
  fail_unless (
      wf_gst_model_add_node (m, "tris", tri_pos, 12, tris, 6, NULL, 0, &err));
  return m;
}

GST_START_TEST (test_model_arrays)
{
  WfGstModel *m = two_node_model (), *back;
  const guint32 *faces;
  guint32 *sizes;
  const gfloat *pos;
  GstBuffer *buf;
  GError *err = NULL;
  guint n, i;
  static const guint32 bad[] = { 0, 1, 9 };
  static const guint32 bad_sizes[] = { 2 };

  fail_unless_equals_int (wf_gst_model_get_n_nodes (m), 2);
  fail_unless_equals_int (wf_gst_model_get_n_vertices (m), 10);
  fail_unless_equals_int (wf_gst_model_get_node_offset (m, 1), 6);
  fail_unless_equals_int (wf_gst_model_find_node (m, "tris"), 1);
  fail_unless_equals_int (wf_gst_model_find_node (m, "none"), -1);

  /* through the serialised model (range coded, version 2) and back */
  buf = wf_gst_model_to_buffer (m);
  back = wf_gst_model_new_from_buffer (buf, &err);
  fail_unless (back != NULL);
  gst_buffer_unref (buf);
  fail_unless_equals_int (wf_gst_model_get_checksum (back),
      wf_gst_model_get_checksum (m));
  fail_unless_equals_string (wf_gst_model_get_node_name (back, 0), "quads");
  faces = wf_gst_model_get_node_faces (back, 0, &n);
  fail_unless_equals_int (n, 8);
  fail_unless_equals_int (faces[4], 1);
  fail_unless_equals_int (faces[7], 2);
  sizes = wf_gst_model_get_node_face_sizes (back, 0, &n);
  fail_unless (n == 2 && sizes[0] == 4 && sizes[1] == 4);
  g_free (sizes);
  faces = wf_gst_model_get_node_faces (back, 1, &n);
  fail_unless_equals_int (n, 6);
  for (i = 0; i < 6; i++)
    fail_unless_equals_int (faces[i], ((guint32[]){ 0, 1, 2, 1, 3, 2 })[i]);
  pos = wf_gst_model_get_node_positions (back, 1, &n);
  fail_unless (n == 12 && pos[2] == 1.0f && pos[9] == 1.0f);
  wf_gst_model_unref (back);

  /* hostile arrays are errors, not crashes */
  fail_if (wf_gst_model_add_node (m, "bad", (gfloat[]){ 0, 0, 0 }, 3, bad, 3,
      NULL, 0, &err));
  fail_unless (err != NULL);
  g_clear_error (&err);
  fail_if (wf_gst_model_add_node (m, "bad", (gfloat[]){ 0, 0, 0 }, 3, bad, 3,
      bad_sizes, 1, &err));
  fail_unless (strstr (err->message, "add up") != NULL, "%s", err->message);
  g_clear_error (&err);
  fail_if (wf_gst_model_add_node (m, "bad", (gfloat[]){ 0, 0 }, 2, NULL, 0,
      NULL, 0, &err));
  g_clear_error (&err);
  fail_unless_equals_int (wf_gst_model_get_n_nodes (m), 2);

  /* once an info describes it, the model is fixed */
  wf_gst_info_free (wf_gst_info_new (m, 25, 1));
  fail_if (wf_gst_model_add_node (m, "late", (gfloat[]){ 0, 0, 0 }, 3, NULL, 0,
      NULL, 0, &err));
  fail_unless (strstr (err->message, "cannot take more nodes") != NULL);
  g_clear_error (&err);
  fail_unless_equals_int (wf_gst_model_get_n_nodes (m), 2);
  wf_gst_model_unref (m);
}

GST_END_TEST;

static void
expect_caps_error (GstCaps *caps, const gchar *field)
{
  GError *err = NULL;
  WfGstInfo *info = wf_gst_info_new_from_caps (caps, &err);

  fail_unless (info == NULL);
  fail_unless (err != NULL);
  fail_unless (strstr (err->message, field) != NULL, "'%s' not in: %s", field,
      err->message);
  g_error_free (err);
  gst_caps_unref (caps);
}

GST_START_TEST (test_caps)
{
  WfGstModel *m = two_node_model ();
  WfGstInfo *info = wf_gst_info_new (m, 25, 1), *back;
  GstCaps *caps = wf_gst_info_to_caps (info), *minimal;
  GstBuffer *model = wf_gst_model_to_buffer (m);
  GError *err = NULL;

  back = wf_gst_info_new_from_caps (caps, &err);
  fail_unless (back != NULL);
  fail_unless (back->fps_n == 25 && back->fps_d == 1 && !back->coded);
  fail_unless (back->n_nodes == 2 && back->n_vertices == 10);
  fail_unless_equals_int (back->size, 10 * 3 * sizeof (gfloat));
  fail_unless_equals_int (back->checksum, info->checksum);
  wf_gst_info_free (back);

  /* only what cannot be derived: the model and the frame rate */
  minimal = gst_caps_new_simple ("application/x-wireframe", "framerate",
      GST_TYPE_FRACTION, 30, 1, "codec_data", GST_TYPE_BUFFER, model, NULL);
  back = wf_gst_info_new_from_caps (minimal, &err);
  fail_unless (back != NULL, "%s", err ? err->message : "");
  fail_unless_equals_int (back->n_vertices, 10);
  wf_gst_info_free (back);

  /* a derived field that is present must agree, and the error names it */
  gst_caps_set_simple (minimal, "vertices", G_TYPE_INT, 11, NULL);
  expect_caps_error (gst_caps_copy (minimal), "'vertices'");
  gst_caps_set_simple (minimal, "vertices", G_TYPE_INT, 10, "nodes", G_TYPE_INT,
      3, NULL);
  expect_caps_error (gst_caps_copy (minimal), "'nodes'");
  gst_caps_set_simple (minimal, "nodes", G_TYPE_STRING, "two", NULL);
  expect_caps_error (gst_caps_copy (minimal), "'nodes'");
  gst_caps_set_simple (minimal, "nodes", G_TYPE_INT, 2, "model-crc",
      G_TYPE_UINT, info->checksum ^ 1, NULL);
  expect_caps_error (gst_caps_copy (minimal), "'model-crc'");
  gst_caps_remove_structure (minimal, 0);
  expect_caps_error (gst_caps_new_simple ("application/x-wireframe",
                         "framerate", GST_TYPE_FRACTION, 30, 1, NULL),
      "'codec_data'");
  expect_caps_error (gst_caps_new_simple ("application/x-wireframe",
                         "codec_data", GST_TYPE_BUFFER, model, NULL),
      "'framerate'");
  gst_caps_unref (minimal);
  gst_buffer_unref (model);
  gst_caps_unref (caps);
  wf_gst_info_free (info);
  wf_gst_model_unref (m);
}

GST_END_TEST;

GST_START_TEST (test_frame_views)
{
  WfGstModel *m = two_node_model ();
  WfGstInfo *info = wf_gst_info_new (m, 25, 1);
  gfloat pos[30], *node, *copy;
  GstBuffer *buf;
  WfGstFrame frame;
  guint i, n;

  for (i = 0; i < 30; i++)
    pos[i] = (gfloat) i;
  ASSERT_CRITICAL (buf = wf_gst_info_new_buffer (info, pos, 29));
  buf = wf_gst_info_new_buffer (info, pos, 30);
  fail_unless (wf_gst_frame_map (&frame, info, buf, GST_MAP_READ));
  node = wf_gst_frame_node (&frame, 1, &n);
  fail_unless (n == 4 && node[0] == 18.0f && node[11] == 29.0f);
  fail_unless (frame.number == GST_BUFFER_OFFSET_NONE && !frame.concealed);
  wf_gst_frame_unmap (&frame);
  copy = wf_gst_info_read_positions (info, buf, 0, &n);
  fail_unless (n == 18 && copy[17] == 17.0f);
  g_free (copy);
  gst_buffer_unref (buf);
  /* a buffer of another size is not a frame of this model */
  buf = gst_buffer_new_allocate (NULL, 12, NULL);
  fail_if (wf_gst_frame_map (&frame, info, buf, GST_MAP_READ));
  gst_buffer_unref (buf);
  wf_gst_info_free (info);
  wf_gst_model_unref (m);
}

GST_END_TEST;

/* wfenc ! wfdec with frames 5, 6 and 12 lost: every output frame has its
 * number in OFFSET and a meta; the lost ones are marked concealed, the ones
 * until the next I-frame drifting, the others within the quantiser bound. */
GST_START_TEST (test_wfdec_marks)
{
  const gfloat range = 0.25f;
  const guint levels = 256, nframes = 24;
  WfGstModel *m = two_node_model ();
  WfGstInfo *info = wf_gst_info_new (m, 25, 1);
  GstHarness *h, *hdec;
  GstBuffer *coded[24];
  gfloat bound = range / (levels - 1) * 1.01f + 1e-6f;
  guint k, i, out = 0;

  /* code every frame, then feed the decoder all but the lost ones */
  h = gst_harness_new_parse ("wfenc range=fixed range-limit=0.25 "
                             "levels=256 key-int-max=10");
  gst_harness_set_src_caps (h, wf_gst_info_to_caps (info));
  for (k = 0; k < nframes; k++) {
    gfloat pos[30];
    GstBuffer *b;
    const gfloat *ref;
    guint n;

    ref = wf_gst_model_get_node_positions (m, 0, &n);
    memcpy (pos, ref, 18 * sizeof (gfloat));
    ref = wf_gst_model_get_node_positions (m, 1, &n);
    memcpy (pos + 18, ref, 12 * sizeof (gfloat));
    for (i = 0; i < 10; i++)
      pos[3 * i + 2] += 0.2f * sinf (0.4f * k + i);
    b = wf_gst_info_new_buffer (info, pos, 30);
    GST_BUFFER_PTS (b) = gst_util_uint64_scale (k, GST_SECOND, 25);
    GST_BUFFER_DURATION (b) = GST_SECOND / 25;
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
    coded[k] = gst_harness_pull (h);
  }
  hdec = gst_harness_new ("wfdec");
  {
    /* the coded caps describe the same model */
    GstCaps *coded_caps = gst_pad_get_current_caps (h->sinkpad);
    WfGstInfo *cinfo = wf_gst_info_new_from_caps (coded_caps, NULL);

    fail_unless (cinfo != NULL && cinfo->coded);
    fail_unless_equals_int (cinfo->checksum, info->checksum);
    wf_gst_info_free (cinfo);
    gst_harness_set_src_caps (hdec, coded_caps);
  }
  for (k = 0; k < nframes; k++) {
    if (k == 5 || k == 6 || k == 12) {
      gst_buffer_unref (coded[k]);
      continue;
    }
    fail_unless_equals_int (gst_harness_push (hdec, coded[k]), GST_FLOW_OK);
  }
  for (k = 0; k < nframes; k++) {
    GstBuffer *b = gst_harness_pull (hdec);
    WfGstFrameMeta *meta = wf_gst_buffer_get_frame_meta (b);
    gboolean lost = k == 5 || k == 6 || k == 12;
    gboolean drifting = (k >= 5 && k < 10) || (k >= 12 && k < 20);
    WfGstFrame frame;

    fail_unless (meta != NULL);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (b), k);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET_END (b), k + 1);
    fail_unless (meta->concealed == lost, "frame %u", k);
    fail_unless (meta->drift == drifting, "frame %u", k);
    fail_unless_equals_int (meta->coded_number, lost ? -1 : (gint) k);
    fail_unless_equals_int (meta->vertices_concealed, lost ? 10 : 0);
    fail_unless (wf_gst_frame_map (&frame, info, b, GST_MAP_READ));
    fail_unless (frame.number == k && frame.concealed == lost);
    if (!drifting) {
      for (i = 0; i < 10; i++) {
        gfloat want = 0.2f * sinf (0.4f * k + i);
        const gfloat *ref;
        guint n;

        ref = i < 6 ? wf_gst_model_get_node_positions (m, 0, &n) + 3 * i
                    : wf_gst_model_get_node_positions (m, 1, &n) + 3 * (i - 6);
        fail_unless (fabsf (frame.positions[3 * i + 2] - ref[2] - want)
                <= bound,
            "frame %u vertex %u", k, i);
      }
    }
    wf_gst_frame_unmap (&frame);
    /* a copy keeps the meta */
    {
      GstBuffer *c = gst_buffer_copy (b);
      fail_unless (wf_gst_buffer_get_frame_meta (c) != NULL);
      gst_buffer_unref (c);
    }
    gst_buffer_unref (b);
    out++;
  }
  fail_unless_equals_int (out, nframes);
  gst_harness_teardown (hdec);
  gst_harness_teardown (h);
  wf_gst_info_free (info);
  wf_gst_model_unref (m);
}

GST_END_TEST;

static Suite *
wflib_suite (void)
{
  Suite *s = suite_create ("wflib");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_model_arrays);
  tcase_add_test (tc, test_caps);
  tcase_add_test (tc, test_frame_views);
  tcase_add_test (tc, test_wfdec_marks);
  return s;
}

GST_CHECK_MAIN (wflib);
