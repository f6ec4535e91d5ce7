/* wfsrc and wfsink with the files users have: MDD/PC2 writers and refused
 * extensions, OBJ sequences from any start without a mesh file, glTF
 * (morph and skin) read, coded and decoded, frame rates asked for by
 * downstream (resampling), reverse playback of wfsrc and wftestsrc, and the
 * file:// URI handlers. */
#include "wfgsttest.h"
#include "wfmeshio.h"
#include <glib/gstdio.h>
#include <gst/app/gstappsink.h>

/* Buffers of an appsink named "out", played to EOS; *caps gets the caps. */
static GPtrArray *
collect (const gchar *desc, GstCaps **caps)
{
  GstElement *p = gst_parse_launch (desc, NULL);
  GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "out");
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstSample *s;

  g_object_set (sink, "sync", FALSE, NULL);
  gst_element_set_state (p, GST_STATE_PLAYING);
  while ((s = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
    if (caps && !*caps)
      *caps = gst_caps_ref (gst_sample_get_caps (s));
    g_ptr_array_add (out, gst_buffer_ref (gst_sample_get_buffer (s)));
    gst_sample_unref (s);
  }
  fail_unless (gst_app_sink_is_eos (GST_APP_SINK (sink)), "%s: no EOS", desc);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  return out;
}

/* Largest |a - b| over two frames of floats. */
static double
frame_diff (GstBuffer *a, const float *b, gsize n)
{
  GstMapInfo m;
  double d = 0;
  gsize i;

  gst_buffer_map (a, &m, GST_MAP_READ);
  fail_unless_equals_uint64 (m.size, n * sizeof (float));
  for (i = 0; i < n; i++)
    d = MAX (d, fabs ((double) ((const float *) m.data)[i] - b[i]));
  gst_buffer_unmap (a, &m);
  return d;
}

static const float *
frame_data (GstBuffer *b, GstMapInfo *m)
{
  gst_buffer_map (b, m, GST_MAP_READ);
  return (const float *) m->data;
}

/* wfsink writes MDD for .mdd (read back: the frames and 30 fps), and refuses
 * an extension it does not write, creating no file. */
GST_START_TEST (test_sink_mdd_and_refusal)
{
  gchar *dir = g_dir_make_tmp ("wfsink-XXXXXX", NULL);
  gchar *mdd = g_build_filename (dir, "head.mdd", NULL);
  gchar *bad = g_build_filename (dir, "head.abc", NULL);
  gchar *desc, *err;
  GPtrArray *ref = collect ("wftestsrc num-buffers=12 ! appsink name=out",
      NULL);
  WfAnim *a = NULL;
  float *frame;
  guint k;

  desc = g_strdup_printf ("wftestsrc num-buffers=12 ! wfsink location=%s", mdd);
  err = wftest_run_pipeline (desc, FALSE);
  fail_unless (err == NULL, "%s", err);
  g_free (desc);
  fail_unless_equals_int (wf_anim_open (mdd, NULL, &a), WF_OK);
  fail_unless_equals_int (wf_anim_num_frames (a), 12);
  fail_unless (wf_anim_fps (a) == 30.0);
  frame = g_new (float, 3 * wf_anim_num_vertices (a));
  for (k = 0; k < 12; k++) {
    fail_unless_equals_int (wf_anim_read (a, k, frame), WF_OK);
    fail_unless (frame_diff (g_ptr_array_index (ref, k), frame,
                     3 * wf_anim_num_vertices (a))
            == 0,
        "frame %u", k);
  }
  g_free (frame);
  wf_anim_close (a);

  desc = g_strdup_printf ("wftestsrc num-buffers=2 ! wfsink location=%s", bad);
  err = wftest_run_pipeline (desc, FALSE);
  fail_unless (err != NULL && strstr (err, "head.abc") && strstr (err, ".mdd"),
      "%s", err ? err : "no error");
  fail_if (g_file_test (bad, G_FILE_TEST_EXISTS));
  g_free (err);
  g_free (desc);
  g_ptr_array_unref (ref);
  g_free (mdd);
  g_free (bad);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* Writes 10 frames of the talking head as walk_000010.obj .. 000019. */
static gchar *
write_sequence (gchar *dir)
{
  WfScene *scene;
  GPtrArray *ref;
  GstCaps *caps = NULL;
  gchar *pattern = g_build_filename (dir, "walk_%06d.obj", NULL);
  WfObjSeqWriter *w = NULL;
  gchar *err = NULL;
  guint k;

  ref = collect ("wftestsrc num-buffers=10 ! appsink name=out", &caps);
  scene = wf_gst_caps_parse (caps, WF_CAPS_RAW_NAME, NULL, NULL, &err);
  fail_unless (scene != NULL, "%s", err);
  fail_unless_equals_int (wf_objseq_writer_open (pattern, scene, 10, &w),
      WF_OK);
  for (k = 0; k < ref->len; k++) {
    GstMapInfo m;

    fail_unless_equals_int (wf_objseq_writer_write (w,
                                frame_data (g_ptr_array_index (ref, k), &m)),
        WF_OK);
    gst_buffer_unmap (g_ptr_array_index (ref, k), &m);
  }
  wf_objseq_writer_close (w);
  wf_scene_free (scene);
  gst_caps_unref (caps);
  g_ptr_array_unref (ref);
  return pattern;
}

/* An OBJ sequence starting at 10, no mesh-location: the first file is the
 * mesh; the file rate (30/1) and two rates asked for downstream: 15/1 shows
 * every other file frame, 60/1 the file frames and the midpoints between. */
GST_START_TEST (test_src_sequence_and_framerate)
{
  gchar *dir = g_dir_make_tmp ("wfsrc-XXXXXX", NULL);
  gchar *pattern = write_sequence (dir);
  const gint rates[] = { 30, 15, 60 };
  GPtrArray *file = NULL;
  guint r;

  for (r = 0; r < G_N_ELEMENTS (rates); r++) {
    gchar *desc = g_strdup_printf ("wfsrc animation-location=%s ! "
                                   "application/x-wireframe,framerate=%d/1 ! "
                                   "appsink name=out",
        pattern, rates[r]);
    GstCaps *caps = NULL;
    GPtrArray *got = collect (desc, &caps);
    gint n = 0, d = 0;
    guint j, expect = 10 * rates[r] / 30;

    fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0),
        "framerate", &n, &d));
    fail_unless (n == rates[r] && d == 1);
    fail_unless_equals_int (got->len, expect);
    if (r == 0)
      file = g_ptr_array_ref (got);
    for (j = 0; j < got->len; j++) {
      GstBuffer *b = g_ptr_array_index (got, j);
      gsize nf = gst_buffer_get_size (b) / sizeof (float), i;
      float *want = g_new (float, nf);
      GstMapInfo m0, m1;
      double u = j * 30.0 / rates[r];
      guint k = (guint) u;
      const float *a = frame_data (g_ptr_array_index (file, k), &m0);
      const float *c = frame_data (g_ptr_array_index (file, MIN (k + 1, 9)),
          &m1);

      for (i = 0; i < nf; i++)
        want[i] = (float) ((1 - (u - k)) * a[i] + (u - k) * c[i]);
      if (k == 9)
        memcpy (want, a, nf * sizeof (float));
      gst_buffer_unmap (g_ptr_array_index (file, k), &m0);
      gst_buffer_unmap (g_ptr_array_index (file, MIN (k + 1, 9)), &m1);
      fail_unless (frame_diff (b, want, nf) < 1e-5, "%d fps: frame %u",
          rates[r], j);
      fail_unless_equals_uint64 (GST_BUFFER_PTS (b),
          gst_util_uint64_scale (j, GST_SECOND, rates[r]));
      g_free (want);
    }
    g_ptr_array_unref (got);
    gst_caps_unref (caps);
    g_free (desc);
  }
  g_ptr_array_unref (file);
  g_free (pattern);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* Plays a source backwards from 0.3 s to 0: the PTS of what arrives. */
static GArray *
play_reverse (const gchar *src)
{
  gchar *desc = g_strdup_printf ("%s ! appsink name=out sync=false", src);
  GstElement *p = gst_parse_launch (desc, NULL);
  GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "out");
  GArray *pts = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  GstSample *s;

  gst_element_set_state (p, GST_STATE_PAUSED);
  fail_unless (gst_element_get_state (p, NULL, NULL, 30 * GST_SECOND)
      != GST_STATE_CHANGE_FAILURE);
  fail_unless (gst_element_seek (p, -1.0, GST_FORMAT_TIME,
      GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE, GST_SEEK_TYPE_SET, 0,
      GST_SEEK_TYPE_SET, 300 * GST_MSECOND));
  gst_element_set_state (p, GST_STATE_PLAYING);
  while ((s = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
    GstClockTime t = GST_BUFFER_PTS (gst_sample_get_buffer (s));

    g_array_append_val (pts, t);
    gst_sample_unref (s);
  }
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  g_free (desc);
  return pts;
}

GST_START_TEST (test_reverse_playback)
{
  gchar *dir = g_dir_make_tmp ("wfsrc-XXXXXX", NULL);
  gchar *pattern = write_sequence (dir);
  gchar *src = g_strdup_printf ("wfsrc animation-location=%s", pattern);
  /* videotestsrc is the model: the same 9 frames */
  const gchar *srcs[] = { "videotestsrc ! video/x-raw,framerate=30/1",
    "wftestsrc", src };
  guint i, k;

  for (i = 0; i < G_N_ELEMENTS (srcs); i++) {
    GArray *pts = play_reverse (srcs[i]);

    /* frames 8 .. 0 of 30 fps, as videotestsrc gives */
    fail_unless_equals_int (pts->len, 9);
    for (k = 0; k < pts->len; k++)
      fail_unless_equals_uint64 (g_array_index (pts, GstClockTime, k),
          gst_util_uint64_scale (8 - k, GST_SECOND, 30));
    g_array_unref (pts);
  }
  g_free (src);
  g_free (pattern);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* wfsink writes glTF for .glb and .gltf; wfsrc reads it back: the same
 * frame count, the stream's frame rate and the frames within float rounding
 * (reference + the morph target's difference). */
GST_START_TEST (test_sink_gltf)
{
  const gchar *names[] = { "head.glb", "head.gltf" };
  gchar *dir = g_dir_make_tmp ("wfsink-XXXXXX", NULL);
  GPtrArray *ref = collect ("wftestsrc num-buffers=12 ! appsink name=out",
      NULL);
  guint i, k;

  for (i = 0; i < G_N_ELEMENTS (names); i++) {
    gchar *path = g_build_filename (dir, names[i], NULL);
    gchar *desc = g_strdup_printf ("wftestsrc num-buffers=12 ! "
                                   "wfsink location=\"%s\"",
        path);
    gchar *err = wftest_run_pipeline (desc, FALSE);
    GstCaps *caps = NULL;
    GPtrArray *back;
    gint n = 0, d = 0;
    double worst = 0;

    fail_unless (err == NULL, "%s", err);
    g_free (desc);
    desc = g_strdup_printf ("wfsrc animation-location=\"%s\" ! "
                            "appsink name=out",
        path);
    back = collect (desc, &caps);
    fail_unless_equals_int (back->len, 12);
    fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0),
        "framerate", &n, &d));
    fail_unless (n == 30 && d == 1, "%d/%d", n, d);
    for (k = 0; k < back->len; k++) {
      GstMapInfo m;
      const float *f = frame_data (g_ptr_array_index (back, k), &m);

      worst = MAX (worst,
          frame_diff (g_ptr_array_index (ref, k), f, m.size / sizeof (float)));
      gst_buffer_unmap (g_ptr_array_index (back, k), &m);
    }
    g_print ("wfsink %s, read by wfsrc: max position error %g\n", names[i],
        worst);
    fail_unless (worst <= 1e-5, "%s: max position error %g", names[i], worst);
    gst_caps_unref (caps);
    g_ptr_array_unref (back);
    g_free (desc);
    g_free (path);
  }
  g_ptr_array_unref (ref);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* file:// URIs set wfsrc's animation and wfsink's location. */
GST_START_TEST (test_uri_handlers)
{
  gchar *dir = g_dir_make_tmp ("wfsrc-XXXXXX", NULL);
  gchar *pattern = write_sequence (dir);
  gchar *out = g_build_filename (dir, "out.pc2", NULL);
  gchar *uri_in = gst_filename_to_uri (pattern, NULL);
  gchar *uri_out = gst_filename_to_uri (out, NULL);
  GstElement *p = gst_pipeline_new (NULL);
  GstElement *src = gst_element_factory_make ("wfsrc", NULL);
  GstElement *sink = gst_element_factory_make ("wfsink", NULL);
  gchar *loc = NULL, *got;
  GstBus *bus;
  GstMessage *m;
  WfAnim *a = NULL;

  fail_unless (GST_IS_URI_HANDLER (src) && GST_IS_URI_HANDLER (sink));
  fail_unless (gst_uri_handler_set_uri (GST_URI_HANDLER (src), uri_in, NULL));
  fail_unless (gst_uri_handler_set_uri (GST_URI_HANDLER (sink), uri_out, NULL));
  g_object_get (src, "animation-location", &loc, NULL);
  fail_unless_equals_string (loc, pattern);
  got = gst_uri_handler_get_uri (GST_URI_HANDLER (sink));
  fail_unless_equals_string (got, uri_out);
  fail_if (
      gst_uri_handler_set_uri (GST_URI_HANDLER (src), "http://x/y.pc2", NULL));
  gst_bin_add_many (GST_BIN (p), src, sink, NULL);
  fail_unless (gst_element_link (src, sink));
  bus = gst_element_get_bus (p);
  gst_element_set_state (p, GST_STATE_PLAYING);
  m = gst_bus_timed_pop_filtered (bus, 30 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS);
  gst_message_unref (m);
  gst_element_set_state (p, GST_STATE_NULL);
  fail_unless_equals_int (wf_anim_open (out, NULL, &a), WF_OK);
  fail_unless_equals_int (wf_anim_num_frames (a), 10);
  wf_anim_close (a);
  gst_object_unref (bus);
  gst_object_unref (p);
  g_free (loc);
  g_free (got);
  g_free (uri_in);
  g_free (uri_out);
  g_free (out);
  g_free (pattern);
  wftest_remove_dir (dir);
}

GST_END_TEST;

/* The glTF files of tests/test_meshio_gltf.c, read by wfsrc (no mesh file,
 * the animation's own 24 fps), coded and decoded: the decoded frames are
 * within the quantiser's error of wfsrc's frames (which test_meshio_gltf
 * checks against an independent evaluation). */
GST_START_TEST (test_src_gltf_coded)
{
  gchar *dir = g_dir_make_tmp ("wfgltf-XXXXXX", NULL);
  gchar *gen = g_build_filename (g_getenv ("WF_BUILD_DIR"), "tests",
      "test_meshio_gltf", NULL);
  gchar *argv[] = { gen, (gchar *) "--write", dir, NULL };
  const gchar *files[] = { "morph.gltf", "morph.gltf#blink", "skin.gltf" };
  const guint frames[] = { 13, 6, 13 };
  const gint fps[] = { 24, 10, 24 };
  gint status = 1;
  guint f, k;

  fail_unless (g_spawn_sync (NULL, argv, NULL, 0, NULL, NULL, NULL, NULL,
                   &status, NULL)
          && status == 0,
      "%s --write failed", gen);
  for (f = 0; f < G_N_ELEMENTS (files); f++) {
    gchar *path = g_build_filename (dir, files[f], NULL);
    gchar *raw_desc = g_strdup_printf ("wfsrc animation-location=%s ! "
                                       "appsink name=out",
        path);
    gchar *dec_desc = g_strdup_printf ("wfsrc animation-location=%s ! "
                                       "wfenc levels=4096 ! wfdec ! appsink "
                                       "name=out",
        path);
    GstCaps *caps = NULL;
    GPtrArray *raw = collect (raw_desc, &caps);
    GPtrArray *dec = collect (dec_desc, NULL);
    gint n = 0, d = 0;
    double err = 0, motion = 0;

    fail_unless (gst_structure_get_fraction (gst_caps_get_structure (caps, 0),
        "framerate", &n, &d));
    fail_unless (n == fps[f] && d == 1, "%s: %d/%d", files[f], n, d);
    fail_unless_equals_int (raw->len, frames[f]);
    fail_unless_equals_int (dec->len, frames[f]);
    for (k = 0; k < raw->len; k++) {
      GstMapInfo m, m0;
      const float *r = frame_data (g_ptr_array_index (raw, k), &m);
      const float *r0 = frame_data (g_ptr_array_index (raw, 0), &m0);
      gsize nf = m.size / sizeof (float);

      err = MAX (err, frame_diff (g_ptr_array_index (dec, k), r, nf));
      motion = MAX (motion, frame_diff (g_ptr_array_index (raw, k), r0, nf));
      gst_buffer_unmap (g_ptr_array_index (raw, k), &m);
      gst_buffer_unmap (g_ptr_array_index (raw, 0), &m0);
    }
    g_print ("%-17s %2u frames at %d fps, coded at 4096 levels: max error "
             "%.3g (motion %.3g)\n",
        files[f], raw->len, n, err, motion);
    fail_unless (err < 2e-3 * MAX (motion, 1.0), "%s: max error %g", files[f],
        err);
    g_ptr_array_unref (raw);
    g_ptr_array_unref (dec);
    gst_caps_unref (caps);
    g_free (raw_desc);
    g_free (dec_desc);
    g_free (path);
  }
  g_free (gen);
  wftest_remove_dir (dir);
}

GST_END_TEST;

static Suite *
wffiles_suite (void)
{
  Suite *s = suite_create ("wffiles");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_sink_mdd_and_refusal);
  tcase_add_test (tc, test_sink_gltf);
  tcase_add_test (tc, test_src_sequence_and_framerate);
  tcase_add_test (tc, test_reverse_playback);
  tcase_add_test (tc, test_uri_handlers);
  tcase_add_test (tc, test_src_gltf_coded);
  return s;
}

GST_CHECK_MAIN (wffiles);
