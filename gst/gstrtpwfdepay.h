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

  /* statistics, under the object lock */
  guint64 packets, frames, fragments_lost, frames_lost, config_received;
  guint64 bad_packets, duplicates, late, skipped, lost_events, kf_requests;
  guint64 partial_frames, slices_lost;

  /* streaming state */
  WfRtpAssembler *frame_asm, *config_asm;
  WfRtpSliceAssembler *slice_asm;
  guint8 *record;               /* the config record in use, or NULL */
  gsize record_size;
  guint32 crc;                  /* its model's checksum */
  GstClockTime frame_duration;
  gboolean wait_key;            /* joined or model changed: wait for an I-frame */
  gboolean last_valid;          /* last_rtptime/last_pts: the last frame output */
  guint32 last_rtptime;
  GstClockTime last_pts;
  GstClockTime unit_pts;        /* PTS of the first piece (fragment or slice
                                   packet) of the frame in progress */
  gboolean discont;             /* the next output gets DISCONT */
  gboolean gap_pending;         /* a GstRTPPacketLost not yet turned into a GAP */
  GstClockTime gap_ts, gap_duration;
  GstClockTime gap_end;         /* end of the last GAP pushed */
  GstCaps *ref_caps;            /* the last reference timestamp seen, or NULL */
  GstClockTime ref_ts, ref_duration;
  guint32 ref_rtptime;
  GstClockTime last_request;
  guint request_count;
  gboolean warned;
};

GST_ELEMENT_REGISTER_DECLARE (rtpwfdepay);

G_END_DECLS

#endif
