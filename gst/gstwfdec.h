/* wfdec: application/x-wireframe-coded -> application/x-wireframe. */
#ifndef GST_WF_DEC_H
#define GST_WF_DEC_H

#include <gst/gst.h>
#include "wireframe.h"
#include "wfutil.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_DEC (gst_wf_dec_get_type ())
G_DECLARE_FINAL_TYPE (GstWfDec, gst_wf_dec, GST, WF_DEC, GstElement)

struct _GstWfDec
{
  GstElement parent;
  GstPad *sinkpad, *srcpad;

  /* properties, under the object lock */
  WfConcealment concealment;
  GstClockTime kf_interval;
  WfLimits limits; /* receiver limits (max-* properties) */

  /* statistics, under the object lock */
  guint64 decoded, concealed, corrupt, late;
  guint64 i_frames, p_frames, empty_frames, kf_requests;
  guint64 received;    /* coded frames in */
  guint64 undecodable; /* in, not decoded, concealed in their slot */
  guint64 refused;     /* in, no slot: late + foreign + beyond-limits + stray */
  guint64 foreign, beyond_limits, stray, configs_refused;

  /* streaming state */
  WfScene *scene;
  WfAccessDecoder *dec; /* the decoder of the caps' kind (NULL: no model) */
  WfProfile profile;    /* of the caps */
  gint fps_n, fps_d;
  gsize frame_bytes;
  WfGstOutPool pool;     /* output frames, recycled */
  guint32 model_tag;     /* low 16 bits of the model checksum */
  gboolean caps_refused; /* the last caps were beyond the limits */
  guint limit_warned;    /* refusal kinds posted on the bus (bits) */
  gboolean
      foreign_warned; /* a foreign frame was reported since the last good one */
  GstClockTime
      base_pts; /* origin of the frame grid, moved through the last decoded frame; NONE before the first */
  guint64 n_out;     /* index of the next output frame */
  gint last_number;  /* frame number of the last frame decoded, -1 none */
  gboolean need_key; /* concealing: ask for an I-frame */
  GstClockTime last_request; /* PTS of the last key unit request */
  guint late_run;            /* frames in a row older than the output */
  guint request_count;
  gboolean warned;  /* a corrupt frame was reported since the last good one */
  gboolean discont; /* next output buffer gets DISCONT */
  gboolean
      segment_pending; /* a segment arrived before there were output caps */
  GstSegment segment;
};

GST_ELEMENT_REGISTER_DECLARE (wfdec);

G_END_DECLS

#endif
