/* wfcompare: measures a decoded stream against its reference. */
#ifndef GST_WF_COMPARE_H
#define GST_WF_COMPARE_H

#include <gst/gst.h>
#include <gst/base/gstaggregator.h>
#include "wireframe.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_COMPARE (gst_wf_compare_get_type ())
G_DECLARE_FINAL_TYPE (GstWfCompare, gst_wf_compare, GST, WF_COMPARE,
    GstAggregator)

struct _GstWfCompare
{
  GstAggregator parent;
  GstAggregatorPad *ref_pad; /* sink_ref: the original frames */
  GstAggregatorPad *dec_pad; /* sink: the decoded frames, passed through */

  /* properties, under the object lock */
  guint max_frames;
  gboolean post_messages;

  /* streaming state */
  GstCaps *dec_caps; /* caps of the decoded stream, for the src pad */
  WfScene *ref_scene, *dec_scene;
  WfMetrics *metrics;
  gsize frame_bytes;
  gint fps_n, fps_d;
  guint64 matched, unmatched;
  gboolean full_warned;
  gboolean summary_posted;
};

GST_ELEMENT_REGISTER_DECLARE (wfcompare);

G_END_DECLS

#endif
