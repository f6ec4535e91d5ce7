/* wfrender: draws raw wireframe frames as anti-aliased video. */
#ifndef GST_WF_RENDER_H
#define GST_WF_RENDER_H

#include <gst/gst.h>
#include <gst/base/gstbasetransform.h>
#include <gst/video/video.h>
#include "wireframe.h"
#include "wfraster.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_RENDER (gst_wf_render_get_type ())
G_DECLARE_FINAL_TYPE (GstWfRender, gst_wf_render, GST, WF_RENDER,
    GstBaseTransform)

struct _GstWfRender
{
  GstBaseTransform parent;

  /* properties, under the object lock */
  gdouble azimuth;
  gdouble elevation;
  gdouble distance;
  gdouble fov;
  gdouble auto_rotate; /* degrees per second of stream time */
  gdouble depth_cue;
  gboolean hidden_lines;
  guint line_color;       /* ARGB */
  guint background_color; /* ARGB */

  /* streaming state */
  WfScene *scene;
  WfRaster *raster;
  GstVideoInfo out_info;
  gsize frame_bytes; /* expected input buffer size */
  gint fps_n, fps_d;
  guint64 frames;  /* frames rendered since start */
  guint64 dropped; /* input buffers of the wrong size */

  /* what the raster currently has, to skip redundant updates */
  gboolean applied;
  gdouble cur_azimuth, cur_elevation, cur_distance, cur_fov, cur_depth_cue;
  guint cur_line, cur_background;
};

GST_ELEMENT_REGISTER_DECLARE (wfrender);

G_END_DECLS

#endif
