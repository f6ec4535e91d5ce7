/* WfGstModel: the reference mesh of a stream (node names, reference
 * positions, faces), built from plain arrays and read back the same way.
 *
 * It is what travels in the caps as codec_data: a sender builds one and
 * makes caps from it (wf_gst_info_new + wf_gst_info_to_caps), a receiver
 * gets it from the caps (wf_gst_info_new_from_caps) and reads the topology
 * back to render with its own code. Reference-counted boxed type; a model
 * is not changed once it is in an info or caps. */
#ifndef WF_GST_MODEL_H
#define WF_GST_MODEL_H

#include <gst/gst.h>
#include <gst/wireframe/wfgstapi.h>

G_BEGIN_DECLS

typedef struct _WfGstModel WfGstModel;

#define WF_GST_TYPE_MODEL (wf_gst_model_get_type ())
WF_GST_API GType wf_gst_model_get_type (void);

WF_GST_API WfGstModel *wf_gst_model_new (void);
WF_GST_API WfGstModel *wf_gst_model_ref (WfGstModel *model);
WF_GST_API void wf_gst_model_unref (WfGstModel *model);

WF_GST_API gboolean wf_gst_model_add_node (WfGstModel *model, const gchar *name,
    const gfloat *positions, guint n_positions, const guint32 *faces,
    guint n_faces, const guint32 *face_sizes, guint n_face_sizes,
    GError **error);

WF_GST_API guint wf_gst_model_get_n_nodes (const WfGstModel *model);
WF_GST_API guint wf_gst_model_get_n_vertices (const WfGstModel *model);
WF_GST_API guint32 wf_gst_model_get_checksum (const WfGstModel *model);
WF_GST_API gint wf_gst_model_find_node (const WfGstModel *model,
    const gchar *name);
WF_GST_API const gchar *wf_gst_model_get_node_name (const WfGstModel *model,
    guint node);
WF_GST_API guint wf_gst_model_get_node_offset (const WfGstModel *model,
    guint node);
WF_GST_API guint wf_gst_model_get_node_n_vertices (const WfGstModel *model,
    guint node);
WF_GST_API const gfloat *
wf_gst_model_get_node_positions (const WfGstModel *model, guint node,
    guint *n_positions);
WF_GST_API const guint32 *wf_gst_model_get_node_faces (const WfGstModel *model,
    guint node, guint *n_faces);
WF_GST_API guint32 *wf_gst_model_get_node_face_sizes (const WfGstModel *model,
    guint node, guint *n_face_sizes);

WF_GST_API GstBuffer *wf_gst_model_to_buffer (const WfGstModel *model);
WF_GST_API WfGstModel *wf_gst_model_new_from_buffer (GstBuffer *buffer,
    GError **error);

/* The core's scene, for C code that uses <wireframe.h> directly. */
struct WfScene;
WF_GST_API const struct WfScene *wf_gst_model_get_scene (
    const WfGstModel *model);
WF_GST_API WfGstModel *wf_gst_model_new_take_scene (struct WfScene *scene);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (WfGstModel, wf_gst_model_unref)

G_END_DECLS

#endif
