/* wfcdemux: a .wfc file (application/x-wfc) -> application/x-wireframe-coded. */
#ifndef GST_WFC_DEMUX_H
#define GST_WFC_DEMUX_H

#include <gst/gst.h>
#include <gst/base/gstadapter.h>
#include "wireframe.h"

G_BEGIN_DECLS

#define GST_TYPE_WFC_DEMUX (gst_wfc_demux_get_type ())
G_DECLARE_FINAL_TYPE (GstWfcDemux, gst_wfc_demux, GST, WFC_DEMUX, GstElement)

struct _GstWfcDemux
{
  GstElement parent;
  GstPad *sinkpad, *srcpad;

  gboolean pull;       /* random access: indexed and seekable */
  GstAdapter *adapter; /* push mode */

  /* the file */
  WfScene *scene;
  gint fps_n, fps_d;
  WfProfile profile;
  guint64 size;     /* bytes (pull mode) */
  guint64 header;   /* bytes of the header */
  GArray *offsets;  /* guint64 byte offset of each record (pull) */
  GArray *lengths;  /* guint32 frame bytes of each record (pull) */
  GByteArray *keys; /* 1 for the I-frames (pull) */
  GArray *bases;    /* guint32 bytes of the basis record before each frame
                       record (segment mode; 0: none) (pull) */
  GstBuffer *basis; /* push mode: the basis unit waiting for its frame */
  gboolean basis_key;

  /* streaming state, under the sink pad's stream lock */
  guint64 next; /* record pushed next */
  GstSegment segment;
  gboolean need_segment;
  gboolean discont;
  gboolean caps_sent;
  guint32 seqnum;
};

GST_ELEMENT_REGISTER_DECLARE (wfcdemux);

G_END_DECLS

#endif
