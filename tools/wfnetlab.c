/*
 * wfnetlab: network experiments on the wireframe RTP stack.
 *
 * Each session is a sender pipeline and a receiver pipeline in this process,
 * talking RTP and RTCP over UDP on 127.0.0.1 through two rtpbins (the
 * talking head: wftestsrc ! wfenc ! rtpwfpay; optionally audio ticks in L16
 * from the same rtpbin, so one CNAME). The pipelines are the recipes of
 * pipelines/sender.sh and receiver.sh (pipelines/NAME.pipeline, tools/recipe.h)
 * with this session's settings. On the receiver's mesh RTP path: optional
 * SRTP, netsim delay/jitter, Gilbert loss (gilbertloss) or a timed burst
 * drop. The receiver decodes with rtpwfdepay ! wfdec; every decoded frame in
 * the measuring window goes, stamped with its sender frame, to a wfcompare
 * against wftestsrc (the synthetic head is a pure function of its seed).
 *
 *   wfnetlab run [options]    one session: decoded/concealed frames, mean
 *                             PSNR, recovery times after losses, and with
 *                             --audio the lip-sync figures
 *   wfnetlab table [options]  the loss experiment: mean PSNR at 0/5/10/20%
 *                             Gilbert loss for I-frames never/every 30/every
 *                             8, with and without keyframe requests and FEC,
 *                             several loss seeds per cell (mean +- sd)
 *
 * (Running a gst-launch style pipeline that ends cleanly is tools/wfplay.)
 * Exit status 0 when every --expect-* holds, 1 otherwise, 2 on usage or
 * setup errors. docs/streaming.md explains the figures.
 */
#include <gst/gst.h>
#include <gst/app/gstappsrc.h>
#include <gst/rtp/rtp.h>

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "lipsync.h"
#include "onsets.h"
#include "recipe.h"
#include "wireframe.h"

#define FPS 30
#define MESH_PT 96
#define AUDIO_PT 97
#define RTX_PT 99
#define FEC_PT 122
/* fixed SSRCs of the mesh stream and its retransmissions (the ssrc-map of
 * rtprtxsend and rtprtxreceive) */
#define MESH_SSRC 1111
#define RTX_SSRC 1112
/* how long the sender keeps packets for retransmission (the rtx-time
 * fmtp), ms */
#define RTX_TIME 1000
/* receiver RTCP bandwidth with RTX: with ~100-byte reports, two members,
 * about one regular report every 40 ms (receiver_recipe) */
#define RTX_RTCP_BW 40000
#define AUDIO_RATE 48000
#define MAX_ONSETS LIPSYNC_MAX_ONSETS
#define RING 256
#define MAX_RECOVERIES 64

typedef struct
{
  GstClockTime pts;
  guint64 ntp;
} NtpEntry;

typedef struct
{
  /* configuration */
  guint port; /* mesh RTP; +1 RTCP, +2/+3 audio, +5/+7 RTCP back */
  const gchar *pay, *depay, *encoding;
  guint key_int;
  gboolean pli;
  guint fec; /* ULP FEC percentage, 0 = off */
  gboolean rtx;
  const gchar *key_tx, *key_rx; /* SRTP master keys (60 hex digits) */
  gdouble loss, burst;          /* Gilbert loss on the mesh RTP path, percent */
  guint64 seed;
  gdouble drop_at, drop_ms; /* a timed burst: every mesh packet in it dropped */
  gdouble join_at;          /* the receiver hears nothing before (s) */
  gdouble e2e_mean, e2e_max;   /* sender capture -> receiver render, ms */
  GstClockTime rx_latency;     /* the receiver pipeline's latency */
  GstClockTime join_first;     /* running time of the first decoded frame */
  guint delay_ms, jitter_ms;   /* netsim on the mesh RTP path */
  guint adelay_ms, ajitter_ms; /* netsim on the audio RTP path */
  gboolean audio;
  gdouble seconds;
  guint latency;
  gchar label[64];

  /* pipelines */
  GstElement *tx, *rx, *fecdec;
  GstElement *rtxsend, *rtxrecv, *jbuf; /* RTX elements, mesh jitterbuffer */
  /* their counters, read before the receiver stops (a state change to NULL
   * resets some) */
  guint64 jb_lost, jb_rtx, jb_rtx_ok;
  guint rtx_requests, rtx_packets, rtx_assoc;
  gboolean failed;
  gchar *error;
  GstClockTime t0_mesh, t0_audio; /* sender PTS of frame 0 and sample 0 */
  gdouble tx_tick;                /* sender PTS of the first tick onset, s */
  TickDetector tx_ticks;

  /* reference */
  WfSynth *synth;
  const WfScene *scene;
  guint32 max_frames;
  LipNodes lips;

  /* PSNR: appsrc ! wfcompare, wftestsrc as the reference */
  GstElement *cmp, *cmp_src;
  gboolean cmp_caps;
  gdouble psnr; /* its mean PSNR, NAN when none */

  /* mesh receive state (the mesh streaming thread only) */
  NtpEntry mring[RING];
  guint mring_n;
  gint64 in_k, k_base; /* last coded frame's sender index */
  guint32 last_number;
  gboolean have_number, in_key;
  GstClockTime in_pts;
  GstSegment mseg;
  guint64 decoded, concealed, i_frames, received_frames;
  gdouble snap_sum, snap_max; /* decoded PTS - coded PTS, ms */
  gint64 first_k, last_k;
  GstClockTime impaired_since;
  gboolean impaired;
  gdouble recovery_ms[MAX_RECOVERIES];
  guint recoveries, unrecovered;
  gdouble *gap;                 /* lip gap per sender frame index */
  gdouble *ntp_m, *rt_m, *rt_c; /* per sender frame index, NAN unknown */
  guint8 *clean;                /* frame decoded from a received frame */
  GstClockTime drop_start;
  guint64 dropped;

  /* audio receive state (the audio streaming thread only) */
  NtpEntry aring[RING];
  guint aring_n;
  GstSegment aseg;
  TickDetector rx_ticks;
  gdouble tick_ntp[MAX_ONSETS], tick_rt[MAX_ONSETS];
  guint ticks;
} Session;

/* ------------------------------------------------------------ options */

static gchar *opt_pay = NULL, *opt_depay = NULL, *opt_encoding = NULL;
static gint opt_key_int = 0, opt_fec = 0, opt_latency = 200, opt_port = 0;
static gboolean opt_pli = FALSE, opt_rtx = FALSE, opt_audio = FALSE;
static gboolean opt_live = FALSE, opt_live_audio = FALSE;
static gchar *opt_key_tx = NULL, *opt_key_rx = NULL;
static gdouble opt_loss = 0, opt_burst = 3, opt_seconds = 6;
static gint64 opt_seed = 1;
static gdouble opt_drop_at = 0, opt_drop_ms = 0, opt_join_at = 0;
static gchar *opt_buffer_mode = (gchar *) "slave";
static gint opt_delay = 0, opt_jitter = 0, opt_adelay = 0, opt_ajitter = 0;
static gint64 opt_min_decoded = -1, opt_max_decoded = -1;
static gdouble opt_max_join = -1, opt_max_sync_steady = -1;
static gdouble opt_max_recovery = -1, opt_min_psnr = -1, opt_max_sync = -1;
static gboolean opt_csv = FALSE, opt_expect_fec = FALSE, opt_expect_rtx = FALSE;
static gboolean opt_expect_pts = FALSE;
static gint opt_parallel = 8, opt_seeds = 5;
static gchar *opt_losses = NULL;

/* ------------------------------------------------------------ helpers */

static gboolean
ports_free (guint base)
{
  static const guint offs[] = { 0, 1, 2, 3, 5, 7 };
  gboolean ok = TRUE;

  for (guint i = 0; i < G_N_ELEMENTS (offs) && ok; i++) {
    int fd = socket (AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in a;

    memset (&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons ((uint16_t) (base + offs[i]));
    a.sin_addr.s_addr = htonl (INADDR_LOOPBACK);
    ok = fd >= 0 && bind (fd, (struct sockaddr *) &a, sizeof a) == 0;
    if (fd >= 0)
      close (fd);
  }
  return ok;
}

/* A base port with the 8 ports after it free on 127.0.0.1. */
static guint
pick_ports (void)
{
  static guint next = 0;

  if (next == 0)
    next = 20000 + 10 * (guint) g_random_int_range (0, 3000);
  for (guint tries = 0; tries < 500; tries++) {
    guint base = next;

    next += 10;
    if (next > 60000)
      next = 20000;
    if (ports_free (base))
      return base;
  }
  return 0;
}

static void
ring_put (NtpEntry *ring, guint *n, GstClockTime pts, guint64 ntp)
{
  ring[*n % RING].pts = pts;
  ring[*n % RING].ntp = ntp;
  (*n)++;
}

/* NTP of the RTP packet with this PTS (the depayloaders keep the PTS of the
 * packets), or 0. */
static guint64
ring_get (const NtpEntry *ring, guint n, GstClockTime pts)
{
  for (guint i = 0; i < MIN (n, RING); i++) {
    const NtpEntry *e = &ring[(n - 1 - i) % RING];

    if (e->pts == pts)
      return e->ntp;
  }
  return 0;
}

static guint64
buffer_ntp (GstBuffer *buf)
{
  static GstCaps *ntp_caps = NULL;
  GstReferenceTimestampMeta *m;

  if (g_once_init_enter (&ntp_caps))
    g_once_init_leave (&ntp_caps,
        gst_caps_new_empty_simple ("timestamp/x-ntp"));
  m = gst_buffer_get_reference_timestamp_meta (buf, ntp_caps);
  return m ? m->timestamp : 0;
}

/* ------------------------------------------------------------- probes */

static GstPadProbeReturn
on_mesh_rtp (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  guint64 ntp = buffer_ntp (buf);

  if (ntp)
    ring_put (s->mring, &s->mring_n, GST_BUFFER_PTS (buf), ntp);
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
on_audio_rtp (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  guint64 ntp = buffer_ntp (buf);

  if (ntp)
    ring_put (s->aring, &s->aring_n, GST_BUFFER_PTS (buf), ntp);
  return GST_PAD_PROBE_OK;
}

/* Coded frames going into wfdec: the sender's frame index from the frame
 * counter, its NTP time from the RTP packets. */
static GstPadProbeReturn
on_coded (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  GstMapInfo map;
  WfFrameType type;
  guint32 number;
  guint64 ntp;

  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  if (wf_frame_peek (map.data, map.size, &type, &number) == WF_OK) {
    if (!s->have_number) {
      s->k_base = 0;
      s->in_k = number;
    } else {
      s->in_k += (gint16) (guint16) (number - s->last_number);
    }
    s->have_number = TRUE;
    s->last_number = number;
    s->in_key = type == WF_FRAME_I;
    s->in_pts = GST_BUFFER_PTS (buf);
    s->received_frames++;
    ntp = ring_get (s->mring, s->mring_n, s->in_pts);
    if (s->in_k >= 0 && s->in_k < s->max_frames && ntp)
      s->ntp_m[s->in_k] = (gdouble) ntp / GST_SECOND;
    if (s->in_k >= 0 && s->in_k < s->max_frames)
      s->rt_c[s->in_k] = (gdouble) gst_segment_to_running_time (&s->mseg,
                             GST_FORMAT_TIME, s->in_pts)
          / GST_SECOND;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

static GstClockTime rx_now (Session *s);

/* The synth frame of the first mesh frame sent: 0, except for a live
 * wftestsrc started after running time 0, which starts at the frame of the
 * running time. */
static guint64
synth_k0 (const Session *s)
{
  if (!opt_live || !GST_CLOCK_TIME_IS_VALID (s->t0_mesh))
    return 0;
  return gst_util_uint64_scale_round (s->t0_mesh, FPS, GST_SECOND);
}

static GstPadProbeReturn
on_decoded (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf;
  GstMapInfo map;
  gint64 k;
  gboolean from_input;

  if (info->type & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);

    if (GST_EVENT_TYPE (ev) == GST_EVENT_SEGMENT)
      gst_event_copy_segment (ev, &s->mseg);
    return GST_PAD_PROBE_OK;
  }
  buf = GST_PAD_PROBE_INFO_BUFFER (info);
  if (!s->have_number || !GST_CLOCK_TIME_IS_VALID (GST_BUFFER_PTS (buf))
      || !GST_CLOCK_TIME_IS_VALID (s->in_pts))
    return GST_PAD_PROBE_OK;
  /* decoded frames keep their input's PTS, concealed ones sit on the frame
   * grid after them: the offset from the last coded input in frame
   * intervals gives the sender's index */
  k = s->in_k
      + (gint64) llround (((gdouble) GST_BUFFER_PTS (buf) - (gdouble) s->in_pts)
          * FPS / GST_SECOND);
  from_input = k == s->in_k;
  if (k < 0 || k >= s->max_frames || k <= s->last_k)
    return GST_PAD_PROBE_OK;
  if (s->first_k < 0)
    s->first_k = k;
  s->last_k = k;
  if (from_input && !GST_CLOCK_TIME_IS_VALID (s->join_first))
    s->join_first = rx_now (s);
  if (from_input) {
    gdouble d = ((gdouble) GST_BUFFER_PTS (buf) - (gdouble) s->in_pts)
        / GST_MSECOND;
    s->snap_sum += d;
    s->snap_max = MAX (s->snap_max, fabs (d));
    s->decoded++;
    if (s->in_key)
      s->i_frames++;
  } else {
    s->concealed++;
  }

  /* recovery: from the first frame not decoded from its own data to the
   * first I-frame decoded after it */
  if (!from_input && !s->impaired) {
    s->impaired = TRUE;
    s->impaired_since = GST_BUFFER_PTS (buf);
  } else if (from_input && s->in_key && s->impaired) {
    s->impaired = FALSE;
    if (s->recoveries < MAX_RECOVERIES)
      s->recovery_ms[s->recoveries++] = (gdouble) (GST_BUFFER_PTS (buf)
                                            - s->impaired_since)
          / GST_MSECOND;
  }

  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  if (map.size == 12u * s->scene->num_vertices) {
    const float *f = (const float *) map.data;

    /* PSNR over the same window of sender frames in every session, half a
     * second in from both ends, so that runs compare: the frame goes to
     * wfcompare with the PTS of its original in wftestsrc */
    if (k >= FPS / 2 && k < (gint64) (s->seconds * FPS) - FPS / 2) {
      GstBuffer *copy = gst_buffer_copy_deep (buf);

      if (!s->cmp_caps) {
        GstCaps *caps = gst_pad_get_current_caps (pad);

        gst_app_src_set_caps (GST_APP_SRC (s->cmp_src), caps);
        if (caps)
          gst_caps_unref (caps);
        s->cmp_caps = TRUE;
      }
      GST_BUFFER_PTS (copy) = gst_util_uint64_scale ((guint64) k + synth_k0 (s),
          GST_SECOND, FPS);
      GST_BUFFER_DTS (copy) = GST_CLOCK_TIME_NONE;
      GST_BUFFER_DURATION (copy) = gst_util_uint64_scale (1, GST_SECOND, FPS);
      gst_app_src_push_buffer (GST_APP_SRC (s->cmp_src), copy);
    }
    s->gap[k] = lip_gap (&s->lips, f);
    s->clean[k] = from_input && !s->impaired;
    s->rt_m[k] = (gdouble) gst_segment_to_running_time (&s->mseg,
                     GST_FORMAT_TIME, GST_BUFFER_PTS (buf))
        / GST_SECOND;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

/* Decoded audio (S16LE mono): the tick onsets, on the sender's NTP time
 * and the receiver's running time. */
static GstPadProbeReturn
on_audio (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf;
  GstMapInfo map;
  guint64 ntp;
  gdouble at[8];
  guint n;

  if (info->type & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);

    if (GST_EVENT_TYPE (ev) == GST_EVENT_SEGMENT)
      gst_event_copy_segment (ev, &s->aseg);
    return GST_PAD_PROBE_OK;
  }
  buf = GST_PAD_PROBE_INFO_BUFFER (info);
  if (!GST_CLOCK_TIME_IS_VALID (GST_BUFFER_PTS (buf))
      || !gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  ntp = ring_get (s->aring, s->aring_n, GST_BUFFER_PTS (buf));
  n = tick_detector_feed (&s->rx_ticks, (const gint16 *) map.data, map.size / 2,
      at, G_N_ELEMENTS (at));
  for (guint i = 0; i < n && ntp && s->ticks < MAX_ONSETS; i++) {
    s->tick_ntp[s->ticks] = (gdouble) ntp / GST_SECOND + at[i];
    s->tick_rt[s->ticks] = (gdouble) gst_segment_to_running_time (&s->aseg,
                               GST_FORMAT_TIME, GST_BUFFER_PTS (buf))
            / GST_SECOND
        + at[i];
    s->ticks++;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

/* The sender's audio: where the first tick after silence really starts
 * (s of running time), to place the tick grid against the mesh frames. */
static GstPadProbeReturn
on_sender_audio (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  GstMapInfo map;
  gdouble at;

  if (!isnan (s->tx_tick) || !gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  if (tick_detector_feed (&s->tx_ticks, (const gint16 *) map.data, map.size / 2,
          &at, 1))
    s->tx_tick = (gdouble) GST_BUFFER_PTS (buf) / GST_SECOND + at;
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
on_sender_first (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  GstClockTime *t0 = data;

  *t0 = GST_BUFFER_PTS (GST_PAD_PROBE_INFO_BUFFER (info));
  return GST_PAD_PROBE_REMOVE;
}

/* A timed burst: drops every mesh packet whose arrival (running time) lies
 * in [drop_at, drop_at + drop_ms). */
static GstPadProbeReturn
on_drop (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstClockTime now, base;
  GstClock *clock = gst_element_get_clock (s->rx);

  if (!clock)
    return GST_PAD_PROBE_OK;
  now = gst_clock_get_time (clock);
  gst_object_unref (clock);
  base = gst_element_get_base_time (s->rx);
  if (now < base)
    return GST_PAD_PROBE_OK;
  now -= base;
  if (now >= (GstClockTime) (s->drop_at * GST_SECOND)
      && now
          < (GstClockTime) ((s->drop_at + s->drop_ms / 1000.0) * GST_SECOND)) {
    s->dropped++;
    return GST_PAD_PROBE_DROP;
  }
  return GST_PAD_PROBE_OK;
}

/* The receiver's running time now, or NONE. */
static GstClockTime
rx_now (Session *s)
{
  GstClock *clock = gst_element_get_clock (s->rx);
  GstClockTime now, base;

  if (!clock)
    return GST_CLOCK_TIME_NONE;
  now = gst_clock_get_time (clock);
  gst_object_unref (clock);
  base = gst_element_get_base_time (s->rx);
  return now < base ? GST_CLOCK_TIME_NONE : now - base;
}

/* The end of an emulated path: netsim delays a packet but keeps the
 * timestamps udpsrc gave it when it came off the socket, so the
 * jitterbuffer would see every packet arrive on time, without the delay or
 * the jitter. The packet is stamped again with the running time it leaves
 * netsim at, as udpsrc would have stamped it at the end of a real path. */
static GstPadProbeReturn
on_path_end (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  GstClockTime now = rx_now (data);
  GstBuffer *buf;

  if (!GST_CLOCK_TIME_IS_VALID (now))
    return GST_PAD_PROBE_OK;
  buf = gst_buffer_make_writable (GST_PAD_PROBE_INFO_BUFFER (info));
  GST_BUFFER_PTS (buf) = now;
  GST_BUFFER_DTS (buf) = now;
  GST_PAD_PROBE_INFO_DATA (info) = buf;
  return GST_PAD_PROBE_OK;
}

/* A late join: nothing reaches the receiver before join_at. */
static GstPadProbeReturn
on_join (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Session *s = data;
  GstClockTime now = rx_now (s);

  if (!GST_CLOCK_TIME_IS_VALID (now)
      || now < (GstClockTime) (s->join_at * GST_SECOND))
    return GST_PAD_PROBE_DROP;
  return GST_PAD_PROBE_REMOVE;
}

/* ------------------------------------------------------ rtpbin signals */

static GstCaps *
pt_caps (guint pt)
{
  switch (pt) {
    case MESH_PT:
      return gst_caps_new_simple ("application/x-rtp", "media", G_TYPE_STRING,
          "application", "clock-rate", G_TYPE_INT, 90000, "encoding-name",
          G_TYPE_STRING, opt_encoding ? opt_encoding : WF_RTP_ENCODING_NAME,
          NULL);
    case RTX_PT:
      return gst_caps_new_simple ("application/x-rtp", "media", G_TYPE_STRING,
          "application", "clock-rate", G_TYPE_INT, 90000, "encoding-name",
          G_TYPE_STRING, "RTX", "apt", G_TYPE_INT, MESH_PT, "rtx-time",
          G_TYPE_INT, RTX_TIME, NULL);
    case FEC_PT:
      return gst_caps_new_simple ("application/x-rtp", "media", G_TYPE_STRING,
          "application", "clock-rate", G_TYPE_INT, 90000, "encoding-name",
          G_TYPE_STRING, "ULPFEC", NULL);
    case AUDIO_PT:
      return gst_caps_new_simple ("application/x-rtp", "media", G_TYPE_STRING,
          "audio", "clock-rate", G_TYPE_INT, AUDIO_RATE, "encoding-name",
          G_TYPE_STRING, "L16", "channels", G_TYPE_INT, 1, NULL);
    default:
      return NULL;
  }
}

static GstCaps *
on_request_pt_map (GstElement *rtpbin, guint session, guint pt, gpointer data)
{
  Session *s = data;
  GstCaps *caps = pt_caps (pt);

  if (caps && session == 0 && pt != AUDIO_PT) {
    if (s->pli)
      gst_caps_set_simple (caps, "rtcp-fb-nack-pli", G_TYPE_BOOLEAN, TRUE,
          NULL);
    if (s->rtx)
      gst_caps_set_simple (caps, "rtcp-fb-nack", G_TYPE_BOOLEAN, TRUE, NULL);
  }
  return caps;
}

static GstElement *
rtx_bin (const gchar *factory, GstElement **keep)
{
  GstElement *bin = gst_bin_new (NULL);
  GstElement *rtx = gst_element_factory_make (factory, NULL);
  GstStructure *map;
  GstPad *pad;

  if (!rtx) {
    gst_object_unref (bin);
    return NULL;
  }
  map = gst_structure_new ("application/x-rtp-pt-map", G_STRINGIFY (MESH_PT),
      G_TYPE_UINT, (guint) RTX_PT, NULL);
  g_object_set (rtx, "payload-type-map", map, NULL);
  gst_structure_free (map);
  /* SSRC-multiplexed RTX (RFC 4588): both ends know the pairing, so the
   * receiver does not have to guess it from the first retransmission */
  map = gst_structure_new ("application/x-rtp-ssrc-map",
      G_STRINGIFY (MESH_SSRC), G_TYPE_UINT, (guint) RTX_SSRC, NULL);
  g_object_set (rtx, "ssrc-map", map, NULL);
  gst_structure_free (map);
  if (g_object_class_find_property (G_OBJECT_GET_CLASS (rtx), "max-size-time"))
    g_object_set (rtx, "max-size-time", (guint) RTX_TIME, "max-size-packets",
        0u, NULL);
  gst_bin_add (GST_BIN (bin), rtx);
  if (!*keep)
    *keep = gst_object_ref (rtx);
  pad = gst_element_get_static_pad (rtx, "src");
  gst_element_add_pad (bin, gst_ghost_pad_new ("src_0", pad));
  gst_object_unref (pad);
  pad = gst_element_get_static_pad (rtx, "sink");
  gst_element_add_pad (bin, gst_ghost_pad_new ("sink_0", pad));
  gst_object_unref (pad);
  return bin;
}

static GstElement *
on_aux_sender (GstElement *rtpbin, guint session, gpointer data)
{
  Session *s = data;

  return session == 0 ? rtx_bin ("rtprtxsend", &s->rtxsend) : NULL;
}

static GstElement *
on_aux_receiver (GstElement *rtpbin, guint session, gpointer data)
{
  Session *s = data;

  return session == 0 ? rtx_bin ("rtprtxreceive", &s->rtxrecv) : NULL;
}

/* rtpbin puts the FEC decoder after the jitterbuffer; it rebuilds lost
 * packets from the session's rtpstorage when the jitterbuffer says they are
 * lost, and eats the FEC packets. */
static GstElement *
on_fec_decoder (GstElement *rtpbin, guint session, gpointer data)
{
  Session *s = data;
  GstElement *dec, *storage_element = NULL;
  GObject *storage = NULL;

  if (session != 0)
    return NULL;
  dec = gst_element_factory_make ("rtpulpfecdec", NULL);
  /* the storage keeps nothing unless told how long: cover the latency */
  g_signal_emit_by_name (rtpbin, "get-storage", session, &storage_element);
  if (storage_element) {
    g_object_set (storage_element, "size-time",
        (guint64) (s->latency + 300) * GST_MSECOND, NULL);
    gst_object_unref (storage_element);
  }
  g_signal_emit_by_name (rtpbin, "get-internal-storage", session, &storage);
  if (!dec || !storage) {
    g_clear_object (&storage);
    return dec;
  }
  g_object_set (dec, "pt", FEC_PT, "storage", storage, NULL);
  g_object_unref (storage);
  /* the first one is on the mesh payload type's pad */
  if (!s->fecdec)
    s->fecdec = gst_object_ref (dec);
  return dec;
}

/* The mesh session's jitterbuffer, for its lost/retransmission counters. */
static void
on_new_jitterbuffer (GstElement *rtpbin, GstElement *jbuf, guint session,
    guint ssrc, gpointer data)
{
  Session *s = data;

  if (session == 0 && !s->jbuf)
    s->jbuf = gst_object_ref (jbuf);
}

static GstCaps *
on_request_key (GstElement *dec, guint ssrc, gpointer data)
{
  const gchar *hex = data;
  guint8 key[30];
  GstBuffer *buf;
  GstCaps *caps;

  for (guint i = 0; i < sizeof key; i++) {
    gchar byte[3] = { hex[2 * i], hex[2 * i + 1], 0 };
    key[i] = (guint8) strtoul (byte, NULL, 16);
  }
  buf = gst_buffer_new_memdup (key, sizeof key);
  caps = gst_caps_new_simple ("application/x-srtp", "srtp-key", GST_TYPE_BUFFER,
      buf, "srtp-cipher", G_TYPE_STRING, "aes-128-icm", "srtp-auth",
      G_TYPE_STRING, "hmac-sha1-80", "srtcp-cipher", G_TYPE_STRING,
      "aes-128-icm", "srtcp-auth", G_TYPE_STRING, "hmac-sha1-80", NULL);
  gst_buffer_unref (buf);
  return caps;
}

/* rtpbin's output pads: the recipe links the mesh and audio ones; their
 * packets' NTP times are kept here. Any other payload type (FEC that
 * nothing consumed) is counted out (connected after the parser's links). */
static void
on_rx_pad (GstElement *rtpbin, GstPad *pad, gpointer data)
{
  Session *s = data;
  gchar *name = gst_pad_get_name (pad);

  if (g_str_has_prefix (name, "recv_rtp_src_0_")
      && g_str_has_suffix (name, "_" G_STRINGIFY (MESH_PT)))
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, on_mesh_rtp, s, NULL);
  else if (g_str_has_prefix (name, "recv_rtp_src_1_")
      && g_str_has_suffix (name, "_" G_STRINGIFY (AUDIO_PT)))
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, on_audio_rtp, s, NULL);
  if (g_str_has_prefix (name, "recv_rtp_src_") && !gst_pad_is_linked (pad)) {
    GstElement *sink = gst_element_factory_make ("fakesink", NULL);
    GstPad *p;

    g_object_set (sink, "sync", FALSE, "async", FALSE, NULL);
    gst_bin_add (GST_BIN (s->rx), sink);
    gst_element_sync_state_with_parent (sink);
    p = gst_element_get_static_pad (sink, "sink");
    gst_pad_link (pad, p);
    gst_object_unref (p);
  }
  g_free (name);
}

/* -------------------------------------------------------- pipelines */

static gboolean
check_key (const gchar *key)
{
  if (!key)
    return TRUE;
  if (strlen (key) != 60)
    return FALSE;
  for (const gchar *c = key; *c; c++)
    if (!g_ascii_isxdigit (*c))
      return FALSE;
  return TRUE;
}

/* This session's settings on pipelines/sender.pipeline (+ sender-audio). */
static gboolean
sender_recipe (const Session *s, Recipe *r, GError **err)
{
  recipe_setf (r, "port", "%u", s->port);
  recipe_set (r, "profile", s->pli || s->rtx ? "avpf" : "avp");
  recipe_setf (r, "keyint", "%u", s->key_int);
  recipe_set (r, "mesh_src",
      opt_live ? "wftestsrc seed=1 is-live=true" : "wftestsrc seed=1");
  if (opt_pay)
    recipe_set (r, "pay", opt_pay);
  if (s->fec)
    recipe_setf (r, "rtpbin_props",
        "fec-encoders=\"fec,0=(string)\\\""
        "rtpulpfecenc\\\\ percentage\\\\=%u\\\\ pt\\\\=%u\\\";\"",
        s->fec, FEC_PT);
  if (s->key_tx) {
    recipe_setf (r, "elements", "srtpenc name=enc key=%s", s->key_tx);
    recipe_set (r, "rtp_out", "enc.rtp_sink_0 enc.rtp_src_0 !");
    recipe_set (r, "rtcp_out", "enc.rtcp_sink_0 enc.rtcp_src_0 !");
    recipe_set (r, "rtcp_in",
        "caps=application/x-srtcp ! srtpdec name=dec ! "
        "application/x-rtcp");
  }
  recipe_set (r, "audio_enc", "audioconvert ! rtpL16pay");
  if (opt_live_audio)
    recipe_set (r, "asrc_props", "is-live=true");
  return recipe_add (r, "sender", err)
      && (!s->audio || recipe_add (r, "sender-audio", err));
}

/* This session's settings on pipelines/receiver.pipeline (+ receiver-audio):
 * fakesinks that sync as a player does, the impairments on the RTP paths. */
static gboolean
receiver_recipe (const Session *s, Recipe *r, GError **err)
{
  GString *fb = g_string_new (NULL), *path = g_string_new (NULL);

  recipe_setf (r, "port", "%u", s->port);
  recipe_set (r, "profile", s->pli || s->rtx ? "avpf" : "avp");
  recipe_setf (r, "latency", "%u", s->latency);
  recipe_set (r, "buffer_mode", opt_buffer_mode);
  if (opt_encoding)
    recipe_set (r, "encoding", opt_encoding);
  if (opt_depay)
    recipe_set (r, "depay", opt_depay);
  if (s->pli)
    g_string_append (fb, ",rtcp-fb-nack-pli=(boolean)true");
  if (s->rtx) {
    g_string_append (fb, ",rtcp-fb-nack=(boolean)true");
    recipe_set (r, "rtpbin_props", "do-retransmission=true");
    /* AVPF feedback (NACK) waits for the receiver's next RTCP slot: keep
     * those short enough for retransmissions to beat the latency. AVPF
     * lets it send one early RTCP packet per regular interval; that
     * interval follows the RTCP bandwidth, which rtpsession derives from at
     * least 64 kbit/s of session bandwidth (5%: some 0.5 s for two
     * members), far longer than the latency: so the RTCP bandwidth is set
     * absolutely (rtcp-fraction above 1, counted in bits per second). The
     * retransmission stream has its own SSRC, which rtpsession would hold
     * on probation until a second packet of it arrives. */
    recipe_set (r, "rtcp_interval", "50000000");
    recipe_setf (r, "session_props", "rtcp-fraction=%d probation=0",
        RTX_RTCP_BW);
  }
  recipe_set (r, "feedback", fb->str);
  if (s->key_rx) {
    g_string_append (path, "srtpdec name=dec ! ");
    recipe_set (r, "media", "application/x-srtp");
    recipe_set (r, "rtcp_in",
        "caps=application/x-srtcp ! dec.rtcp_sink "
        "dec.rtcp_src");
    recipe_setf (r, "elements", "srtpenc name=enc key=%s", s->key_rx);
    recipe_set (r, "rtcp_out", "enc.rtcp_sink_0 enc.rtcp_src_0 !");
  }
  if (s->delay_ms || s->jitter_ms)
    g_string_append_printf (path,
        "netsim name=mnet min-delay=%u "
        "max-delay=%u delay-probability=1.0 allow-reordering=false ! ",
        s->delay_ms, s->delay_ms + s->jitter_ms);
  if (s->loss > 0)
    g_string_append_printf (path,
        "gilbertloss loss-rate=%g burst-length=%g "
        "seed=%" G_GUINT64_FORMAT " mark-discont=false ! ",
        s->loss, s->burst, s->seed);
  recipe_set (r, "mesh_path", path->str);
  g_string_truncate (path, 0);
  if (s->adelay_ms || s->ajitter_ms)
    g_string_append_printf (path,
        "netsim name=anet min-delay=%u "
        "max-delay=%u delay-probability=1.0 allow-reordering=false ! ",
        s->adelay_ms, s->adelay_ms + s->ajitter_ms);
  recipe_set (r, "audio_path", path->str);
  recipe_set (r, "audio_caps", "encoding-name=L16,channels=1");
  recipe_set (r, "audio_dec", "rtpL16depay");
  recipe_set (r, "audio_sink",
      "audio/x-raw,format=S16LE ! fakesink "
      "name=asink sync=true");
  g_string_free (fb, TRUE);
  g_string_free (path, TRUE);
  return recipe_add (r, "receiver", err)
      && (!s->audio || recipe_add (r, "receiver-audio", err));
}

/* RTX: rtpbin makes the aux elements when a session's RTP pad is requested,
 * which the parser does as it links; so the handlers are connected as the
 * rtpbin is added to the pipeline, before the links. */
static Session *hook_session;
static gboolean hook_sender;

static gboolean
on_element_added (GSignalInvocationHint *hint, guint n, const GValue *v,
    gpointer data)
{
  GstElement *e = g_value_get_object (&v[1]);
  GstElementFactory *f = e ? gst_element_get_factory (e) : NULL;

  if (hook_session && f && !strcmp (GST_OBJECT_NAME (f), "rtpbin")
      && !strcmp (GST_OBJECT_NAME (e), "rb")) {
    if (hook_sender)
      g_signal_connect (e, "request-aux-sender", G_CALLBACK (on_aux_sender),
          hook_session);
    else
      g_signal_connect (e, "request-aux-receiver", G_CALLBACK (on_aux_receiver),
          hook_session);
  }
  return TRUE;
}

static GstElement *
session_launch (Session *s, gboolean sender, gchar **err)
{
  Recipe *r = recipe_new ();
  GError *e = NULL;
  GstElement *p = NULL;
  guint sig = g_signal_lookup ("element-added", GST_TYPE_BIN);
  gulong hook = 0;

  if (sender ? sender_recipe (s, r, &e) : receiver_recipe (s, r, &e)) {
    if (s->rtx) {
      hook_session = s;
      hook_sender = sender;
      hook = g_signal_add_emission_hook (sig, 0, on_element_added, NULL, NULL);
    }
    p = recipe_launch (r, &e);
    if (hook)
      g_signal_remove_emission_hook (sig, hook);
    hook_session = NULL;
  }
  if (!p)
    *err = g_strdup_printf ("%s pipeline: %s", sender ? "sender" : "receiver",
        e ? e->message : "parse error");
  g_clear_error (&e);
  recipe_free (r);
  return p;
}

static void
add_probe (GstElement *bin, const gchar *name, const gchar *pad,
    GstPadProbeType type, GstPadProbeCallback cb, gpointer data)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (bin), name);
  GstPad *p = e ? gst_element_get_static_pad (e, pad) : NULL;

  if (p) {
    gst_pad_add_probe (p, type, cb, data, NULL);
    gst_object_unref (p);
  }
  if (e)
    gst_object_unref (e);
}

/* The PSNR pipeline: the decoded frames in the window against wftestsrc's
 * originals (the sender's seed), paired by timestamp in wfcompare. */
static gboolean
compare_build (Session *s, gchar **err)
{
  GError *e = NULL;

  s->cmp = gst_parse_launch_full (
      "wftestsrc seed=1 ! cmp.sink_ref "
      "appsrc name=dec format=time max-bytes=0 ! wfcompare name=cmp "
      "post-messages=false ! fakesink sync=false async=false",
      NULL, GST_PARSE_FLAG_FATAL_ERRORS, &e);
  if (!s->cmp) {
    *err = g_strdup_printf ("measuring pipeline: %s",
        e ? e->message : "parse error");
    g_clear_error (&e);
    return FALSE;
  }
  s->cmp_src = gst_bin_get_by_name (GST_BIN (s->cmp), "dec");
  return TRUE;
}

/* Ends the PSNR pipeline and takes wfcompare's summary. */
static void
compare_finish (Session *s)
{
  GstBus *bus = gst_element_get_bus (s->cmp);
  GstMessage *msg;
  gboolean done = FALSE;

  gst_app_src_end_of_stream (GST_APP_SRC (s->cmp_src));
  /* the frames are all queued: it takes as long as wfcompare needs */
  while (!done
      && (msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
              GST_MESSAGE_ELEMENT | GST_MESSAGE_ERROR | GST_MESSAGE_EOS))) {
    const GstStructure *st = gst_message_get_structure (msg);
    guint frames = 0;

    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT
        && gst_structure_has_name (st, "wfcompare-summary")) {
      gst_structure_get_uint (st, "psnr-frames", &frames);
      if (frames)
        gst_structure_get_double (st, "mean-psnr", &s->psnr);
      done = TRUE;
    } else if (GST_MESSAGE_TYPE (msg) != GST_MESSAGE_ELEMENT) {
      if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR && !s->failed) {
        GError *e = NULL;

        gst_message_parse_error (msg, &e, NULL);
        s->failed = TRUE;
        s->error = g_strdup_printf ("wfcompare: %s", e->message);
        g_clear_error (&e);
      }
      done = TRUE;
    }
    gst_message_unref (msg);
  }
  gst_object_unref (bus);
  gst_element_set_state (s->cmp, GST_STATE_NULL);
}

static gboolean
session_build (Session *s, gchar **err)
{
  GstElement *rb, *dec;
  gint status;

  s->synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 1, FPS, &status);
  if (!s->synth) {
    *err = g_strdup_printf ("synth: %s", wf_strerror (status));
    return FALSE;
  }
  s->scene = wf_synth_scene (s->synth);
  if (!lip_nodes_find (s->scene, &s->lips)) {
    *err = g_strdup ("the talking head has no lip nodes");
    return FALSE;
  }
  s->max_frames = (guint32) (s->seconds * FPS) + 4 * FPS;
  s->gap = g_new0 (gdouble, s->max_frames);
  s->ntp_m = g_new (gdouble, s->max_frames);
  s->rt_m = g_new (gdouble, s->max_frames);
  s->rt_c = g_new (gdouble, s->max_frames);
  s->clean = g_new0 (guint8, s->max_frames);
  for (guint32 i = 0; i < s->max_frames; i++)
    s->ntp_m[i] = s->rt_m[i] = s->rt_c[i] = NAN;
  s->first_k = s->last_k = -1;
  s->join_first = GST_CLOCK_TIME_NONE;
  s->t0_mesh = s->t0_audio = GST_CLOCK_TIME_NONE;
  s->tx_tick = NAN;
  s->psnr = NAN;
  s->in_pts = GST_CLOCK_TIME_NONE;
  gst_segment_init (&s->mseg, GST_FORMAT_TIME);
  gst_segment_init (&s->aseg, GST_FORMAT_TIME);
  tick_detector_init (&s->tx_ticks, AUDIO_RATE, 0.8 * 32767.0, 1000.0);
  tick_detector_init (&s->rx_ticks, AUDIO_RATE, 0.8 * 32767.0, 1000.0);

  if (!(s->tx = session_launch (s, TRUE, err))
      || !(s->rx = session_launch (s, FALSE, err)) || !compare_build (s, err))
    return FALSE;

  if (s->key_tx) {
    dec = gst_bin_get_by_name (GST_BIN (s->tx), "dec");
    g_signal_connect (dec, "request-key", G_CALLBACK (on_request_key),
        (gpointer) s->key_tx);
    gst_object_unref (dec);
  }
  rb = gst_bin_get_by_name (GST_BIN (s->rx), "rb");
  g_signal_connect (rb, "request-pt-map", G_CALLBACK (on_request_pt_map), s);
  g_signal_connect_after (rb, "pad-added", G_CALLBACK (on_rx_pad), s);
  g_signal_connect (rb, "new-jitterbuffer", G_CALLBACK (on_new_jitterbuffer),
      s);
  if (s->fec)
    g_signal_connect (rb, "request-fec-decoder", G_CALLBACK (on_fec_decoder),
        s);
  gst_object_unref (rb);
  if (s->key_rx) {
    dec = gst_bin_get_by_name (GST_BIN (s->rx), "dec");
    g_signal_connect (dec, "request-key", G_CALLBACK (on_request_key),
        (gpointer) s->key_rx);
    gst_object_unref (dec);
  }

  add_probe (s->tx, "msrc", "src", GST_PAD_PROBE_TYPE_BUFFER, on_sender_first,
      &s->t0_mesh);
  if (s->audio) {
    add_probe (s->tx, "asrc", "src", GST_PAD_PROBE_TYPE_BUFFER, on_sender_first,
        &s->t0_audio);
    add_probe (s->tx, "asrc", "src", GST_PAD_PROBE_TYPE_BUFFER, on_sender_audio,
        s);
  }
  add_probe (s->rx, "wdec", "sink", GST_PAD_PROBE_TYPE_BUFFER, on_coded, s);
  add_probe (s->rx, "wdec", "src",
      GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM,
      on_decoded, s);
  if (s->audio)
    add_probe (s->rx, "asink", "sink",
        GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM,
        on_audio, s);
  add_probe (s->rx, "mnet", "src", GST_PAD_PROBE_TYPE_BUFFER, on_path_end, s);
  add_probe (s->rx, "anet", "src", GST_PAD_PROBE_TYPE_BUFFER, on_path_end, s);
  if (s->drop_ms > 0)
    add_probe (s->rx, "mudp", "src", GST_PAD_PROBE_TYPE_BUFFER, on_drop, s);
  if (s->join_at > 0) {
    const gchar *srcs[] = { "mudp", "mrtcp", "audp", "artcp" };

    for (guint i = 0; i < G_N_ELEMENTS (srcs); i++)
      add_probe (s->rx, srcs[i], "src", GST_PAD_PROBE_TYPE_BUFFER, on_join, s);
  }
  return TRUE;
}

static void
session_free (Session *s)
{
  if (s->tx) {
    gst_element_set_state (s->tx, GST_STATE_NULL);
    gst_object_unref (s->tx);
  }
  if (s->rx) {
    gst_element_set_state (s->rx, GST_STATE_NULL);
    gst_object_unref (s->rx);
  }
  if (s->fecdec)
    gst_object_unref (s->fecdec);
  g_clear_object (&s->rtxsend);
  g_clear_object (&s->rtxrecv);
  g_clear_object (&s->jbuf);
  if (s->cmp) {
    gst_element_set_state (s->cmp, GST_STATE_NULL);
    gst_object_unref (s->cmp);
  }
  g_clear_object (&s->cmp_src);
  wf_synth_free (s->synth);
  g_free (s->gap);
  g_free (s->ntp_m);
  g_free (s->rt_m);
  g_free (s->rt_c);
  g_free (s->clean);
  g_free (s->error);
}

/* ---------------------------------------------------------- running */

static void
session_collect (Session *s)
{
  if (s->jbuf) {
    GstStructure *st = NULL;

    g_object_get (s->jbuf, "stats", &st, NULL);
    if (st) {
      gst_structure_get_uint64 (st, "num-lost", &s->jb_lost);
      gst_structure_get_uint64 (st, "rtx-count", &s->jb_rtx);
      gst_structure_get_uint64 (st, "rtx-success-count", &s->jb_rtx_ok);
      gst_structure_free (st);
    }
  }
  if (s->rtxrecv)
    g_object_get (s->rtxrecv, "num-rtx-requests", &s->rtx_requests,
        "num-rtx-packets", &s->rtx_packets, "num-rtx-assoc-packets",
        &s->rtx_assoc, NULL);
  {
    /* end-to-end: sender capture (frame k leaves the paced source at the
     * sender's base time + its PTS) to receiver render (base time + running
     * time + the receiver pipeline's latency); one clock for both */
    GstQuery *q = gst_query_new_latency ();
    GstClockTime lat = 0;
    gdouble sum = 0, mx = 0;
    guint n = 0;

    if (gst_element_query (s->rx, q))
      gst_query_parse_latency (q, NULL, &lat, NULL);
    gst_query_unref (q);
    for (gint64 k = 0; k < s->max_frames; k++) {
      gdouble e2e;

      if (isnan (s->rt_m[k]) || !s->clean[k])
        continue;
      e2e = ((gdouble) gst_element_get_base_time (s->rx) / GST_SECOND
                + s->rt_m[k] + (gdouble) lat / GST_SECOND)
          - ((gdouble) gst_element_get_base_time (s->tx) / GST_SECOND
              + (gdouble) k / FPS);
      sum += e2e;
      mx = MAX (mx, e2e);
      n++;
    }
    s->e2e_mean = n ? sum / n * 1000 : NAN;
    s->e2e_max = n ? mx * 1000 : NAN;
    s->rx_latency = lat;
  }
}

typedef struct
{
  Session **sessions;
  guint n;
  GMainLoop *loop;
  guint phase;
} Runner;

static gboolean
on_bus (GstBus *bus, GstMessage *msg, gpointer data)
{
  Session *s = data;

  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR && !s->failed) {
    GError *e = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &e, &dbg);
    s->failed = TRUE;
    s->error = g_strdup_printf ("%s: %s (%s)", GST_OBJECT_NAME (msg->src),
        e->message, dbg ? dbg : "");
    g_clear_error (&e);
    g_free (dbg);
  }
  return TRUE;
}

static gboolean
on_stop_senders (gpointer data)
{
  Runner *r = data;

  for (guint i = 0; i < r->n; i++)
    gst_element_set_state (r->sessions[i]->tx, GST_STATE_NULL);
  return G_SOURCE_REMOVE;
}

static gboolean
on_quit (gpointer data)
{
  g_main_loop_quit (((Runner *) data)->loop);
  return G_SOURCE_REMOVE;
}

/* Runs sessions at once for the longest duration; the senders stop first,
 * the receivers get the jitterbuffer latency and a little more to drain. */
static void
run_sessions (Session **sessions, guint n)
{
  Runner r = { sessions, n, g_main_loop_new (NULL, FALSE), 0 };
  gdouble seconds = 0;
  guint latency = 0;
  GList *watches = NULL;

  for (guint i = 0; i < n; i++) {
    Session *s = sessions[i];
    GstBus *bus = gst_element_get_bus (s->rx);

    watches = g_list_prepend (watches,
        GUINT_TO_POINTER (gst_bus_add_watch (bus, on_bus, s)));
    gst_object_unref (bus);
    bus = gst_element_get_bus (s->tx);
    watches = g_list_prepend (watches,
        GUINT_TO_POINTER (gst_bus_add_watch (bus, on_bus, s)));
    gst_object_unref (bus);
    seconds = MAX (seconds, s->seconds);
    latency = MAX (latency, s->latency);
    if (gst_element_set_state (s->cmp, GST_STATE_PLAYING)
            == GST_STATE_CHANGE_FAILURE
        || gst_element_set_state (s->rx, GST_STATE_PLAYING)
            == GST_STATE_CHANGE_FAILURE) {
      s->failed = TRUE;
      s->error = g_strdup ("the receiver did not start");
    }
  }
  for (guint i = 0; i < n; i++)
    if (gst_element_set_state (sessions[i]->tx, GST_STATE_PLAYING)
            == GST_STATE_CHANGE_FAILURE
        && !sessions[i]->failed) {
      sessions[i]->failed = TRUE;
      sessions[i]->error = g_strdup ("the sender did not start");
    }
  g_timeout_add ((guint) (seconds * 1000), on_stop_senders, &r);
  g_timeout_add ((guint) (seconds * 1000) + latency + 600, on_quit, &r);
  g_main_loop_run (r.loop);
  for (guint i = 0; i < n; i++) {
    session_collect (sessions[i]);
    gst_element_set_state (sessions[i]->rx, GST_STATE_NULL);
    compare_finish (sessions[i]);
  }
  for (GList *l = watches; l; l = l->next)
    g_source_remove (GPOINTER_TO_UINT (l->data));
  g_list_free (watches);
  g_main_loop_unref (r.loop);
}

/* ---------------------------------------------------------- reporting */

static gdouble
session_psnr (Session *s)
{
  return s->psnr;
}

static GOptionEntry common_entries[] = {
  { "pay", 0, 0, G_OPTION_ARG_STRING, &opt_pay,
      "Mesh payloader (default rtpwfpay)", "ELEMENT" },
  { "depay", 0, 0, G_OPTION_ARG_STRING, &opt_depay,
      "Mesh depayloader (default rtpwfdepay)", "ELEMENT" },
  { "encoding-name", 0, 0, G_OPTION_ARG_STRING, &opt_encoding,
      "Mesh encoding-name in the receive caps (default X-WIREFRAME)", "NAME" },
  { "latency", 0, 0, G_OPTION_ARG_INT, &opt_latency,
      "Receiver jitterbuffer latency in ms (default 200)", "MS" },
  { "seconds", 0, 0, G_OPTION_ARG_DOUBLE, &opt_seconds,
      "Sending time in seconds (default 6)", "S" },
  { "burst", 0, 0, G_OPTION_ARG_DOUBLE, &opt_burst,
      "Mean Gilbert loss burst length in packets (default 3)", "B" },
  { "seed", 0, 0, G_OPTION_ARG_INT64, &opt_seed, "Loss seed (default 1)", "N" },
  G_OPTION_ENTRY_NULL
};

static GOptionEntry run_entries[] = {
  { "port", 0, 0, G_OPTION_ARG_INT, &opt_port,
      "Base UDP port (default: a free one)", "PORT" },
  { "key-int", 0, 0, G_OPTION_ARG_INT, &opt_key_int,
      "wfenc key-int-max (default 0 = first frame only)", "N" },
  { "pli", 0, 0, G_OPTION_ARG_NONE, &opt_pli,
      "AVPF with rtcp-fb-nack-pli: keyframe requests reach the sender", NULL },
  { "fec", 0, 0, G_OPTION_ARG_INT, &opt_fec,
      "ULP FEC (rtpulpfecenc/dec) with this overhead percentage", "PCT" },
  { "rtx", 0, 0, G_OPTION_ARG_NONE, &opt_rtx,
      "Retransmission (rtprtxsend/rtprtxreceive, NACK)", NULL },
  { "srtp-key", 0, 0, G_OPTION_ARG_STRING, &opt_key_tx,
      "SRTP master key of the sender (60 hex digits)", "HEX" },
  { "srtp-rx-key", 0, 0, G_OPTION_ARG_STRING, &opt_key_rx,
      "SRTP key of the receiver (default: the sender's)", "HEX" },
  { "loss", 0, 0, G_OPTION_ARG_DOUBLE, &opt_loss,
      "Gilbert loss rate in percent on the mesh RTP path", "PCT" },
  { "buffer-mode", 0, 0, G_OPTION_ARG_STRING, &opt_buffer_mode,
      "The receiver's rtpbin buffer-mode: slave (rtpbin's default: skew "
      "estimated from arrivals), synced (sender and receiver clocks in step: "
      "one host, NTP/PTP), none, buffer",
      "MODE" },
  { "join-at", 0, 0, G_OPTION_ARG_DOUBLE, &opt_join_at,
      "The receiver joins late: every packet (RTP and RTCP, both streams) "
      "arriving before S seconds is dropped",
      "S" },
  { "drop-at", 0, 0, G_OPTION_ARG_DOUBLE, &opt_drop_at,
      "Start of a burst of dropped mesh packets (s of receiver running time)",
      "S" },
  { "drop-ms", 0, 0, G_OPTION_ARG_DOUBLE, &opt_drop_ms,
      "Length of that burst in ms", "MS" },
  { "delay", 0, 0, G_OPTION_ARG_INT, &opt_delay,
      "Extra delay of the mesh RTP path in ms (netsim)", "MS" },
  { "jitter", 0, 0, G_OPTION_ARG_INT, &opt_jitter,
      "Jitter on top of it in ms (netsim uniform)", "MS" },
  { "live", 0, 0, G_OPTION_ARG_NONE, &opt_live,
      "A live wftestsrc at the sender (is-live=true); the ticks stay a "
      "non-live audiotestsrc paced by the clock, on the running time",
      NULL },
  { "live-audio", 0, 0, G_OPTION_ARG_NONE, &opt_live_audio,
      "Also a live audiotestsrc (its ticks start wherever it starts)", NULL },
  { "audio-delay", 0, 0, G_OPTION_ARG_INT, &opt_adelay,
      "Extra delay of the audio RTP path in ms (netsim)", "MS" },
  { "audio-jitter", 0, 0, G_OPTION_ARG_INT, &opt_ajitter,
      "Jitter on top of it in ms (netsim uniform)", "MS" },
  { "audio", 0, 0, G_OPTION_ARG_NONE, &opt_audio,
      "Send audio ticks (L16) in the same rtpbin and measure lip sync", NULL },
  { "expect-min-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_min_decoded,
      "Fail unless at least N frames were decoded", "N" },
  { "expect-max-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_max_decoded,
      "Fail if more than N frames were decoded", "N" },
  { "expect-max-sync-steady", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_sync_steady,
      "Fail unless every lip-sync offset after the first 3 s is within MS "
      "(and at least 3 onsets matched there)",
      "MS" },
  { "expect-max-join", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_join,
      "Fail unless the first frame decodes within MS of the join (--join-at)",
      "MS" },
  { "expect-max-recovery", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_recovery,
      "Fail unless every loss recovered within MS", "MS" },
  { "expect-min-psnr", 0, 0, G_OPTION_ARG_DOUBLE, &opt_min_psnr,
      "Fail unless the mean PSNR is at least DB", "DB" },
  { "expect-rtx-recovery", 0, 0, G_OPTION_ARG_NONE, &opt_expect_rtx,
      "With --rtx: also run the same session without RTX (same loss seed) "
      "and fail unless packets were retransmitted in time and the PSNR "
      "is higher than without",
      NULL },
  { "expect-exact-pts", 0, 0, G_OPTION_ARG_NONE, &opt_expect_pts,
      "Fail unless every decoded frame left wfdec with its input's PTS", NULL },
  { "expect-fec-recovery", 0, 0, G_OPTION_ARG_NONE, &opt_expect_fec,
      "Fail unless the FEC decoder rebuilt at least one packet", NULL },
  { "expect-max-sync", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_sync,
      "Fail unless every lip-sync offset is within MS", "MS" },
  G_OPTION_ENTRY_NULL
};

static GOptionEntry table_entries[] = {
  { "losses", 0, 0, G_OPTION_ARG_STRING, &opt_losses,
      "Loss rates in percent (default 0,5,10,20)", "LIST" },
  { "fec", 0, 0, G_OPTION_ARG_INT, &opt_fec,
      "FEC overhead percentage of the FEC columns (default 50)", "PCT" },
  { "parallel", 0, 0, G_OPTION_ARG_INT, &opt_parallel,
      "Sessions run at once (default 8)", "N" },
  { "seeds", 0, 0, G_OPTION_ARG_INT, &opt_seeds,
      "Loss seeds per cell, --seed, --seed + 1, ... (default 5)", "N" },
  { "csv", 0, 0, G_OPTION_ARG_NONE, &opt_csv, "Only the CSV", NULL },
  G_OPTION_ENTRY_NULL
};

static void
session_defaults (Session *s)
{
  memset (s, 0, sizeof *s);
  s->pay = opt_pay ? opt_pay : "rtpwfpay";
  s->depay = opt_depay ? opt_depay : "rtpwfdepay";
  s->latency = (guint) opt_latency;
  s->seconds = opt_seconds;
  s->burst = opt_burst;
  s->seed = (guint64) opt_seed;
}

static int
cmd_run (void)
{
  Session s, twin;
  gchar *err = NULL;
  int rc = 0;
  gdouble psnr, twin_psnr = NAN;
  gboolean with_twin = opt_expect_rtx;

  session_defaults (&s);
  session_defaults (&twin);
  s.port = opt_port > 0 ? (guint) opt_port : pick_ports ();
  s.key_int = (guint) opt_key_int;
  s.pli = opt_pli;
  s.fec = (guint) opt_fec;
  s.rtx = opt_rtx;
  s.key_tx = opt_key_tx;
  s.key_rx = opt_key_rx ? opt_key_rx : opt_key_tx;
  s.loss = opt_loss;
  s.drop_at = opt_drop_at;
  s.join_at = opt_join_at;
  s.drop_ms = opt_drop_ms;
  s.delay_ms = (guint) opt_delay;
  s.jitter_ms = (guint) opt_jitter;
  s.adelay_ms = (guint) opt_adelay;
  s.ajitter_ms = (guint) opt_ajitter;
  s.audio = opt_audio;
  if (!s.port || !check_key (s.key_tx) || !check_key (s.key_rx)
      || (s.key_rx && !s.key_tx)) {
    g_printerr ("wfnetlab: no free ports, or an SRTP key is not 60 hex "
                "digits\n");
    return 2;
  }
  if (with_twin && !s.rtx) {
    g_printerr ("wfnetlab: --expect-rtx-recovery needs --rtx\n");
    return 2;
  }
  if (with_twin) {
    /* the same session without RTX, at the same time, same loss seed */
    twin = s;
    twin.rtx = FALSE;
    twin.port = pick_ports ();
  }
  if (!session_build (&s, &err)
      || (with_twin && (!twin.port || !session_build (&twin, &err)))) {
    g_printerr ("wfnetlab: %s\n", err ? err : "no free ports");
    g_free (err);
    session_free (&s);
    session_free (&twin);
    return 2;
  }
  run_sessions ((Session *[]){ &s, &twin }, with_twin ? 2 : 1);
  if (s.failed || twin.failed) {
    g_printerr ("wfnetlab: %s\n", s.failed ? s.error : twin.error);
    session_free (&s);
    session_free (&twin);
    return 1;
  }
  if (with_twin) {
    twin_psnr = session_psnr (&twin);
    g_print ("without rtx: decoded %" G_GUINT64_FORMAT
             " concealed %" G_GUINT64_FORMAT
             " mean-psnr %.2f dB, jitterbuffer lost %" G_GUINT64_FORMAT
             " packets\n",
        twin.decoded, twin.concealed, twin_psnr, twin.jb_lost);
  }
  psnr = session_psnr (&s);
  g_print ("frames: received %" G_GUINT64_FORMAT " decoded %" G_GUINT64_FORMAT
           " concealed %" G_GUINT64_FORMAT " i-frames %" G_GUINT64_FORMAT
           " (sender frames %" G_GINT64_FORMAT "..%" G_GINT64_FORMAT ")\n",
      s.received_frames, s.decoded, s.concealed, s.i_frames, s.first_k,
      s.last_k);
  g_print ("mean-psnr: %.2f dB\n", psnr);
  if (s.decoded)
    g_print ("wfdec output PTS - input PTS: mean %+.2f ms, max |.| %.2f ms\n",
        s.snap_sum / s.decoded, s.snap_max);
  if (opt_expect_pts && (s.decoded == 0 || s.snap_max != 0)) {
    g_print ("FAIL: wfdec moved a decoded frame's PTS\n");
    rc = 1;
  }
  if (s.fecdec) {
    guint rec = 0, unrec = 0;

    g_object_get (s.fecdec, "recovered", &rec, "unrecovered", &unrec, NULL);
    g_print ("fec: recovered %u unrecovered %u packets\n", rec, unrec);
    if (opt_expect_fec && rec == 0) {
      g_print ("FAIL: FEC rebuilt no packet\n");
      rc = 1;
    }
  } else if (s.fec) {
    g_print ("fec: no FEC decoder was made\n");
    rc = opt_expect_fec ? 1 : rc;
  }
  if (with_twin
      && (s.jb_rtx_ok == 0 || s.rtx_assoc == 0 || !(psnr > twin_psnr))) {
    g_print ("FAIL: no packet retransmitted in time, or the PSNR is not "
             "higher than without RTX\n");
    rc = 1;
  }
  if (s.jbuf)
    g_print ("jitterbuffer: lost %" G_GUINT64_FORMAT " packets, "
             "retransmission requests %" G_GUINT64_FORMAT
             ", retransmitted in time %" G_GUINT64_FORMAT "\n",
        s.jb_lost, s.jb_rtx, s.jb_rtx_ok);
  if (s.rtxrecv)
    g_print ("rtx: requests %u, RTX packets received %u, associated %u\n",
        s.rtx_requests, s.rtx_packets, s.rtx_assoc);
  if (s.drop_ms > 0)
    g_print ("burst-dropped-packets: %" G_GUINT64_FORMAT "\n", s.dropped);
  g_print ("end-to-end: sender capture to receiver render mean %.1f ms, max "
           "%.1f ms (receiver pipeline latency %.1f ms)\n",
      s.e2e_mean, s.e2e_max, (gdouble) s.rx_latency / GST_MSECOND);
  if (GST_CLOCK_TIME_IS_VALID (s.join_first))
    g_print ("join: first decoded frame at %.1f ms, %.1f ms after the join "
             "(%.1f s)\n",
        (gdouble) s.join_first / GST_MSECOND,
        (gdouble) s.join_first / GST_MSECOND - s.join_at * 1000, s.join_at);
  if (opt_max_join >= 0
      && (!GST_CLOCK_TIME_IS_VALID (s.join_first)
          || (gdouble) s.join_first / GST_MSECOND - s.join_at * 1000
              > opt_max_join)) {
    g_print ("FAIL: no frame decoded within %.0f ms of the join\n",
        opt_max_join);
    rc = 1;
  }
  g_print ("recoveries:");
  for (guint i = 0; i < s.recoveries; i++)
    g_print (" %.0f", s.recovery_ms[i]);
  g_print (" ms%s\n", s.impaired ? " (still concealing at the end)" : "");
  if (opt_min_decoded >= 0 && (gint64) s.decoded < opt_min_decoded) {
    g_print ("FAIL: fewer than %" G_GINT64_FORMAT " frames decoded\n",
        opt_min_decoded);
    rc = 1;
  }
  if (opt_max_decoded >= 0 && (gint64) s.decoded > opt_max_decoded) {
    g_print ("FAIL: more than %" G_GINT64_FORMAT " frames decoded\n",
        opt_max_decoded);
    rc = 1;
  }
  if (opt_max_recovery >= 0) {
    gboolean ok = s.recoveries > 0 && !s.impaired;

    for (guint i = 0; i < s.recoveries; i++)
      ok &= s.recovery_ms[i] <= opt_max_recovery;
    if (!ok) {
      g_print ("FAIL: a loss did not recover within %.0f ms\n",
          opt_max_recovery);
      rc = 1;
    }
  }
  if (opt_min_psnr >= 0 && !(psnr >= opt_min_psnr)) {
    g_print ("FAIL: mean PSNR below %.1f dB\n", opt_min_psnr);
    rc = 1;
  }
  if (s.audio) {
    LipSync ls;
    LipSyncInput in = { s.synth, &s.lips, FPS,
      (guint) MIN ((gint64) s.max_frames, s.last_k + 1), synth_k0 (&s),
      s.first_k, s.gap, s.clean, s.ntp_m, s.rt_m, s.rt_c, s.tick_ntp, s.tick_rt,
      s.ticks,
      GST_CLOCK_TIME_IS_VALID (s.t0_mesh) ? (gdouble) s.t0_mesh / GST_SECOND
                                          : NAN,
      s.tx_tick };

    lipsync_analyse (&in, &ls);
    g_print ("lipsync: scheduled onsets %u, mouth onsets detected %u "
             "(off schedule %u), ticks %u, matched %u\n",
        ls.scheduled, ls.mouth, ls.schedule_errors, ls.ticks, ls.matched);
    g_print ("sender-schedule: mesh frame grid - tick grid %+.2f ms\n",
        ls.skew);
    g_print ("lipsync-sender: NTP(mouth) - NTP(tick) mean %+.2f ms, max |.| "
             "%.2f ms\n",
        ls.sender_mean, ls.sender_max);
    g_print ("lipsync-receiver: (running time - NTP) mouth minus tick mean "
             "%+.2f ms, max |.| %.2f ms\n",
        ls.play_mean, ls.play_max);
    g_print ("lipsync-playout: mouth onset - tick onset as played mean %+.2f "
             "ms, max |.| %.2f ms (frame interval %.1f ms)\n",
        ls.av_mean, ls.av_max, 1000.0 / FPS);
    g_print ("lipsync-jitterbuffer: the same with the coded frames' PTS (wfdec "
             "input) mean %+.2f ms, max |.| %.2f ms\n",
        ls.jb_mean, ls.jb_max);
    for (guint part = 0; part < 2; part++) {
      const guint pn = ls.part_n[part];
      const gdouble mean = pn ? ls.part_sum[part] / pn : 0;
      const gdouble var = pn > 1
          ? (ls.part_sq[part] - pn * mean * mean) / (pn - 1)
          : 0;

      g_print ("lipsync-%s: as played mean %+.2f ms, sd %.2f ms, max |.| "
               "%.2f ms, n %u\n",
          part ? "steady" : "first-3s", mean, sqrt (MAX (var, 0)),
          ls.part_max[part], pn);
    }
    if (opt_max_sync_steady >= 0
        && (ls.part_n[1] < 3 || ls.schedule_errors
            || ls.part_max[1] > opt_max_sync_steady)) {
      g_print ("FAIL: lip sync after the first 3 s off by more than %.1f ms, "
               "too few onsets matched, or onsets off the schedule\n",
          opt_max_sync_steady);
      rc = 1;
    }
    if (opt_max_sync >= 0
        && (ls.matched < 3 || ls.schedule_errors || ls.play_max > opt_max_sync
            || ls.av_max > opt_max_sync)) {
      g_print ("FAIL: lip sync off by more than %.1f ms, too few onsets "
               "matched, or onsets off the schedule\n",
          opt_max_sync);
      rc = 1;
    }
  }
  session_free (&s);
  session_free (&twin);
  return rc;
}

/* Mean and sample standard deviation of a cell's sessions that decoded a
 * frame in the PSNR window; returns how many did. */
static guint
cell_stats (Session *cell, guint n, gdouble *mean, gdouble *sd)
{
  guint m = 0;
  gdouble sum = 0, sq = 0;

  for (guint i = 0; i < n; i++) {
    gdouble p = session_psnr (&cell[i]);

    if (!isnan (p)) {
      sum += p;
      sq += p * p;
      m++;
    }
  }
  *mean = m ? sum / m : NAN;
  *sd = m > 1 ? sqrt (MAX (0.0, (sq - sum * sum / m) / (m - 1))) : 0.0;
  return m;
}

static int
cmd_table (void)
{
  static const guint key_ints[] = { 0, 30, 8 };
  static const char *const kname[] = { "never", "30", "8" };
  gdouble losses[16];
  guint nl = 0, nk = G_N_ELEMENTS (key_ints), nv = 4, total, done = 0;
  guint ns = (guint) CLAMP (opt_seeds, 1, 1000);
  gchar **parts = g_strsplit (opt_losses ? opt_losses : "0,5,10,20", ",", 16);
  Session *all;
  guint fec = opt_fec > 0 ? (guint) opt_fec : 50;
  int rc = 0;

  for (guint i = 0; parts[i] && nl < G_N_ELEMENTS (losses); i++)
    losses[nl++] = g_ascii_strtod (parts[i], NULL);
  g_strfreev (parts);
  /* session (l, k, v, r) at ((l * nk + k) * nv + v) * ns + r: a cell's
   * seeds side by side */
  total = nl * nk * nv * ns;
  all = g_new0 (Session, total);
  for (guint l = 0; l < nl; l++)
    for (guint k = 0; k < nk; k++)
      for (guint v = 0; v < nv; v++)
        for (guint r = 0; r < ns; r++) {
          Session *s = &all[((l * nk + k) * nv + v) * ns + r];

          session_defaults (s);
          s->loss = losses[l];
          s->key_int = key_ints[k];
          s->pli = v & 1;
          s->fec = v & 2 ? fec : 0;
          s->seed = (guint64) opt_seed + r;
        }
  while (done < total) {
    guint n = MIN ((guint) MAX (opt_parallel, 1), total - done);
    Session **batch = g_new (Session *, n);
    gchar *err = NULL;

    for (guint i = 0; i < n; i++) {
      Session *s = batch[i] = &all[done + i];

      s->port = pick_ports ();
      if (!s->port || !session_build (s, &err)) {
        g_printerr ("wfnetlab: %s\n", err ? err : "no free ports");
        g_free (err);
        for (guint j = 0; j < total; j++)
          session_free (&all[j]);
        g_free (all);
        g_free (batch);
        return 2;
      }
    }
    run_sessions (batch, n);
    for (guint i = 0; i < n; i++) {
      gst_element_set_state (batch[i]->tx, GST_STATE_NULL);
      gst_element_set_state (batch[i]->rx, GST_STATE_NULL);
    }
    g_free (batch);
    done += n;
    if (!opt_csv)
      g_printerr ("  %u/%u sessions done\n", done, total);
  }

  if (!opt_csv) {
    g_print ("Mean PSNR (dB) of the talking head over RTP, %.0f s per "
             "session, Gilbert loss b = %g on the mesh packets, FEC %u%%; mean "
             "+- sd over %u loss seeds (%" G_GINT64_FORMAT "..%" G_GINT64_FORMAT
             "), (k) = only k of them decoded a frame in the window\n",
        opt_seconds, opt_burst, fec, ns, opt_seed, opt_seed + ns - 1);
    g_print ("%-6s %-6s %15s %15s %15s %15s\n", "loss%", "I-int", "plain",
        "PLI", "FEC", "PLI+FEC");
    for (guint l = 0; l < nl; l++)
      for (guint k = 0; k < nk; k++) {
        g_print ("%-6g %-6s", losses[l], kname[k]);
        for (guint v = 0; v < nv; v++) {
          gdouble mean, sd;
          guint m = cell_stats (&all[((l * nk + k) * nv + v) * ns], ns, &mean,
              &sd);
          gchar cell[32], tag[8] = "";

          if (m < ns)
            g_snprintf (tag, sizeof tag, "(%u)", m);
          if (m)
            g_snprintf (cell, sizeof cell, "%.1f+-%.1f%s", mean, sd, tag);
          else
            g_snprintf (cell, sizeof cell, "nan%s", tag);
          g_print (" %15s", cell);
        }
        g_print ("\n");
      }
    g_print ("\n");
  }
  g_print ("loss_percent,key_int,pli,fec_percent,seed,mean_psnr_db,decoded,"
           "concealed,i_frames,error\n");
  for (guint i = 0; i < total; i++) {
    Session *s = &all[i];

    g_print ("%g,%s,%d,%u,%" G_GUINT64_FORMAT ",%.3f,%" G_GUINT64_FORMAT
             ",%" G_GUINT64_FORMAT ",%" G_GUINT64_FORMAT ",%s\n",
        s->loss, kname[(i / (nv * ns)) % nk], s->pli, s->fec, s->seed,
        session_psnr (s), s->decoded, s->concealed, s->i_frames,
        s->failed ? "failed" : "");
    if (s->failed) {
      g_printerr ("wfnetlab: %s\n", s->error);
      rc = 1;
    }
    if (opt_min_decoded >= 0 && (gint64) s->decoded < opt_min_decoded)
      rc = 1;
  }
  for (guint i = 0; i < total; i++)
    session_free (&all[i]);
  g_free (all);
  return rc;
}

int
main (int argc, char **argv)
{
  GOptionContext *ctx;
  GOptionGroup *group;
  GError *err = NULL;
  const gchar *cmd = argc > 1 ? argv[1] : "";
  int rc;

  if (!strcmp (cmd, "play")) {
    g_printerr ("wfnetlab: \"play\" is a program of its own now: wfplay\n");
    return 2;
  }
  if (strcmp (cmd, "run") && strcmp (cmd, "table")) {
    g_printerr ("usage: wfnetlab run|table [options]  (--help after the "
                "command lists them)\n");
    return 2;
  }
  ctx = g_option_context_new (cmd);
  g_option_context_add_main_entries (ctx, common_entries, NULL);
  group = g_option_group_new (cmd, "Options of this command:", "Show them",
      NULL, NULL);
  g_option_group_add_entries (group,
      strcmp (cmd, "run") ? table_entries : run_entries);
  g_option_context_add_group (ctx, group);
  if (!strcmp (cmd, "table"))
    g_option_context_add_main_entries (ctx,
        (GOptionEntry[]){
            { "expect-min-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_min_decoded,
                "Fail unless every session decoded N frames", "N" },
            G_OPTION_ENTRY_NULL },
        NULL);
  g_option_context_add_group (ctx, gst_init_get_option_group ());
  argv[1] = argv[0];
  argc--;
  argv++;
  if (!g_option_context_parse (ctx, &argc, &argv, &err)) {
    g_printerr ("wfnetlab: %s\n", err->message);
    g_clear_error (&err);
    g_option_context_free (ctx);
    return 2;
  }
  g_option_context_free (ctx);
  rc = strcmp (cmd, "run") ? cmd_table () : cmd_run ();
  gst_deinit ();
  return rc;
}
