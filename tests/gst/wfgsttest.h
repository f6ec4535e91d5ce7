/* Shared helpers of the wireframe element tests (gst-check). */
#ifndef WFGSTTEST_H
#define WFGSTTEST_H

#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <math.h>
#include <string.h>
#include <stdarg.h>
#include <glib/gstdio.h>

#include <gst/video/video.h>

#include "wireframe.h"
#include "wfcaps.h"
#include "../wfrng.h"

#define TEST_FPS 30

/* Two grid nodes of side x side vertices each, triangulated. */
static inline WfScene *
wftest_grid_scene (guint side, float scale)
{
  WfScene *scene = wf_scene_new ();
  guint n = side * side, faces = 2 * (side - 1) * (side - 1), node;
  float *pos = g_new (float, 3 * n);
  uint32_t *idx = g_new (uint32_t, 3 * faces);

  for (node = 0; node < 2; node++) {
    guint i, j, f = 0;

    for (i = 0; i < side; i++)
      for (j = 0; j < side; j++) {
        float *p = pos + 3 * (i * side + j);
        p[0] = scale * (float) j / (side - 1) + 2.0f * node;
        p[1] = scale * (float) i / (side - 1);
        p[2] = 0.0f;
      }
    for (i = 0; i + 1 < side; i++)
      for (j = 0; j + 1 < side; j++) {
        uint32_t a = i * side + j, b = a + 1, c = a + side, d = c + 1;
        idx[f++] = a;
        idx[f++] = b;
        idx[f++] = c;
        idx[f++] = b;
        idx[f++] = d;
        idx[f++] = c;
      }
    fail_unless_equals_int (wf_scene_add_node (scene, node ? "right" : "left",
                                n, pos, faces, NULL, idx),
        WF_OK);
  }
  g_free (pos);
  g_free (idx);
  return scene;
}

/* Frame k of a smooth wave over the grid scene (small motion: no clipping
 * of the default quantiser range). */
static inline void
wftest_grid_frame (const WfScene *scene, guint k, float *frame)
{
  guint v;

  wf_scene_reference_frame (scene, frame);
  for (v = 0; v < scene->num_vertices; v++) {
    float *p = frame + 3 * v;
    p[2] += 0.05f * sinf (0.3f * k + 2.0f * p[0]) * cosf (0.2f * k + p[1]);
    p[1] += 0.02f * sinf (0.25f * k + p[0]);
  }
}

static inline GstClockTime
wftest_pts (guint k)
{
  return gst_util_uint64_scale (k, GST_SECOND, TEST_FPS);
}

/* A raw frame buffer of the grid wave with timestamps. */
static inline GstBuffer *
wftest_frame_buffer (const WfScene *scene, guint k)
{
  gsize size = (gsize) scene->num_vertices * 3 * sizeof (float);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, size, NULL);
  GstMapInfo map;

  gst_buffer_map (buf, &map, GST_MAP_WRITE);
  wftest_grid_frame (scene, k, (float *) map.data);
  gst_buffer_unmap (buf, &map);
  GST_BUFFER_PTS (buf) = wftest_pts (k);
  GST_BUFFER_DURATION (buf) = wftest_pts (k + 1) - wftest_pts (k);
  return buf;
}

/* Frame k of a synthetic source as a raw frame buffer at TEST_FPS. */
static inline GstBuffer *
wftest_synth_buffer (WfSynth *synth, guint k)
{
  const WfScene *scene = wf_synth_scene (synth);
  gsize bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  GstBuffer *b = gst_buffer_new_allocate (NULL, bytes, NULL);
  GstMapInfo map;

  fail_unless (gst_buffer_map (b, &map, GST_MAP_WRITE));
  wf_synth_frame (synth, k, (float *) map.data);
  gst_buffer_unmap (b, &map);
  GST_BUFFER_PTS (b) = wftest_pts (k);
  GST_BUFFER_DURATION (b) = GST_SECOND / TEST_FPS;
  return b;
}

/* Input frame k shows wave frame motion (k) of the grid scene. */
typedef guint (*WfTestMotion) (guint k);

static inline GstBuffer **wftest_encode (const WfScene *scene, guint n,
    WfTestMotion motion, gboolean offsets, GstCaps **caps,
    const gchar *desc_fmt, ...) G_GNUC_PRINTF (6, 7);

/* Codes n frames of the grid wave through the element line desc_fmt (a
 * printf format; wfenc first): input frame k shows wave frame motion (k)
 * (k when motion is NULL) with the PTS and duration of frame k, and OFFSET k
 * when `offsets`. Returns the n coded buffers; *caps gets the output caps. */
static inline GstBuffer **
wftest_encode (const WfScene *scene, guint n, WfTestMotion motion,
    gboolean offsets, GstCaps **caps, const gchar *desc_fmt, ...)
{
  va_list args;
  gchar *desc;
  GstHarness *h;
  GstBuffer **out = g_new0 (GstBuffer *, n);
  guint k;

  va_start (args, desc_fmt);
  desc = g_strdup_vprintf (desc_fmt, args);
  va_end (args);
  h = gst_harness_new_parse (desc);
  g_free (desc);
  gst_harness_set_src_caps (h, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  for (k = 0; k < n; k++) {
    GstBuffer *in = wftest_frame_buffer (scene, motion ? motion (k) : k);

    GST_BUFFER_PTS (in) = wftest_pts (k);
    GST_BUFFER_DURATION (in) = wftest_pts (k + 1) - wftest_pts (k);
    if (offsets)
      GST_BUFFER_OFFSET (in) = k;
    fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
    out[k] = gst_harness_pull (h);
    fail_unless (out[k] != NULL);
  }
  *caps = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  return out;
}

/* Frees what wftest_encode returned. */
static inline void
wftest_free_frames (GstBuffer **f, guint n)
{
  guint k;

  for (k = 0; k < n; k++)
    gst_buffer_unref (f[k]);
  g_free (f);
}

/* Field `field` of the GstStructure property `prop` of an element (wfdec's
 * "stats", rtpwfdepay's "wf-stats"); fails the test when it is missing. */
static inline guint64
wftest_element_stat (GstElement *e, const gchar *prop, const gchar *field)
{
  GstStructure *s = NULL;
  guint64 v = G_MAXUINT64;

  g_object_get (e, prop, &s, NULL);
  fail_unless (s != NULL);
  fail_unless (gst_structure_get_uint64 (s, field, &v), "no field %s", field);
  gst_structure_free (s);
  return v;
}

/* The same for the element of the harness with this factory name. */
static inline guint64
wftest_harness_stat (GstHarness *h, const gchar *element, const gchar *prop,
    const gchar *field)
{
  GstElement *e = gst_harness_find_element (h, element);
  guint64 v;

  fail_unless (e != NULL);
  v = wftest_element_stat (e, prop, field);
  gst_object_unref (e);
  return v;
}

/* TRUE when two buffers hold the same bytes. */
static inline gboolean
wftest_same_data (GstBuffer *a, GstBuffer *b)
{
  GstMapInfo ma, mb;
  gboolean same;

  gst_buffer_map (a, &ma, GST_MAP_READ);
  gst_buffer_map (b, &mb, GST_MAP_READ);
  same = ma.size == mb.size && memcmp (ma.data, mb.data, ma.size) == 0;
  gst_buffer_unmap (a, &ma);
  gst_buffer_unmap (b, &mb);
  return same;
}

/* Removes a folder of files (not recursive) and frees its name. */
static inline void
wftest_remove_dir (gchar *dir)
{
  GDir *d = g_dir_open (dir, 0, NULL);
  const gchar *name;

  while (d && (name = g_dir_read_name (d))) {
    gchar *path = g_build_filename (dir, name, NULL);
    g_unlink (path);
    g_free (path);
  }
  if (d)
    g_dir_close (d);
  g_rmdir (dir);
  g_free (dir);
}

/* Runs a gst-launch line to EOS or an error (60 s at most, checked);
 * returns NULL, or the error message (followed by " (debug info)" when
 * `with_debug`), to be freed. */
static inline gchar *
wftest_run_pipeline (const gchar *desc, gboolean with_debug)
{
  GError *perr = NULL;
  GstElement *p = gst_parse_launch (desc, &perr);
  GstBus *bus;
  GstMessage *msg;
  gchar *ret = NULL;

  fail_unless (p != NULL, "%s", perr ? perr->message : "?");
  bus = gst_element_get_bus (p);
  gst_element_set_state (p, GST_STATE_PLAYING);
  msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (msg != NULL, "pipeline timed out: %s", desc);
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &err, &dbg);
    ret = with_debug ? g_strdup_printf ("%s (%s)", err->message, dbg ? dbg : "")
                     : g_strdup (err->message);
    g_error_free (err);
    g_free (dbg);
  }
  gst_message_unref (msg);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (p);
  return ret;
}

/* Every buffer the harness has output so far, in order. */
static inline GPtrArray *
wftest_pull_all (GstHarness *h)
{
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstBuffer *b;

  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (out, b);
  return out;
}

/* Pulls every upstream event the harness holds; returns how many were
 * force-key-unit requests. */
static inline guint
wftest_key_requests (GstHarness *h)
{
  GstEvent *e;
  guint n = 0;

  while ((e = gst_harness_try_pull_upstream_event (h))) {
    if (gst_video_event_is_force_key_unit (e))
      n++;
    gst_event_unref (e);
  }
  return n;
}

/* Pulls and drops every buffer the harness holds; returns how many. */
static inline guint
wftest_drain (GstHarness *h)
{
  GstBuffer *b;
  guint n = 0;

  while ((b = gst_harness_try_pull (h))) {
    n++;
    gst_buffer_unref (b);
  }
  return n;
}

/* Attaches a bus to the harnessed element so its messages can be read. */
static inline GstBus *
wftest_attach_bus (GstHarness *h)
{
  GstBus *bus = gst_bus_new ();

  gst_element_set_bus (h->element, bus);
  return bus;
}

/* Detaches and frees the bus of wftest_attach_bus. */
static inline void
wftest_detach_bus (GstHarness *h, GstBus *bus)
{
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
}

/* Pops the first message of `type` on the bus, or NULL. */
static inline GstMessage *
wftest_pop (GstBus *bus, GstMessageType type)
{
  return gst_bus_pop_filtered (bus, type);
}

#endif
