/* Shared helpers of the wireframe element tests (gst-check). */
#ifndef WFGSTTEST_H
#define WFGSTTEST_H

#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <math.h>
#include <string.h>

#include "wireframe.h"
#include "wfcaps.h"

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
        idx[f++] = a; idx[f++] = b; idx[f++] = c;
        idx[f++] = b; idx[f++] = d; idx[f++] = c;
      }
    fail_unless_equals_int (wf_scene_add_node (scene, node ? "right" : "left",
            n, pos, faces, NULL, idx), WF_OK);
  }
  g_free (pos);
  g_free (idx);
  return scene;
}

/* Frame k of a smooth wave over the grid scene (small motion: no clipping
 * of the default quantiser range). */
static inline void
wftest_grid_frame (const WfScene * scene, guint k, float *frame)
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
wftest_frame_buffer (const WfScene * scene, guint k)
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

/* Attaches a bus to the harnessed element so its messages can be read. */
static inline GstBus *
wftest_attach_bus (GstHarness * h)
{
  GstBus *bus = gst_bus_new ();

  gst_element_set_bus (h->element, bus);
  return bus;
}

/* Pops the first message of `type` on the bus, or NULL. */
static inline GstMessage *
wftest_pop (GstBus * bus, GstMessageType type)
{
  return gst_bus_pop_filtered (bus, type);
}

#endif
