/* wftestsrc: synthetic animated wireframe meshes. */
#ifndef GST_WF_TEST_SRC_H
#define GST_WF_TEST_SRC_H

#include <gst/gst.h>
#include <gst/base/gstpushsrc.h>
#include "wireframe.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_TEST_SRC (gst_wf_test_src_get_type ())
G_DECLARE_FINAL_TYPE (GstWfTestSrc, gst_wf_test_src, GST, WF_TEST_SRC,
    GstPushSrc)

struct _GstWfTestSrc
{
  GstPushSrc parent;

  /* properties, under the object lock */
  WfPattern pattern;
  guint size;
  guint seed;

  /* streaming state */
  WfSynth *synth;
  gint fps_n, fps_d;
  guint64 frame; /* number of the next frame */
  gsize frame_bytes;

  /* live pacing, under the object lock: the clock wait in progress, and
   * whether basesrc asked create to return (pause, flush, stop) */
  GstClockID clock_id;
  gboolean unlocked;
};

GST_ELEMENT_REGISTER_DECLARE (wftestsrc);

G_END_DECLS

#endif
