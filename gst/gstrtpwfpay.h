/* rtpwfpay: application/x-wireframe-coded -> RTP (docs/rtp-payload.md). */
#ifndef GST_RTP_WF_PAY_H
#define GST_RTP_WF_PAY_H

#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include "wireframe.h"

G_BEGIN_DECLS

/* most empty frames one packet can group */
#define GST_RTP_WF_PAY_MAX_RUN 64

#define GST_TYPE_RTP_WF_PAY (gst_rtp_wf_pay_get_type ())
G_DECLARE_FINAL_TYPE (GstRtpWfPay, gst_rtp_wf_pay, GST, RTP_WF_PAY,
    GstRTPBasePayload)

struct _GstRtpWfPay
{
  GstRTPBasePayload parent;

  /* properties, under the object lock */
  gint config_interval;
  guint max_empty_run;
  guint caps_config_max;
  guint config_min_interval;
  gint fps_n, fps_d; /* of the input, under the object lock */
  GstPadQueryFunction base_src_query;

  /* a key unit was requested (upstream or downstream), under the object lock */
  gboolean config_requested;

  /* statistics, under the object lock */
  guint64 frames, packets, fragmented, sliced, slice_packets;
  guint64 empty_frames, empty_runs;
  guint64 configs_sent, config_packets;

  /* streaming state */
  GstBuffer *config; /* the config record (wf_rtp_config_write) */
  guint32 crc;       /* wf_scene_checksum of its model */
  WfProfile profile; /* of the caps: segment-mode access units or frames */
  gboolean config_pending; /* at the start and when the config changed */
  GstClockTime last_config_pts;
  GstBuffer *run[GST_RTP_WF_PAY_MAX_RUN]; /* empty frames held for a run */
  guint run_len;
  gsize run_bytes;
  gboolean in_run; /* the last packet sent was an empty run */
  WfSlice *slices; /* slices of the frame being sent (grows) */
  gsize slices_cap;
  gboolean warned_slices; /* a slice too large for the MTU was seen */
};

GST_ELEMENT_REGISTER_DECLARE (rtpwfpay);

G_END_DECLS

#endif
