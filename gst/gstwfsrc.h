/* wfsrc: animated wireframes from mesh and animation files. */
#ifndef GST_WF_SRC_H
#define GST_WF_SRC_H

#include <gst/gst.h>
#include <gst/base/gstpushsrc.h>
#include "wireframe.h"
#include "wfmeshio.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_SRC (gst_wf_src_get_type ())
G_DECLARE_FINAL_TYPE (GstWfSrc, gst_wf_src, GST, WF_SRC, GstPushSrc)

struct _GstWfSrc
{
  GstPushSrc parent;

  /* properties, under the object lock */
  gchar *mesh_location;
  gchar *anim_location;
  gboolean loop;
  gint prop_fps_n, prop_fps_d;

  /* streaming state */
  WfScene *scene;
  WfAnim *anim;
  guint32 num_frames;  /* frames of the animation (1 for a still mesh) */
  gint file_n, file_d; /* rate of the file's frames */
  gint fps_n, fps_d;   /* output rate, negotiated */
  guint64 out_frames;  /* output frames of one pass of the animation */
  guint64 frame;       /* number of the next output frame */
  gsize frame_bytes;
  float *scratch; /* the second frame of an interpolation */
};

GST_ELEMENT_REGISTER_DECLARE (wfsrc);

G_END_DECLS

#endif
