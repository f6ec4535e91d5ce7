/* WfGstFrameMeta, registered once per process by libgstwireframe-1.0. */
#include "wfmeta.h"

static gboolean
frame_meta_init (GstMeta *meta, gpointer params, GstBuffer *buffer)
{
  WfGstFrameMeta *m = (WfGstFrameMeta *) meta;

  m->concealed = FALSE;
  m->drift = FALSE;
  m->vertices_concealed = 0;
  m->coded_number = -1;
  return TRUE;
}

static gboolean
frame_meta_transform (GstBuffer *dest, GstMeta *meta, GstBuffer *buffer,
    GQuark type, gpointer data)
{
  WfGstFrameMeta *m = (WfGstFrameMeta *) meta;

  /* a copy of the frame is the same frame; any other transform (a region
   * of the buffer) is not a frame any more */
  if (!GST_META_TRANSFORM_IS_COPY (type))
    return FALSE;
  return wf_gst_buffer_add_frame_meta (dest, m->concealed, m->drift,
             m->vertices_concealed, m->coded_number)
      != NULL;
}

/**
 * wf_gst_frame_meta_api_get_type:
 *
 * Returns: the #GType of the frame meta's API
 */
GType
wf_gst_frame_meta_api_get_type (void)
{
  static gsize type = 0;
  static const gchar *tags[] = { NULL };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("WfGstFrameMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return (GType) type;
}

/**
 * wf_gst_frame_meta_get_info: (skip)
 *
 * Returns: (transfer none): the meta's #GstMetaInfo
 */
const GstMetaInfo *
wf_gst_frame_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  if (g_once_init_enter ((GstMetaInfo **) &info)) {
    const GstMetaInfo *i = gst_meta_register (WF_GST_FRAME_META_API_TYPE,
        "WfGstFrameMeta", sizeof (WfGstFrameMeta), frame_meta_init, NULL,
        frame_meta_transform);
    g_once_init_leave ((GstMetaInfo **) &info, (GstMetaInfo *) i);
  }
  return info;
}

/**
 * wf_gst_buffer_add_frame_meta:
 * @buffer: a raw frame buffer (writable)
 * @concealed: whether the whole frame was concealed
 * @drift: whether it may be off by more than the quantiser's bound
 * @vertices_concealed: vertices concealed instead of decoded
 * @coded_number: the coded frame's counter, -1 when concealed
 *
 * Returns: (transfer none): the meta added to @buffer
 */
WfGstFrameMeta *
wf_gst_buffer_add_frame_meta (GstBuffer *buffer, gboolean concealed,
    gboolean drift, guint vertices_concealed, gint coded_number)
{
  WfGstFrameMeta *m;

  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  m = (WfGstFrameMeta *) gst_buffer_add_meta (buffer, WF_GST_FRAME_META_INFO,
      NULL);
  if (m) {
    m->concealed = concealed;
    m->drift = drift;
    m->vertices_concealed = vertices_concealed;
    m->coded_number = coded_number;
  }
  return m;
}

/**
 * wf_gst_buffer_get_frame_meta:
 * @buffer: a buffer
 *
 * Returns: (transfer none) (nullable): the frame meta of @buffer, or NULL
 * when it has none (every buffer wfdec pushes has one)
 */
WfGstFrameMeta *
wf_gst_buffer_get_frame_meta (GstBuffer *buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (WfGstFrameMeta *) gst_buffer_get_meta (buffer,
      WF_GST_FRAME_META_API_TYPE);
}
