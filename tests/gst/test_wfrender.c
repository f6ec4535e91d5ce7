/* GstHarness tests of wfrender: output caps and size, a picture with lines in
 * it, live property changes, auto-rotate, bad caps and bad frames. */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <string.h>

#include "wfcaps.h"

/* A cube of quads plus a tetrahedron: two nodes. */
static const float cube_pos[24] = { -1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
  -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1 };
static const uint32_t cube_start[7] = { 0, 4, 8, 12, 16, 20, 24 };
static const uint32_t cube_index[24] = { 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 5, 4, 2,
  3, 7, 6, 1, 2, 6, 5, 0, 3, 7, 4 };
static const float tet_pos[12] = { 2, 0, 0, 3, 0, 0, 2, 1, 0, 2, 0, 1 };
static const uint32_t tet_index[12] = { 0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3 };

#define NUM_VERTICES 12

static WfScene *
make_scene (void)
{
  WfScene *scene = wf_scene_new ();

  fail_unless (scene != NULL);
  fail_unless_equals_int (wf_scene_add_node (scene, "cube", 8, cube_pos, 6,
                              cube_start, cube_index),
      WF_OK);
  fail_unless_equals_int (wf_scene_add_node (scene, "tet", 4, tet_pos, 4, NULL,
                              tet_index),
      WF_OK);
  fail_unless_equals_int (scene->num_vertices, NUM_VERTICES);
  return scene;
}

static GstHarness *
make_harness (const gchar *sink_caps, WfScene **scene_out)
{
  GstHarness *h = gst_harness_new ("wfrender");
  WfScene *scene = make_scene ();
  GstCaps *caps = wf_gst_caps_new_raw (scene, 30, 1);

  fail_unless (caps != NULL);
  if (sink_caps)
    gst_harness_set_sink_caps_str (h, sink_caps);
  gst_harness_set_src_caps (h, caps);
  if (scene_out)
    *scene_out = scene;
  else
    wf_scene_free (scene);
  return h;
}

/* The reference frame, moved by dx along x, as a buffer at frame k. */
static GstBuffer *
make_frame (const WfScene *scene, float dx, guint k)
{
  GstBuffer *buf = gst_buffer_new_allocate (NULL,
      NUM_VERTICES * 3 * sizeof (float), NULL);
  GstMapInfo map;
  float *f;
  guint i;

  fail_unless (gst_buffer_map (buf, &map, GST_MAP_WRITE));
  f = (float *) map.data;
  wf_scene_reference_frame (scene, f);
  for (i = 0; i < NUM_VERTICES; i++)
    f[3 * i] += dx;
  gst_buffer_unmap (buf, &map);
  GST_BUFFER_PTS (buf) = gst_util_uint64_scale (k, GST_SECOND, 30);
  GST_BUFFER_DURATION (buf) = gst_util_uint64_scale (1, GST_SECOND, 30);
  return buf;
}

/* Pixels whose first three bytes differ from bg. */
static guint
count_lit (GstBuffer *buf, gint w, gint h, const guint8 bg[3])
{
  GstMapInfo map;
  guint n = 0;
  gint i;

  fail_unless (gst_buffer_map (buf, &map, GST_MAP_READ));
  fail_unless (map.size >= (gsize) w * h * 4);
  for (i = 0; i < w * h; i++) {
    const guint8 *p = map.data + 4 * i;
    if (p[0] != bg[0] || p[1] != bg[1] || p[2] != bg[2])
      n++;
  }
  gst_buffer_unmap (buf, &map);
  return n;
}

static gboolean
buffers_equal (GstBuffer *a, GstBuffer *b)
{
  GstMapInfo ma, mb;
  gboolean eq;

  fail_unless (gst_buffer_map (a, &ma, GST_MAP_READ));
  fail_unless (gst_buffer_map (b, &mb, GST_MAP_READ));
  eq = ma.size == mb.size && memcmp (ma.data, mb.data, ma.size) == 0;
  gst_buffer_unmap (a, &ma);
  gst_buffer_unmap (b, &mb);
  return eq;
}

GST_START_TEST (test_default_caps_and_picture)
{
  WfScene *scene;
  GstHarness *h = make_harness (NULL, &scene);
  GstBuffer *out;
  GstCaps *caps;
  GstStructure *s;
  GstVideoInfo info;
  gint n, d;
  const guint8 black[3] = { 0, 0, 0 };
  guint lit;

  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 3)),
      GST_FLOW_OK);
  out = gst_harness_pull (h);
  fail_unless (out != NULL);

  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (caps != NULL);
  s = gst_caps_get_structure (caps, 0);
  fail_unless (gst_structure_has_name (s, "video/x-raw"));
  fail_unless (gst_video_info_from_caps (&info, caps));
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), 640);
  fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&info), 480);
  fail_unless (GST_VIDEO_INFO_FORMAT (&info) == GST_VIDEO_FORMAT_RGBA
      || GST_VIDEO_INFO_FORMAT (&info) == GST_VIDEO_FORMAT_BGRx);
  fail_unless (gst_structure_get_fraction (s, "framerate", &n, &d));
  fail_unless_equals_int (n, 30);
  fail_unless_equals_int (d, 1);
  gst_caps_unref (caps);

  fail_unless_equals_uint64 (gst_buffer_get_size (out), 640 * 480 * 4);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (out),
      gst_util_uint64_scale (3, GST_SECOND, 30));
  lit = count_lit (out, 640, 480, black);
  /* 18 edges of a model filling the view: thousands of pixels, but most of
   * the picture is still background. */
  fail_unless (lit > 1000, "only %u lit pixels", lit);
  fail_unless (lit < 640 * 480 / 4, "%u lit pixels", lit);
  gst_buffer_unref (out);

  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_downstream_size_and_format)
{
  WfScene *scene;
  GstHarness *h = make_harness ("video/x-raw,format=BGRx,width=320,height=200",
      &scene);
  GstBuffer *out;
  GstCaps *caps;
  GstVideoInfo info;
  GstMapInfo map;

  g_object_set (h->element, "background-color", 0xff102030, "line-color",
      0xffff0000, "depth-cue", 0.0, NULL);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 0)),
      GST_FLOW_OK);
  out = gst_harness_pull (h);
  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (gst_video_info_from_caps (&info, caps));
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), 320);
  fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&info), 200);
  fail_unless (GST_VIDEO_INFO_FORMAT (&info) == GST_VIDEO_FORMAT_BGRx);
  gst_caps_unref (caps);
  fail_unless_equals_uint64 (gst_buffer_get_size (out), 320 * 200 * 4);

  /* BGRx: the top-left corner is the background 0x102030 as B, G, R; the
   * brightest pixel is the red line colour. */
  fail_unless (gst_buffer_map (out, &map, GST_MAP_READ));
  fail_unless_equals_int (map.data[0], 0x30);
  fail_unless_equals_int (map.data[1], 0x20);
  fail_unless_equals_int (map.data[2], 0x10);
  {
    gint i, best = 0;
    for (i = 0; i < 320 * 200; i++)
      if (map.data[4 * i + 2] > map.data[4 * best + 2])
        best = i;
    fail_unless (map.data[4 * best + 2] > 0xf0);
    fail_unless (map.data[4 * best + 0] < 0x08);
  }
  gst_buffer_unmap (out, &map);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_property_while_playing)
{
  WfScene *scene;
  GstHarness *h = make_harness (NULL, &scene);
  GstBuffer *a, *b, *c;
  gdouble az;

  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 0)),
      GST_FLOW_OK);
  a = gst_harness_pull (h);
  /* The same frame again gives the same picture. */
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 1)),
      GST_FLOW_OK);
  b = gst_harness_pull (h);
  fail_unless (buffers_equal (a, b));
  gst_buffer_unref (b);

  /* Turning the camera while playing changes the next picture. */
  g_object_set (h->element, "azimuth", 60.0, "elevation", 25.0, NULL);
  g_object_get (h->element, "azimuth", &az, NULL);
  fail_unless (az == 60.0);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 2)),
      GST_FLOW_OK);
  b = gst_harness_pull (h);
  fail_unless (!buffers_equal (a, b));

  /* Back to the defaults: the first picture again. */
  g_object_set (h->element, "azimuth", 0.0, "elevation", 0.0, NULL);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 3)),
      GST_FLOW_OK);
  c = gst_harness_pull (h);
  fail_unless (buffers_equal (a, c));
  gst_buffer_unref (c);

  /* Moving the vertices changes the picture too. */
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0.5f, 4)),
      GST_FLOW_OK);
  c = gst_harness_pull (h);
  fail_unless (!buffers_equal (a, c));
  gst_buffer_unref (c);

  /* Hidden lines: the cube's back face disappears behind its front. */
  g_object_set (h->element, "hidden-lines", TRUE, NULL);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 5)),
      GST_FLOW_OK);
  c = gst_harness_pull (h);
  fail_unless (!buffers_equal (a, c));
  {
    const guint8 black[3] = { 0, 0, 0 };
    fail_unless (
        count_lit (c, 640, 480, black) < count_lit (a, 640, 480, black));
  }
  gst_buffer_unref (c);

  gst_buffer_unref (a);
  gst_buffer_unref (b);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_auto_rotate)
{
  WfScene *scene;
  GstHarness *h = make_harness ("video/x-raw,width=160,height=120", &scene);
  GstBuffer *a, *b, *c;

  g_object_set (h->element, "auto-rotate", 90.0, NULL);
  /* Frames 0 and 30 are 1 s apart: 90 degrees. */
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 0)),
      GST_FLOW_OK);
  a = gst_harness_pull (h);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 30)),
      GST_FLOW_OK);
  b = gst_harness_pull (h);
  fail_unless (!buffers_equal (a, b));
  /* Still camera turned by hand to 90 degrees: the same picture as b. */
  g_object_set (h->element, "auto-rotate", 0.0, "azimuth", 90.0, NULL);
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 31)),
      GST_FLOW_OK);
  c = gst_harness_pull (h);
  fail_unless (buffers_equal (b, c));
  gst_buffer_unref (a);
  gst_buffer_unref (b);
  gst_buffer_unref (c);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

GST_START_TEST (test_bad_frame_dropped)
{
  WfScene *scene;
  GstHarness *h = make_harness ("video/x-raw,width=64,height=48", &scene);
  GstBuffer *bad = gst_buffer_new_allocate (NULL, 10, NULL);
  GstBuffer *out;

  gst_buffer_memset (bad, 0, 0, 10);
  fail_unless_equals_int (gst_harness_push (h, bad), GST_FLOW_OK);
  fail_unless (gst_harness_try_pull (h) == NULL);
  /* The stream goes on with good frames. */
  fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 1)),
      GST_FLOW_OK);
  out = gst_harness_pull (h);
  fail_unless (out != NULL);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
  wf_scene_free (scene);
}

GST_END_TEST;

/* Caps without a model, with a corrupt model, or with a model that does not
 * match the announced vertex count are refused. */
GST_START_TEST (test_bad_caps_rejected)
{
  const gchar *bad[] = {
    "application/x-wireframe, framerate=30/1",
    "application/x-wireframe, framerate=30/1, vertices=(int)12, nodes=(int)2, "
    "codec_data=(buffer)0123456789abcdef",
  };
  guint i;

  for (i = 0; i < G_N_ELEMENTS (bad); i++) {
    GstHarness *h = gst_harness_new ("wfrender");
    GstBuffer *buf = gst_buffer_new_allocate (NULL, 12 * 3 * 4, NULL);

    gst_buffer_memset (buf, 0, 0, 12 * 3 * 4);
    gst_harness_set_src_caps_str (h, bad[i]);
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_NOT_NEGOTIATED);
    gst_harness_teardown (h);
  }

  /* A valid model with a wrong vertex count in the caps. */
  {
    GstHarness *h = gst_harness_new ("wfrender");
    WfScene *scene = make_scene ();
    GstCaps *caps = wf_gst_caps_new_raw (scene, 30, 1);

    gst_caps_set_simple (caps, "vertices", G_TYPE_INT, 13, NULL);
    gst_harness_set_src_caps (h, caps);
    fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 0)),
        GST_FLOW_NOT_NEGOTIATED);
    gst_harness_teardown (h);
    wf_scene_free (scene);
  }

  /* Downstream that only takes a format we cannot draw. */
  {
    GstHarness *h = gst_harness_new ("wfrender");
    WfScene *scene = make_scene ();

    gst_harness_set_sink_caps_str (h, "video/x-raw,format=I420");
    gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, 30, 1));
    fail_unless_equals_int (gst_harness_push (h, make_frame (scene, 0, 0)),
        GST_FLOW_NOT_NEGOTIATED);
    gst_harness_teardown (h);
    wf_scene_free (scene);
  }
}

GST_END_TEST;

static Suite *
wfrender_suite (void)
{
  Suite *s = suite_create ("wfrender");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_default_caps_and_picture);
  tcase_add_test (tc, test_downstream_size_and_format);
  tcase_add_test (tc, test_property_while_playing);
  tcase_add_test (tc, test_auto_rotate);
  tcase_add_test (tc, test_bad_frame_dropped);
  tcase_add_test (tc, test_bad_caps_rejected);
  return s;
}

GST_CHECK_MAIN (wfrender);
