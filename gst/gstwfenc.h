/* wfenc: application/x-wireframe -> application/x-wireframe-coded. */
#ifndef GST_WF_ENC_H
#define GST_WF_ENC_H

#include <gst/gst.h>
#include "wireframe.h"
#include "wfutil.h"

G_BEGIN_DECLS

#define GST_TYPE_WF_ENC (gst_wf_enc_get_type ())
G_DECLARE_FINAL_TYPE (GstWfEnc, gst_wf_enc, GST, WF_ENC, GstElement)

struct _GstWfEnc
{
  GstElement parent;
  GstPad *sinkpad, *srcpad;

  /* properties, under the object lock */
  guint levels;
  guint key_int_max;
  WfProfile profile;
  WfRangeMode range;
  gfloat range_limit;
  guint max_slice_size;
  guint64 clipped; /* samples clipped so far (read-only) */
  gfloat max_error;

  /* pending force-key-unit request, under the object lock */
  gboolean fku_pending;
  gboolean fku_all_headers;
  guint fku_count;

  /* streaming state */
  WfScene *scene;
  WfEncoder *enc;
  gint fps_n, fps_d;
  gsize frame_bytes;
  gsize bound;
  WfGstOutPool pool;     /* output buffers, recycled */
  gboolean caps_pending; /* levels changed: new caps before the I-frame */
  gboolean clip_warned;  /* the clipping warning was posted */
  gfloat cur_max_error;  /* max-error the encoder was last given */
  guint bitrate;         /* kbit/s, 0 = off (property) */
  WfRateControl *rate;   /* bitrate > 0 with profile lowdelay */
  guint cur_bitrate;     /* bitrate the controller was last given */
  WfProfile cur_profile; /* profile of the encoder */
  gboolean rate_warned;  /* the bitrate-without-lowdelay warning was posted */
  GstSegment segment;

  /* profile=segment (WfSegmentEncoder instead of WfEncoder) */
  guint segment_frames;       /* property: frames per segment, 0 = 1 s */
  WfSegmentEncoder *seg;      /* the segment encoder, or NULL */
  guint seg_frames;           /* frames per segment in use */
  WfSegmentParams seg_params; /* its parameters */
  gsize seg_cap;              /* size of the pool's buffers (grows) */
  /* timestamps of the frames held, in order */
  struct
  {
    GstClockTime pts, dts, duration;
    guint64 offset, offset_end;
    gboolean discont;
  } seg_ts[WF_SEGMENT_MAX_FRAMES];
  guint seg_ts_head, seg_ts_len; /* ring of the frames held and coded */
  gboolean seg_fku;              /* a key unit was asked for: the event
                                    goes out before the next key unit */
  gboolean seg_fku_all_headers;
  guint seg_fku_count;
};

GST_ELEMENT_REGISTER_DECLARE (wfenc);

G_END_DECLS

#endif
