/* wfsink: raw wireframe frames to a PC2 file or an OBJ sequence. */
#ifndef GST_WF_SINK_H
#define GST_WF_SINK_H

#include <gst/gst.h>
#include <gst/base/gstbasesink.h>
#include "wireframe.h"
#include "wfmeshio.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_SINK (gst_wf_sink_get_type ())
G_DECLARE_FINAL_TYPE (GstWfSink, gst_wf_sink, GST, WF_SINK, GstBaseSink)

struct _GstWfSink
{
  GstBaseSink parent;

  /* properties, under the object lock */
  gchar *location;

  /* streaming state */
  WfScene *scene;
  WfPc2Writer *pc2;
  WfMddWriter *mdd;
  WfGltfWriter *gltf;
  WfObjSeqWriter *objseq;
  gsize frame_bytes;
  guint64 frames;
};

GST_ELEMENT_REGISTER_DECLARE (wfsink);

G_END_DECLS

#endif
