/* Helpers shared by the rtpwfpay / rtpwfdepay tests (test_rtpwf*.c, one
 * executable, gst_rtpwf): coding the grid wave, paying it, depaying it,
 * reading packets and counters, retimed and lost packets. */
#ifndef RTPWFTEST_H
#define RTPWFTEST_H

#include "wfgsttest.h"
#include "wfmeshio.h"
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>

/* A sequence of raw frames: the shared horse-gallop or a synthetic mesh. */
typedef struct
{
  WfScene *scene;
  guint n;
  gsize nf;      /* floats per frame */
  float *frames; /* n * nf */
  const gchar *name;
} Seq;

typedef struct
{
  WfRtpHeader h;
  gsize hsize, size;
  gboolean marker;
  guint32 ts;
  guint16 seq;
} PktInfo;

/* Loads the shared horse-gallop (at most max_frames; FALSE without the
 * data), or makes a synthetic sequence; frees either. */
gboolean seq_horse (Seq *q, guint max_frames);
void seq_synth (Seq *q, WfPattern pattern, guint size, guint n);
void seq_clear (Seq *q);

/* Codes the sequence with wfenc `props`. */
GstBuffer **encode_seq (const Seq *q, const gchar *props, GstCaps **caps);

/* Input frame k shows wave frame motion (k): all frames move; or moving
 * 0..9, frozen 10..24, moving again from 25. */
guint motion_all (guint k);
guint motion_pause (guint k);

/* The receiver's coded caps equal the encoder's but for the informative
 * levels and range, which the config record does not carry. */
gboolean receiver_caps_equal (GstCaps *received, GstCaps *sent);

/* An rtpwfpay harness (with properties `props`, or none) on coded caps. */
GstHarness *pay_harness (GstCaps *coded, const gchar *props);

/* Pays frames [from, to) and appends every packet to pkts. */
void pay_range (GstHarness *h, GstBuffer **f, guint from, guint to,
    GPtrArray *pkts);

/* Pays all frames (and EOS, to flush a pending empty run). */
GPtrArray *pay_all (GstCaps *coded, GstBuffer **f, guint n, const gchar *props,
    GstCaps **rtp_caps);

/* The payload header and RTP fields of a packet (checked to parse). */
PktInfo pkt_info (GstBuffer *b);

/* An rtpwfdepay harness on RTP caps; pushes one packet (a ref, checked
 * GST_FLOW_OK); wftest_pull_all pulls everything that came out. */
GstHarness *depay_harness (GstCaps *rtp_caps);
void push_pkt (GstHarness *h, GstBuffer *p);

/* A counter of the "wf-stats" of `element` in the harness. */
guint64 stat_of (GstHarness *h, const gchar *element, const gchar *field);

/* Checks a depayloaded frame against the coded one: bytes, delta flag, PTS
 * within a nanosecond. */
void assert_same_frame (GstBuffer *got, GstBuffer *want, guint k);

/* A GstRTPPacketLost event as rtpjitterbuffer sends it. */
GstEvent *packet_lost_event (GstClockTime ts, GstClockTime dur);

/* A copy of packet p with its RTP timestamp moved by dts and its PTS set. */
GstBuffer *retime (GstBuffer *p, gint64 dts, GstClockTime pts);

/* A paid stream: the grid wave (side x side vertices a node, two nodes),
 * n frames coded by wfenc key-int-max=key_int (input frame k showing wave
 * frame motion (k)) and paid by rtpwfpay `pay_props` (or none). */
typedef struct
{
  WfScene *scene;
  guint n;
  GstBuffer **f; /* the coded frames */
  GstCaps *coded, *rtp_caps;
  GPtrArray *pkts; /* every packet, EOS flushed */
} Stream;

Stream *stream_new (guint side, guint n, WfTestMotion motion, guint key_int,
    const gchar *pay_props);
void stream_free (Stream *st);

/* The tests of each subject, as one test case each. */
TCase *rtpwf_loss_tcase (void);
TCase *rtpwf_timing_tcase (void);
TCase *rtpwf_slices_tcase (void);

#endif
