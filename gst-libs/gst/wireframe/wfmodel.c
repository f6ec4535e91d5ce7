/* WfGstModel: a reference-counted WfScene with array accessors. */
#include "wfmodel-private.h"
#include "wfcaps.h"
#include <string.h>

struct _WfGstModel
{
  gint refcount;
  WfScene *scene;
  gboolean frozen;
};

void
wf_gst_model_freeze (WfGstModel *model)
{
  model->frozen = TRUE;
}

G_DEFINE_BOXED_TYPE (WfGstModel, wf_gst_model, wf_gst_model_ref,
    wf_gst_model_unref);

/**
 * wf_gst_model_new_take_scene: (skip)
 * @scene: (transfer full): a scene of the codec core
 *
 * Returns: (transfer full): a model owning @scene
 */
WfGstModel *
wf_gst_model_new_take_scene (struct WfScene *scene)
{
  WfGstModel *model;

  g_return_val_if_fail (scene != NULL, NULL);
  model = g_new0 (WfGstModel, 1);
  model->refcount = 1;
  model->scene = scene;
  return model;
}

/**
 * wf_gst_model_new:
 *
 * Returns: (transfer full): a model without nodes; add them with
 * wf_gst_model_add_node().
 */
WfGstModel *
wf_gst_model_new (void)
{
  WfScene *scene = wf_scene_new ();

  if (!scene)
    g_error ("out of memory");
  return wf_gst_model_new_take_scene (scene);
}

/**
 * wf_gst_model_ref:
 * @model: a model
 *
 * Returns: (transfer full): @model
 */
WfGstModel *
wf_gst_model_ref (WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, NULL);
  g_atomic_int_inc (&model->refcount);
  return model;
}

/**
 * wf_gst_model_unref:
 * @model: (transfer full): a model
 */
void
wf_gst_model_unref (WfGstModel *model)
{
  g_return_if_fail (model != NULL);
  if (g_atomic_int_dec_and_test (&model->refcount)) {
    wf_scene_free (model->scene);
    g_free (model);
  }
}

/**
 * wf_gst_model_add_node:
 * @model: a model
 * @name: (nullable): the node's name (NULL: "node<i>"), at most 63 bytes
 * @positions: (array length=n_positions): reference positions, x y z per vertex
 * @n_positions: length of @positions, 3 times the node's vertex count
 * @faces: (array length=n_faces) (nullable): vertex indices of the faces,
 *   each below the node's vertex count, face after face
 * @n_faces: length of @faces
 * @face_sizes: (array length=n_face_sizes) (nullable): vertices of each
 *   face (at least 3); NULL when every face is a triangle
 * @n_face_sizes: length of @face_sizes (the face count), 0 for triangles
 * @error: return location for a #GError
 *
 * Appends a node (copying the arrays). Its vertices come after those of the
 * nodes added before it in every frame. A model that an info was made from
 * (wf_gst_info_new()) takes no more nodes.
 *
 * Returns: %TRUE, or %FALSE with @error saying what is wrong (an index out
 * of range, a face of fewer than 3 vertices, sizes that do not add up to
 * @n_faces, a non-finite position, a limit of the format exceeded).
 */
gboolean
wf_gst_model_add_node (WfGstModel *model, const gchar *name,
    const gfloat *positions, guint n_positions, const guint32 *faces,
    guint n_faces, const guint32 *face_sizes, guint n_face_sizes,
    GError **error)
{
  guint32 *start = NULL;
  guint num_faces;
  int st;

  g_return_val_if_fail (model != NULL, FALSE);
  if (model->frozen) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FAILED,
        "node %s: the model is described by a WfGstInfo (or caps) already "
        "and cannot take more nodes; build a new model",
        name ? name : "(unnamed)");
    return FALSE;
  }
  if (n_positions == 0 || n_positions % 3 != 0) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
        "node %s: %u positions is not a positive multiple of 3 (x y z per "
        "vertex)",
        name ? name : "(unnamed)", n_positions);
    return FALSE;
  }
  if (face_sizes && n_face_sizes > 0) {
    guint64 sum = 0;
    guint f;

    start = g_new (guint32, n_face_sizes + 1);
    start[0] = 0;
    for (f = 0; f < n_face_sizes; f++) {
      sum += face_sizes[f];
      start[f + 1] = (guint32) MIN (sum, G_MAXUINT32);
    }
    if (sum != n_faces) {
      g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
          "node %s: the face sizes add up to %" G_GUINT64_FORMAT
          " indices but %u were given",
          name ? name : "(unnamed)", sum, n_faces);
      g_free (start);
      return FALSE;
    }
    num_faces = n_face_sizes;
  } else {
    if (n_faces % 3 != 0) {
      g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
          "node %s: %u face indices without face sizes is not a whole "
          "number of triangles",
          name ? name : "(unnamed)", n_faces);
      return FALSE;
    }
    num_faces = n_faces / 3;
  }
  st = wf_scene_add_node (model->scene, name, n_positions / 3, positions,
      num_faces, start, faces);
  g_free (start);
  if (st != WF_OK) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
        "node %s cannot be added: %s (a face index at or above the vertex "
        "count, a face of fewer than 3 vertices, a non-finite position or "
        "more than the format allows)",
        name ? name : "(unnamed)", wf_strerror (st));
    return FALSE;
  }
  return TRUE;
}

/**
 * wf_gst_model_get_n_nodes:
 * @model: a model
 *
 * Returns: the number of nodes
 */
guint
wf_gst_model_get_n_nodes (const WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, 0);
  return model->scene->num_nodes;
}

/**
 * wf_gst_model_get_n_vertices:
 * @model: a model
 *
 * Returns: the vertex count summed over the nodes (a raw frame holds 3
 * floats per vertex)
 */
guint
wf_gst_model_get_n_vertices (const WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, 0);
  return model->scene->num_vertices;
}

/**
 * wf_gst_model_get_checksum:
 * @model: a model
 *
 * Returns: the CRC-32 of the serialised model (the caps' model-crc)
 */
guint32
wf_gst_model_get_checksum (const WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, 0);
  return wf_scene_checksum (model->scene);
}

/**
 * wf_gst_model_find_node:
 * @model: a model
 * @name: a node name
 *
 * Returns: the index of the first node called @name, or -1
 */
gint
wf_gst_model_find_node (const WfGstModel *model, const gchar *name)
{
  guint i;

  g_return_val_if_fail (model != NULL && name != NULL, -1);
  for (i = 0; i < model->scene->num_nodes; i++)
    if (strcmp (model->scene->nodes[i].name, name) == 0)
      return (gint) i;
  return -1;
}

#define CHECK_NODE(model, node, ret)                                \
  G_STMT_START                                                      \
  {                                                                 \
    g_return_val_if_fail ((model) != NULL, ret);                    \
    g_return_val_if_fail ((node) < (model)->scene->num_nodes, ret); \
  }                                                                 \
  G_STMT_END

/**
 * wf_gst_model_get_node_name:
 * @model: a model
 * @node: a node index
 *
 * Returns: (transfer none): the node's name
 */
const gchar *
wf_gst_model_get_node_name (const WfGstModel *model, guint node)
{
  CHECK_NODE (model, node, NULL);
  return model->scene->nodes[node].name;
}

/**
 * wf_gst_model_get_node_offset:
 * @model: a model
 * @node: a node index
 *
 * Returns: the index of the node's first vertex in a frame (in vertices:
 * its x is float 3 * offset)
 */
guint
wf_gst_model_get_node_offset (const WfGstModel *model, guint node)
{
  CHECK_NODE (model, node, 0);
  return wf_scene_node_offset (model->scene, node);
}

/**
 * wf_gst_model_get_node_n_vertices:
 * @model: a model
 * @node: a node index
 *
 * Returns: the node's vertex count
 */
guint
wf_gst_model_get_node_n_vertices (const WfGstModel *model, guint node)
{
  CHECK_NODE (model, node, 0);
  return model->scene->nodes[node].num_vertices;
}

/**
 * wf_gst_model_get_node_positions:
 * @model: a model
 * @node: a node index
 * @n_positions: (out): 3 times the node's vertex count
 *
 * Returns: (array length=n_positions) (transfer none): the node's
 * reference positions, x y z per vertex
 */
const gfloat *
wf_gst_model_get_node_positions (const WfGstModel *model, guint node,
    guint *n_positions)
{
  *n_positions = 0;
  CHECK_NODE (model, node, NULL);
  *n_positions = model->scene->nodes[node].num_vertices * 3;
  return model->scene->nodes[node].positions;
}

/**
 * wf_gst_model_get_node_faces:
 * @model: a model
 * @node: a node index
 * @n_faces: (out): number of indices
 *
 * Returns: (array length=n_faces) (transfer none): the vertex indices of the
 * node's faces (within the node, from 0), face after face; the sizes are in
 * wf_gst_model_get_node_face_sizes()
 */
const guint32 *
wf_gst_model_get_node_faces (const WfGstModel *model, guint node,
    guint *n_faces)
{
  const WfNode *n;

  *n_faces = 0;
  CHECK_NODE (model, node, NULL);
  n = &model->scene->nodes[node];
  *n_faces = n->num_faces ? n->face_start[n->num_faces] : 0;
  return n->face_index;
}

/**
 * wf_gst_model_get_node_face_sizes:
 * @model: a model
 * @node: a node index
 * @n_face_sizes: (out): the node's face count
 *
 * Returns: (array length=n_face_sizes) (transfer full) (nullable): the
 * vertex count of each face (free with g_free)
 */
guint32 *
wf_gst_model_get_node_face_sizes (const WfGstModel *model, guint node,
    guint *n_face_sizes)
{
  const WfNode *n;
  guint32 *sizes;
  guint f;

  *n_face_sizes = 0;
  CHECK_NODE (model, node, NULL);
  n = &model->scene->nodes[node];
  if (n->num_faces == 0)
    return NULL;
  sizes = g_new (guint32, n->num_faces);
  for (f = 0; f < n->num_faces; f++)
    sizes[f] = n->face_start[f + 1] - n->face_start[f];
  *n_face_sizes = n->num_faces;
  return sizes;
}

/**
 * wf_gst_model_to_buffer:
 * @model: a model
 *
 * Returns: (transfer full) (nullable): the serialised model (codec/FORMAT.md
 * "Model"), flagged HEADER, as the caps carry it; NULL when out of memory
 * or the model has no vertices
 */
GstBuffer *
wf_gst_model_to_buffer (const WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, NULL);
  if (model->scene->num_vertices == 0)
    return NULL;
  return wf_gst_model_buffer_new (model->scene);
}

/**
 * wf_gst_model_new_from_buffer:
 * @buffer: a serialised model
 * @error: return location for a #GError
 *
 * Returns: (transfer full) (nullable): the parsed model, or NULL with
 * @error set
 */
WfGstModel *
wf_gst_model_new_from_buffer (GstBuffer *buffer, GError **error)
{
  GstMapInfo map;
  WfScene *scene = NULL;
  int st;

  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  if (!gst_buffer_map (buffer, &map, GST_MAP_READ)) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FAILED,
        "cannot map the model buffer");
    return NULL;
  }
  st = wf_scene_parse (map.data, map.size, &scene);
  gst_buffer_unmap (buffer, &map);
  if (st != WF_OK) {
    g_set_error (error, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT,
        "the model is invalid: %s", wf_strerror (st));
    return NULL;
  }
  return wf_gst_model_new_take_scene (scene);
}

/**
 * wf_gst_model_get_scene: (skip)
 * @model: a model
 *
 * Returns: (transfer none): the core's scene; read-only
 */
const struct WfScene *
wf_gst_model_get_scene (const WfGstModel *model)
{
  g_return_val_if_fail (model != NULL, NULL);
  return model->scene;
}
