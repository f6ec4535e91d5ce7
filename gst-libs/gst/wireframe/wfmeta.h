/* WfGstFrameMeta: what wfdec says about every raw frame it pushes.
 *
 * Every buffer wfdec pushes carries one, and its OFFSET is the frame's
 * number on wfdec's output timeline (0 for the first frame, +1 per frame,
 * concealed ones included; OFFSET_END = OFFSET + 1; it starts again from 0
 * only after a DISCONT buffer that restarts the timeline). */
#ifndef WF_GST_META_H
#define WF_GST_META_H

#include <gst/gst.h>
#include <gst/wireframe/wfgstapi.h>

G_BEGIN_DECLS

/**
 * WfGstFrameMeta:
 * @meta: the parent #GstMeta
 * @concealed: %TRUE when the frame was not decoded at all: it was lost,
 *   corrupt or had no reference, and the decoder's concealment made it
 * @drift: %TRUE when the frame is concealed or was decoded against a state
 *   that concealment made (since a loss and until the next complete
 *   I-frame): it may then differ from the sender's frame by more than the
 *   quantiser's error bound
 * @vertices_concealed: vertices not decoded but concealed (all of them when
 *   @concealed, those of lost slices in a partly received frame, else 0)
 * @coded_number: the frame counter of the coded frame (16 bits, as the
 *   sender's encoder numbered it), -1 for a concealed frame
 */
typedef struct
{
  GstMeta meta;
  gboolean concealed;
  gboolean drift;
  guint vertices_concealed;
  gint coded_number;
} WfGstFrameMeta;

#define WF_GST_FRAME_META_API_TYPE (wf_gst_frame_meta_api_get_type ())
#define WF_GST_FRAME_META_INFO (wf_gst_frame_meta_get_info ())

WF_GST_API GType wf_gst_frame_meta_api_get_type (void);
WF_GST_API const GstMetaInfo *wf_gst_frame_meta_get_info (void);
WF_GST_API WfGstFrameMeta *wf_gst_buffer_add_frame_meta (GstBuffer *buffer,
    gboolean concealed, gboolean drift, guint vertices_concealed,
    gint coded_number);
WF_GST_API WfGstFrameMeta *wf_gst_buffer_get_frame_meta (GstBuffer *buffer);

G_END_DECLS

#endif
