/* wftestsrc, wfsrc and wfsink: caps, timestamps, determinism, sizes, live
 * mode, file round trips and file errors. */
#include "wfgsttest.h"
#include "wfmeshio.h"
#include <glib/gstdio.h>
#include <gst/base/gstbasesrc.h>

static GstBuffer *
pull_one (GstHarness *h)
{
  GstBuffer *b = gst_harness_pull (h);

  fail_unless (b != NULL);
  return b;
}

static WfScene *
harness_scene (GstHarness *h, gint *fps_n)
{
  GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
  gchar *err = NULL;
  WfScene *scene;

  fail_unless (caps != NULL);
  scene = wf_gst_caps_parse (caps, WF_CAPS_RAW_NAME, fps_n, NULL, &err);
  fail_unless (scene != NULL, "%s", err);
  gst_caps_unref (caps);
  return scene;
}

GST_START_TEST (test_testsrc_caps_and_timestamps)
{
  GstHarness *h = gst_harness_new_parse ("wftestsrc num-buffers=5");
  WfScene *scene;
  gint fps = 0;
  guint k;

  gst_harness_play (h);
  for (k = 0; k < 5; k++) {
    GstBuffer *b = pull_one (h);

    if (k == 0) {
      scene = harness_scene (h, &fps);
      fail_unless_equals_int (fps, 30);
      fail_unless_equals_int (scene->num_nodes, 8);
    }
    fail_unless_equals_uint64 (gst_buffer_get_size (b),
        (gsize) scene->num_vertices * 12);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b),
        gst_util_uint64_scale (k, GST_SECOND, 30));
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (b),
        gst_util_uint64_scale (k + 1, GST_SECOND, 30) - GST_BUFFER_PTS (b));
    gst_buffer_unref (b);
  }
  /* num-buffers=5: EOS follows */
  {
    GstEvent *e;
    gboolean eos = FALSE;

    while (!eos && (e = gst_harness_pull_event (h))) {
      eos = GST_EVENT_TYPE (e) == GST_EVENT_EOS;
      gst_event_unref (e);
    }
    fail_unless (eos);
  }
  wf_scene_free (scene);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_testsrc_framerate_from_caps)
{
  GstHarness *h = gst_harness_new_parse ("wftestsrc num-buffers=3 "
                                         "pattern=sphere");
  GstBuffer *b;
  WfScene *scene;
  gint fps = 0;

  gst_harness_set_sink_caps_str (h, WF_CAPS_RAW_NAME ",framerate=25/1");
  gst_harness_play (h);
  gst_buffer_unref (pull_one (h));
  b = pull_one (h);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (b), GST_SECOND / 25);
  gst_buffer_unref (b);
  scene = harness_scene (h, &fps);
  fail_unless_equals_int (fps, 25);
  wf_scene_free (scene);
  gst_harness_teardown (h);
}

GST_END_TEST;

static GstBuffer *
nth_frame (const gchar *desc, guint n)
{
  GstHarness *h = gst_harness_new_parse (desc);
  GstBuffer *b = NULL;
  guint k;

  gst_harness_play (h);
  for (k = 0; k <= n; k++) {
    if (b)
      gst_buffer_unref (b);
    b = pull_one (h);
  }
  gst_harness_teardown (h);
  return b;
}

GST_START_TEST (test_testsrc_deterministic_seed)
{
  GstBuffer *a = nth_frame ("wftestsrc pattern=cloth seed=3", 4);
  GstBuffer *b = nth_frame ("wftestsrc pattern=cloth seed=3", 4);
  GstBuffer *c = nth_frame ("wftestsrc pattern=cloth seed=4", 4);

  fail_unless (wftest_same_data (a, b));
  fail_if (wftest_same_data (a, c));
  gst_buffer_unref (a);
  gst_buffer_unref (b);
  gst_buffer_unref (c);
}

GST_END_TEST;

GST_START_TEST (test_testsrc_size_100k)
{
  GstHarness *h = gst_harness_new_parse ("wftestsrc pattern=cloth "
                                         "size=100000 num-buffers=2");
  WfScene *scene;

  gst_harness_play (h);
  gst_buffer_unref (pull_one (h));
  scene = harness_scene (h, NULL);
  fail_unless (scene->num_vertices >= 90000 && scene->num_vertices <= 110000,
      "%u vertices", scene->num_vertices);
  wf_scene_free (scene);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_testsrc_live)
{
  GstHarness *h = gst_harness_new_parse ("wftestsrc is-live=true "
                                         "num-buffers=3");
  GstQuery *q;
  gboolean live = FALSE;
  GstClockTime min = 0;
  GstElement *src = gst_harness_find_element (h, "wftestsrc");

  fail_unless (gst_base_src_is_live (GST_BASE_SRC (src)));
  gst_object_unref (src);
  gst_harness_use_systemclock (h);
  gst_harness_play (h);
  gst_buffer_unref (pull_one (h));
  q = gst_query_new_latency ();
  fail_unless (gst_pad_peer_query (h->sinkpad, q));
  gst_query_parse_latency (q, &live, &min, NULL);
  fail_unless (live);
  fail_unless_equals_uint64 (min, gst_util_uint64_scale (1, GST_SECOND, 30));
  gst_query_unref (q);
  gst_buffer_unref (pull_one (h));
  gst_harness_teardown (h);
}

GST_END_TEST;

/* wftestsrc ! wfsink (PC2) and the mesh written by meshio, read back by
 * wfsrc: the same frames. */
GST_START_TEST (test_sink_src_pc2_roundtrip)
{
  gchar *dir = g_dir_make_tmp ("wfsrc-XXXXXX", NULL);
  gchar *pc2 = g_build_filename (dir, "anim.pc2", NULL);
  gchar *obj = g_build_filename (dir, "mesh.obj", NULL);
  gchar *desc, *err;
  GstHarness *ref, *h;
  WfScene *scene;
  guint k;

  desc = g_strdup_printf ("wftestsrc num-buffers=12 ! wfsink location=%s", pc2);
  err = wftest_run_pipeline (desc, TRUE);
  fail_unless (err == NULL, "%s", err);
  g_free (desc);

  ref = gst_harness_new_parse ("wftestsrc num-buffers=12");
  gst_harness_play (ref);
  gst_buffer_unref (pull_one (ref));
  scene = harness_scene (ref, NULL);
  fail_unless_equals_int (wf_mesh_write_obj (obj, scene, NULL), WF_OK);

  desc = g_strdup_printf ("wfsrc mesh-location=%s animation-location=%s", obj,
      pc2);
  h = gst_harness_new_parse (desc);
  g_free (desc);
  gst_harness_play (h);
  for (k = 0; k < 12; k++) {
    GstBuffer *b = pull_one (h), *r;

    if (k == 0) {
      WfScene *got = harness_scene (h, NULL);

      fail_unless_equals_int (got->num_vertices, scene->num_vertices);
      fail_unless_equals_int (got->num_nodes, scene->num_nodes);
      wf_scene_free (got);
      gst_harness_teardown (ref);
      ref = gst_harness_new_parse ("wftestsrc num-buffers=12");
      gst_harness_play (ref);
    }
    r = pull_one (ref);
    fail_unless (wftest_same_data (b, r), "frame %u", k);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), GST_BUFFER_PTS (r));
    gst_buffer_unref (b);
    gst_buffer_unref (r);
  }
  gst_harness_teardown (h);
  gst_harness_teardown (ref);
  wf_scene_free (scene);
  g_free (pc2);
  g_free (obj);
  wftest_remove_dir (dir);
}

GST_END_TEST;

GST_START_TEST (test_sink_obj_sequence)
{
  gchar *dir = g_dir_make_tmp ("wfsink-XXXXXX", NULL);
  gchar *desc, *err, *path;
  guint k;

  desc = g_strdup_printf ("wftestsrc pattern=sphere size=500 num-buffers=4 ! "
                          "wfsink location=%s/f%%03d.obj",
      dir);
  err = wftest_run_pipeline (desc, TRUE);
  fail_unless (err == NULL, "%s", err);
  g_free (desc);
  for (k = 0; k < 4; k++) {
    path = g_strdup_printf ("%s/f%03u.obj", dir, k);
    fail_unless (g_file_test (path, G_FILE_TEST_IS_REGULAR), "%s", path);
    g_free (path);
  }
  path = g_strdup_printf ("%s/f004.obj", dir);
  fail_if (g_file_test (path, G_FILE_TEST_EXISTS));
  g_free (path);

  /* and wfsrc reads the sequence back as a per-frame pattern */
  desc = g_strdup_printf ("wfsrc mesh-location=%s/f000.obj "
                          "animation-location=%s/f%%03d.obj ! fakesink",
      dir, dir);
  err = wftest_run_pipeline (desc, TRUE);
  fail_unless (err == NULL, "%s", err);
  g_free (desc);
  wftest_remove_dir (dir);
}

GST_END_TEST;

GST_START_TEST (test_src_missing_file)
{
  gchar *err = wftest_run_pipeline ("wfsrc mesh-location=/nonexistent/head.obj "
                                    "! fakesink",
      TRUE);

  fail_unless (err != NULL);
  fail_unless (strstr (err, "/nonexistent/head.obj") != NULL, "%s", err);
  g_free (err);
  err = wftest_run_pipeline ("wfsrc ! fakesink", TRUE);
  fail_unless (err != NULL);
  fail_unless (strstr (err, "mesh-location") != NULL, "%s", err);
  g_free (err);
}

GST_END_TEST;

GST_START_TEST (test_src_malformed_files)
{
  gchar *dir = g_dir_make_tmp ("wfsrc-XXXXXX", NULL);
  gchar *obj = g_build_filename (dir, "m.obj", NULL);
  gchar *pc2 = g_build_filename (dir, "bad.pc2", NULL);
  gchar *desc, *err;

  fail_unless (g_file_set_contents (obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
      -1, NULL));
  fail_unless (g_file_set_contents (pc2, "POINTCACHE2\0garbage", 19, NULL));
  desc = g_strdup_printf ("wfsrc mesh-location=%s animation-location=%s ! "
                          "fakesink",
      obj, pc2);
  err = wftest_run_pipeline (desc, TRUE);
  fail_unless (err != NULL);
  fail_unless (strstr (err, "bad.pc2") != NULL, "%s", err);
  g_free (err);
  g_free (desc);

  fail_unless (g_file_set_contents (obj, "v 0 0 0\nf 1 2 3\n", -1, NULL));
  desc = g_strdup_printf ("wfsrc mesh-location=%s ! fakesink", obj);
  err = wftest_run_pipeline (desc, TRUE);
  fail_unless (err != NULL);
  fail_unless (strstr (err, "m.obj") != NULL, "%s", err);
  g_free (err);
  g_free (desc);
  g_free (obj);
  g_free (pc2);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* The shared horse-gallop sequence, when present. */
GST_START_TEST (test_src_shared_data)
{
  const gchar *data = g_getenv ("WF_DATA_DIR");
  gchar *mesh, *anim, *desc;
  GstHarness *h;
  WfScene *scene;
  guint k;

  if (!data || !g_file_test (data, G_FILE_TEST_IS_DIR))
    return; /* the suite stays green without the data */
  mesh = g_build_filename (data, "horse-gallop", "mesh.obj", NULL);
  anim = g_build_filename (data, "horse-gallop", "anim.pc2", NULL);
  if (!g_file_test (mesh, G_FILE_TEST_EXISTS)) {
    g_free (mesh);
    g_free (anim);
    return;
  }
  desc = g_strdup_printf ("wfsrc mesh-location=%s animation-location=%s", mesh,
      anim);
  h = gst_harness_new_parse (desc);
  gst_harness_play (h);
  for (k = 0; k < 48; k++)
    gst_buffer_unref (pull_one (h));
  scene = harness_scene (h, NULL);
  fail_unless_equals_int (scene->num_vertices, 8431);
  wf_scene_free (scene);
  gst_harness_teardown (h);
  g_free (desc);
  g_free (mesh);
  g_free (anim);
}

GST_END_TEST;

static Suite *
wfsrc_suite (void)
{
  Suite *s = suite_create ("wfsrc");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_testsrc_caps_and_timestamps);
  tcase_add_test (tc, test_testsrc_framerate_from_caps);
  tcase_add_test (tc, test_testsrc_deterministic_seed);
  tcase_add_test (tc, test_testsrc_size_100k);
  tcase_add_test (tc, test_testsrc_live);
  tcase_add_test (tc, test_sink_src_pc2_roundtrip);
  tcase_add_test (tc, test_sink_obj_sequence);
  tcase_add_test (tc, test_src_missing_file);
  tcase_add_test (tc, test_src_malformed_files);
  tcase_add_test (tc, test_src_shared_data);
  return s;
}

GST_CHECK_MAIN (wfsrc);
