/* WfGstInfo and WfGstFrame: caps and raw frame buffers for applications. */
#include "wfinfo.h"
#include "wfmeta.h"
#include "wfcaps.h"
#include "wfmodel-private.h"
#include <string.h>

G_DEFINE_BOXED_TYPE (WfGstInfo, wf_gst_info, wf_gst_info_copy,
    wf_gst_info_free);

static void
info_fill (WfGstInfo *info, WfGstModel *model, gint fps_n, gint fps_d)
{
  wf_gst_model_freeze (model);
  info->model = model;
  info->fps_n = fps_n;
  info->fps_d = fps_d;
  info->n_nodes = wf_gst_model_get_n_nodes (model);
  info->n_vertices = wf_gst_model_get_n_vertices (model);
  info->checksum = wf_gst_model_get_checksum (model);
  info->size = (gsize) info->n_vertices * 3 * sizeof (gfloat);
}

/**
 * wf_gst_info_new:
 * @model: a model with at least one vertex
 * @fps_n: frame rate numerator (> 0)
 * @fps_d: frame rate denominator (> 0)
 *
 * Returns: (transfer full): the info of raw frames of @model at
 * @fps_n/@fps_d; it holds a reference to @model
 */
WfGstInfo *
wf_gst_info_new (WfGstModel *model, gint fps_n, gint fps_d)
{
  WfGstInfo *info;

  g_return_val_if_fail (model != NULL, NULL);
  g_return_val_if_fail (wf_gst_model_get_n_vertices (model) > 0, NULL);
  g_return_val_if_fail (fps_n > 0 && fps_d > 0, NULL);
  info = g_new0 (WfGstInfo, 1);
  info_fill (info, wf_gst_model_ref (model), fps_n, fps_d);
  return info;
}

/**
 * wf_gst_info_new_coded:
 * @model: a model with at least one vertex
 * @fps_n: frame rate numerator (> 0)
 * @fps_d: frame rate denominator (> 0)
 * @profile: the coding profile (a WfProfile value)
 *
 * Returns: (transfer full): the info of a coded stream of @model at
 * @fps_n/@fps_d (what a receiver knows of it: wf_gst_info_to_caps() gives
 * coded caps with the profile); it holds a reference to @model
 */
WfGstInfo *
wf_gst_info_new_coded (WfGstModel *model, gint fps_n, gint fps_d, gint profile)
{
  WfGstInfo *info;
  WfProfile known;

  /* a value with a caps name */
  g_return_val_if_fail (wf_gst_profile_from_name (wf_gst_profile_name (
                                                      (WfProfile) profile),
                            &known),
      NULL);
  info = wf_gst_info_new (model, fps_n, fps_d);
  if (info) {
    info->coded = TRUE;
    info->profile = profile;
  }
  return info;
}

/**
 * wf_gst_info_new_from_caps:
 * @caps: fixed application/x-wireframe or application/x-wireframe-coded caps
 * @error: return location for a #GError
 *
 * Parses the caps: framerate and codec_data (the model) are needed, and
 * for coded caps the profile; the fields derived from the model (vertices,
 * nodes, model-crc) may be left out and are checked against it when
 * present. Other fields of coded caps (wfenc's levels and range) are
 * informative and not read.
 *
 * Returns: (transfer full) (nullable): the info, or NULL with @error naming
 * the field that is missing or wrong
 */
WfGstInfo *
wf_gst_info_new_from_caps (const GstCaps *caps, GError **error)
{
  gboolean coded;
  WfScene *scene;
  WfGstInfo *info;
  gchar *msg = NULL;
  gint n = 0, d = 0;
  WfProfile profile = WF_PROFILE_PAPER;

  g_return_val_if_fail (GST_IS_CAPS (caps), NULL);
  coded = gst_caps_get_size (caps) == 1
      && gst_structure_has_name (gst_caps_get_structure (caps, 0),
          WF_CAPS_CODED_NAME);
  if (coded
      && !wf_gst_profile_from_name (
          gst_structure_get_string (gst_caps_get_structure (caps, 0),
              "profile"),
          &profile)) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
        "the caps field 'profile' is missing or not a known profile");
    return NULL;
  }
  scene = wf_gst_caps_parse (caps,
      coded ? WF_CAPS_CODED_NAME : WF_CAPS_RAW_NAME, &n, &d, &msg);
  if (!scene) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT, "%s", msg);
    g_free (msg);
    return NULL;
  }
  info = g_new0 (WfGstInfo, 1);
  info_fill (info, wf_gst_model_new_take_scene (scene), n, d);
  info->coded = coded;
  info->profile = (gint) profile;
  return info;
}

/**
 * wf_gst_info_copy:
 * @info: an info
 *
 * Returns: (transfer full): a copy (sharing the model)
 */
WfGstInfo *
wf_gst_info_copy (const WfGstInfo *info)
{
  WfGstInfo *copy;

  g_return_val_if_fail (info != NULL, NULL);
  copy = g_new0 (WfGstInfo, 1);
  *copy = *info;
  wf_gst_model_ref (copy->model);
  return copy;
}

/**
 * wf_gst_info_free:
 * @info: (transfer full): an info
 */
void
wf_gst_info_free (WfGstInfo *info)
{
  if (!info)
    return;
  wf_gst_model_unref (info->model);
  g_free (info);
}

/**
 * wf_gst_info_to_caps:
 * @info: an info
 *
 * Returns: (transfer full) (nullable): fixed caps: for a raw info
 * application/x-wireframe (framerate, vertices, nodes, model-crc,
 * codec_data), as wfenc and appsrc take them; for a coded info
 * application/x-wireframe-coded with the same fields and the profile, as
 * rtpwfdepay gives them; NULL when out of memory
 */
GstCaps *
wf_gst_info_to_caps (const WfGstInfo *info)
{
  const WfScene *scene;

  g_return_val_if_fail (info != NULL, NULL);
  scene = wf_gst_model_get_scene (info->model);
  if (info->coded)
    return wf_gst_caps_new_coded_stream (scene, info->fps_n, info->fps_d,
        (WfProfile) info->profile);
  return wf_gst_caps_new_raw (scene, info->fps_n, info->fps_d);
}

/**
 * wf_gst_info_new_buffer:
 * @info: an info
 * @positions: (array length=n_positions) (nullable): x y z of every vertex,
 *   node after node; NULL: the model's reference positions
 * @n_positions: 3 * @info->n_vertices (0 with NULL @positions)
 *
 * A new raw frame buffer with a copy of @positions (no timestamps).
 *
 * Returns: (transfer full) (nullable): the buffer, or NULL when
 * @n_positions is not 3 times the vertex count
 */
GstBuffer *
wf_gst_info_new_buffer (const WfGstInfo *info, const gfloat *positions,
    guint n_positions)
{
  GstBuffer *buf;
  GstMapInfo map;

  g_return_val_if_fail (info != NULL, NULL);
  g_return_val_if_fail (!positions
          || (gsize) n_positions * sizeof (gfloat) == info->size,
      NULL);
  buf = gst_buffer_new_allocate (NULL, info->size, NULL);
  if (!buf || !gst_buffer_map (buf, &map, GST_MAP_WRITE)) {
    if (buf)
      gst_buffer_unref (buf);
    return NULL;
  }
  if (positions)
    memcpy (map.data, positions, info->size);
  else
    wf_scene_reference_frame (wf_gst_model_get_scene (info->model),
        (float *) map.data);
  gst_buffer_unmap (buf, &map);
  return buf;
}

/**
 * wf_gst_info_read_positions:
 * @info: an info
 * @buffer: a raw frame of @info
 * @node: a node index, or %WF_GST_ALL_NODES (-1)
 * @n_positions: (out): 3 times the vertices returned
 *
 * Copies the positions of one node (or of all) out of a raw frame.
 *
 * Returns: (array length=n_positions) (transfer full) (nullable): x y z per
 * vertex (free with g_free), or NULL when @buffer is not a frame of @info
 */
gfloat *
wf_gst_info_read_positions (const WfGstInfo *info, GstBuffer *buffer, gint node,
    guint *n_positions)
{
  WfGstFrame frame;
  gfloat *data, *out;
  guint n;

  *n_positions = 0;
  g_return_val_if_fail (info != NULL && GST_IS_BUFFER (buffer), NULL);
  g_return_val_if_fail (node == WF_GST_ALL_NODES
          || (node >= 0 && (guint) node < info->n_nodes),
      NULL);
  if (!wf_gst_frame_map (&frame, info, buffer, GST_MAP_READ))
    return NULL;
  if (node == WF_GST_ALL_NODES) {
    data = frame.positions;
    n = info->n_vertices;
  } else {
    data = wf_gst_frame_node (&frame, (guint) node, &n);
  }
  out = g_memdup2 (data, (gsize) n * 3 * sizeof (gfloat));
  wf_gst_frame_unmap (&frame);
  *n_positions = n * 3;
  return out;
}

/**
 * wf_gst_frame_map: (skip)
 * @frame: (out caller-allocates): the frame to fill in
 * @info: the stream's info
 * @buffer: a raw frame buffer
 * @flags: GST_MAP_READ and/or GST_MAP_WRITE
 *
 * Maps @buffer and fills in @frame: the positions, the frame number
 * (OFFSET) and the concealed mark of its #WfGstFrameMeta.
 *
 * Returns: %TRUE, or %FALSE when the buffer cannot be mapped or its size is
 * not @info->size (a frame of another model)
 */
gboolean
wf_gst_frame_map (WfGstFrame *frame, const WfGstInfo *info, GstBuffer *buffer,
    GstMapFlags flags)
{
  WfGstFrameMeta *meta;

  g_return_val_if_fail (frame != NULL && info != NULL, FALSE);
  g_return_val_if_fail (GST_IS_BUFFER (buffer), FALSE);
  memset (frame, 0, sizeof (*frame));
  if (gst_buffer_get_size (buffer) != info->size)
    return FALSE;
  if (!gst_buffer_map (buffer, &frame->map, flags))
    return FALSE;
  frame->info = info;
  frame->buffer = buffer;
  frame->positions = (gfloat *) frame->map.data;
  frame->number = GST_BUFFER_OFFSET (buffer);
  meta = wf_gst_buffer_get_frame_meta (buffer);
  if (meta) {
    frame->concealed = meta->concealed;
    frame->vertices_concealed = meta->vertices_concealed;
  }
  return TRUE;
}

/**
 * wf_gst_frame_node: (skip)
 * @frame: a mapped frame
 * @node: a node index
 * @n_vertices: (out) (optional): the node's vertex count
 *
 * Returns: the x y z of the node's first vertex, its others following
 */
gfloat *
wf_gst_frame_node (WfGstFrame *frame, guint node, guint *n_vertices)
{
  g_return_val_if_fail (frame != NULL && frame->positions != NULL, NULL);
  g_return_val_if_fail (node < frame->info->n_nodes, NULL);
  if (n_vertices)
    *n_vertices = wf_gst_model_get_node_n_vertices (frame->info->model, node);
  return frame->positions
      + (gsize) 3 * wf_gst_model_get_node_offset (frame->info->model, node);
}

/**
 * wf_gst_frame_unmap: (skip)
 * @frame: a mapped frame
 */
void
wf_gst_frame_unmap (WfGstFrame *frame)
{
  g_return_if_fail (frame != NULL);
  if (frame->buffer)
    gst_buffer_unmap (frame->buffer, &frame->map);
  memset (frame, 0, sizeof (*frame));
}
