/* rtpwfdepay: RTP (docs/rtp-payload.md) -> application/x-wireframe-coded. */
#ifndef GST_RTP_WF_DEPAY_H
#define GST_RTP_WF_DEPAY_H

#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include "wireframe.h"

G_BEGIN_DECLS

#define GST_TYPE_RTP_WF_DEPAY (gst_rtp_wf_depay_get_type ())
G_DECLARE_FINAL_TYPE (GstRtpWfDepay, gst_rtp_wf_depay, GST, RTP_WF_DEPAY,
    GstRTPBaseDepayload)

struct _GstRtpWfDepay
{
  GstRTPBaseDepayload parent;

  /* properties, under the object lock */
  gboolean request_keyframe;
  GstClockTime kf_interval;
  guint restart_ms;
  guint max_empty_run;
  /* statistics, under the object lock (copied from the receiver) */
  WfRtpReceiverStats stats;
  guint64 kf_requests;
  /* streaming state */
  WfRtpReceiver *rx;
  GstFlowReturn flow; /* of the last push from a receiver event */
  GstCaps *ref_caps;  /* the last reference timestamp seen, or NULL */
  GstClockTime ref_ts, ref_duration;
  guint32 ref_rtptime;
  GstClockTime last_request;
  guint request_count;
  gboolean warned;
};

GST_ELEMENT_REGISTER_DECLARE (rtpwfdepay);

G_END_DECLS

#endif
