/*
 * wfnetlab: network experiments on the wireframe RTP stack.
 *
 * Each session is a sender pipeline and a receiver pipeline in this process,
 * talking RTP and RTCP over UDP on 127.0.0.1 through two rtpbins (the
 * talking head: wftestsrc ! wfenc ! rtpwfpay; optionally audio ticks in L16
 * from the same rtpbin, so one CNAME). On the receiver's mesh RTP path:
 * optional SRTP, netsim delay/jitter, Gilbert loss (gilbertloss) or a timed
 * burst drop. The receiver decodes with rtpwfdepay ! wfdec and checks every
 * decoded frame against the sender's frames (the synthetic head is a pure
 * function of its seed), with the core's metrics (what wfcompare reports).
 *
 *   wfnetlab run [options]    one session: decoded/concealed frames, mean
 *                             PSNR, recovery times after losses, and with
 *                             --audio the lip-sync figures
 *   wfnetlab table [options]  the loss experiment: mean PSNR at 0/5/10/20%
 *                             Gilbert loss for I-frames never/every 30/every
 *                             8, with and without keyframe requests and FEC,
 *                             several loss seeds per cell (mean +- sd)
 *   wfnetlab play [options] -- PIPELINE
 *                             runs a gst-launch-1.0 style pipeline that
 *                             cannot reach EOS as a whole (a receive-only
 *                             rtpbin never ends its RTCP output, a sending
 *                             one not always) and ends it when the named
 *                             sinks have had EOS: at the end of stream, on the
 *                             sender's RTCP BYE (--end-on-bye), after
 *                             --timeout or an interrupt, each of which
 *                             sends EOS into it first
 *
 * Exit status 0 when every --expect-* holds, 1 otherwise, 2 on usage or
 * setup errors. docs/streaming.md explains the figures.
 */
#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include <glib-unix.h>

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "wireframe.h"

#define FPS 30
#define MESH_PT 96
#define AUDIO_PT 97
/* RFC 6051 rapid sync: the NTP-64 header extension on both streams (the
 * payloaders add it from the caps, the receiver's rtpbin syncs from it
 * before any sender report) */
#define NTP64_URI "urn:ietf:params:rtp-hdrext:ntp-64"
#define NTP64_ID "1"
#define NTP64_CAPS "application/x-rtp,extmap-" NTP64_ID "=(string)" NTP64_URI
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
 * about one regular report every 40 ms (setup_rtx_receiver_session) */
#define RTX_RTCP_BW 40000
#define AUDIO_RATE 48000
/* audiotestsrc puts tick n at sample n * interval - samplesperbuffer, one
 * buffer early; timestamp-offset of one buffer puts the ticks on the 0.3 s
 * grid of the mesh frames (pipelines/sender.sh does the same). A live
 * audiotestsrc ignores timestamp-offset, so the sources are not live: the
 * udpsinks (sync=true) pace them on the clock, and both start at 0. */
#define AUDIO_SPB 480u
#define AUDIO_SHIFT ((guint64) AUDIO_SPB * GST_SECOND / AUDIO_RATE)
#define MAX_ONSETS 512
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
  guint port;                   /* mesh RTP; +1 RTCP, +2/+3 audio, +5/+7 RTCP back */
  const gchar *pay, *depay, *encoding;
  guint key_int;
  gboolean pli;
  guint fec;                    /* ULP FEC percentage, 0 = off */
  gboolean rtx;
  const gchar *key_tx, *key_rx; /* SRTP master keys (60 hex digits) */
  gdouble loss, burst;          /* Gilbert loss on the mesh RTP path, percent */
  guint64 seed;
  gdouble drop_at, drop_ms;     /* a timed burst: every mesh packet in it dropped */
  gdouble join_at;              /* the receiver hears nothing before (s) */
  gdouble e2e_mean, e2e_max;    /* sender capture -> receiver render, ms */
  GstClockTime rx_latency;      /* the receiver pipeline's latency */
  GstClockTime join_first;      /* running time of the first decoded frame */
  guint delay_ms, jitter_ms;    /* netsim on the mesh RTP path */
  guint adelay_ms, ajitter_ms;  /* netsim on the audio RTP path */
  gboolean audio;
  gdouble seconds;
  guint latency;
  gchar label[64];

  /* pipelines */
  GstElement *tx, *rx, *fecdec;
  GstElement *rtxsend, *rtxrecv, *jbuf;   /* RTX elements, mesh jitterbuffer */
  /* their counters, read before the receiver stops (a state change to NULL
   * resets some) */
  guint64 jb_lost, jb_rtx, jb_rtx_ok;
  guint rtx_requests, rtx_packets, rtx_assoc;
  gboolean failed;
  gchar *error;
  GstClockTime t0_mesh, t0_audio; /* sender PTS of frame 0 and sample 0 */
  gdouble tx_tick;              /* sender PTS of the first tick onset, s */
  guint tx_silent;

  /* reference */
  WfSynth *synth;
  const WfScene *scene;
  float *orig;
  WfMetrics *metrics;
  guint32 max_frames;
  guint32 up_off, up_n, lo_off, lo_n;   /* lip nodes */

  /* mesh receive state (the mesh streaming thread only) */
  NtpEntry mring[RING];
  guint mring_n;
  gint64 in_k, k_base;          /* last coded frame's sender index */
  guint32 last_number;
  gboolean have_number, in_key;
  GstClockTime in_pts;
  GstSegment mseg;
  guint64 decoded, concealed, i_frames, received_frames;
  gdouble snap_sum, snap_max;   /* decoded PTS - coded PTS, ms */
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
  guint silent;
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
ring_put (NtpEntry * ring, guint * n, GstClockTime pts, guint64 ntp)
{
  ring[*n % RING].pts = pts;
  ring[*n % RING].ntp = ntp;
  (*n)++;
}

/* NTP of the RTP packet with this PTS (the depayloaders keep the PTS of the
 * packets), or 0. */
static guint64
ring_get (const NtpEntry * ring, guint n, GstClockTime pts)
{
  for (guint i = 0; i < MIN (n, RING); i++) {
    const NtpEntry *e = &ring[(n - 1 - i) % RING];

    if (e->pts == pts)
      return e->ntp;
  }
  return 0;
}

static guint64
buffer_ntp (GstBuffer * buf)
{
  static GstCaps *ntp_caps = NULL;
  GstReferenceTimestampMeta *m;

  if (g_once_init_enter (&ntp_caps))
    g_once_init_leave (&ntp_caps, gst_caps_new_empty_simple ("timestamp/x-ntp"));
  m = gst_buffer_get_reference_timestamp_meta (buf, ntp_caps);
  return m ? m->timestamp : 0;
}

static gdouble
lip_gap (const Session * s, const float *f)
{
  gdouble up = 0, lo = 0;

  for (guint32 i = 0; i < s->up_n; i++)
    up += f[3 * (s->up_off + i) + 1];
  for (guint32 i = 0; i < s->lo_n; i++)
    lo += f[3 * (s->lo_off + i) + 1];
  return up / s->up_n - lo / s->lo_n;
}

/* Mouth-opening onsets in a lip-gap track: frame k where the lips, shut,
 * start to part and open clearly within the next 6 frames. Only frames with
 * ok[k] (when ok is given) count. Returns the number written to out. */
static guint
detect_onsets (const gdouble * g, const guint8 * ok, guint n, gdouble step,
    gdouble open, guint * out, guint max)
{
  guint found = 0;

  for (guint k = 1; k + 6 < n && found < max; k++) {
    gdouble peak = g[k + 1];
    gboolean usable = TRUE;

    for (guint j = k - 1; j <= k + 6 && ok; j++)
      usable &= ok[j] != 0;
    if (!usable)
      continue;
    for (guint j = k + 2; j <= k + 6; j++)
      peak = MAX (peak, g[j]);
    if (g[k + 1] - g[k] > step && g[k] - g[k - 1] <= step
        && peak - g[k] > open)
      out[found++] = k;
  }
  return found;
}

/* ------------------------------------------------------------- probes */

static GstPadProbeReturn
on_mesh_rtp (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  guint64 ntp = buffer_ntp (buf);

  if (ntp)
    ring_put (s->mring, &s->mring_n, GST_BUFFER_PTS (buf), ntp);
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
on_audio_rtp (GstPad * pad, GstPadProbeInfo * info, gpointer data)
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
on_coded (GstPad * pad, GstPadProbeInfo * info, gpointer data)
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
          GST_FORMAT_TIME, s->in_pts) / GST_SECOND;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

static GstClockTime rx_now (Session * s);

/* The synth frame of the first mesh frame sent: 0, except for a live
 * wftestsrc started after running time 0, which starts at the frame of the
 * running time. */
static guint64
synth_k0 (const Session * s)
{
  if (!opt_live || !GST_CLOCK_TIME_IS_VALID (s->t0_mesh))
    return 0;
  return gst_util_uint64_scale_round (s->t0_mesh, FPS, GST_SECOND);
}

static GstPadProbeReturn
on_decoded (GstPad * pad, GstPadProbeInfo * info, gpointer data)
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
  k = s->in_k + (gint64) llround (((gdouble) GST_BUFFER_PTS (buf) -
          (gdouble) s->in_pts) * FPS / GST_SECOND);
  from_input = k == s->in_k;
  if (k < 0 || k >= s->max_frames || k <= s->last_k)
    return GST_PAD_PROBE_OK;
  if (s->first_k < 0)
    s->first_k = k;
  s->last_k = k;
  if (from_input && !GST_CLOCK_TIME_IS_VALID (s->join_first))
    s->join_first = rx_now (s);
  if (from_input) {
    gdouble d = ((gdouble) GST_BUFFER_PTS (buf) - (gdouble) s->in_pts) /
        GST_MSECOND;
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
          - s->impaired_since) / GST_MSECOND;
  }

  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  if (map.size == 12u * s->scene->num_vertices) {
    const float *f = (const float *) map.data;

    /* PSNR over the same window of sender frames in every session, half a
     * second in from both ends, so that runs compare */
    if (k >= FPS / 2 && k < (gint64) (s->seconds * FPS) - FPS / 2) {
      wf_synth_frame (s->synth, (uint64_t) (k + synth_k0 (s)), s->orig);
      wf_metrics_add (s->metrics, s->orig, f, NULL);
    }
    s->gap[k] = lip_gap (s, f);
    s->clean[k] = from_input && !s->impaired;
    s->rt_m[k] = (gdouble) gst_segment_to_running_time (&s->mseg,
        GST_FORMAT_TIME, GST_BUFFER_PTS (buf)) / GST_SECOND;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

/* Decoded audio (S16LE mono): tick onsets after >= 50 ms of silence, with
 * the sine's phase taken back to its zero crossing. */
static GstPadProbeReturn
on_audio (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf;
  GstMapInfo map;
  guint64 ntp;
  const gint16 *x;
  const gdouble amp = 0.8 * 32767.0, thr = 0.05 * amp;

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
  x = (const gint16 *) map.data;
  for (gsize i = 0; i < map.size / 2; i++) {
    gdouble v = fabs ((gdouble) x[i]);

    if (v < thr) {
      s->silent++;
      continue;
    }
    if (s->silent >= AUDIO_RATE / 20 && ntp && s->ticks < MAX_ONSETS) {
      gdouble back = asin (MIN (1.0, v / amp)) / (2 * G_PI * 1000.0);
      gdouble dt = (gdouble) i / AUDIO_RATE - back;

      s->tick_ntp[s->ticks] = (gdouble) ntp / GST_SECOND + dt;
      s->tick_rt[s->ticks] = (gdouble) gst_segment_to_running_time (&s->aseg,
          GST_FORMAT_TIME, GST_BUFFER_PTS (buf)) / GST_SECOND + dt;
      s->ticks++;
    }
    s->silent = 0;
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

/* The sender's audio: where the first tick after silence really starts
 * (s of running time), to place the tick grid against the mesh frames. */
static GstPadProbeReturn
on_sender_audio (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Session *s = data;
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  GstMapInfo map;
  const gint16 *x;
  const gdouble amp = 0.8 * 32767.0;

  if (!isnan (s->tx_tick) || !gst_buffer_map (buf, &map, GST_MAP_READ))
    return GST_PAD_PROBE_OK;
  x = (const gint16 *) map.data;
  for (gsize i = 0; i < map.size / 2 && isnan (s->tx_tick); i++) {
    gdouble v = fabs ((gdouble) x[i]);

    if (v < 0.05 * amp) {
      s->tx_silent++;
    } else {
      if (s->tx_silent >= AUDIO_RATE / 20)
        s->tx_tick = (gdouble) GST_BUFFER_PTS (buf) / GST_SECOND +
            (gdouble) i / AUDIO_RATE - asin (MIN (1.0, v / amp)) /
            (2 * G_PI * 1000.0);
      s->tx_silent = 0;
    }
  }
  gst_buffer_unmap (buf, &map);
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
on_sender_first (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  GstClockTime *t0 = data;

  *t0 = GST_BUFFER_PTS (GST_PAD_PROBE_INFO_BUFFER (info));
  return GST_PAD_PROBE_REMOVE;
}

/* A timed burst: drops every mesh packet whose arrival (running time) lies
 * in [drop_at, drop_at + drop_ms). */
static GstPadProbeReturn
on_drop (GstPad * pad, GstPadProbeInfo * info, gpointer data)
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
      && now < (GstClockTime) ((s->drop_at + s->drop_ms / 1000.0) * GST_SECOND)) {
    s->dropped++;
    return GST_PAD_PROBE_DROP;
  }
  return GST_PAD_PROBE_OK;
}

/* The receiver's running time now, or NONE. */
static GstClockTime
rx_now (Session * s)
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

/* A late join: nothing reaches the receiver before join_at. */
static GstPadProbeReturn
on_join (GstPad * pad, GstPadProbeInfo * info, gpointer data)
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
on_request_pt_map (GstElement * rtpbin, guint session, guint pt, gpointer data)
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
rtx_bin (const gchar * factory, GstElement ** keep)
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
  if (g_object_class_find_property (G_OBJECT_GET_CLASS (rtx),
          "max-size-time"))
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
on_aux_sender (GstElement * rtpbin, guint session, gpointer data)
{
  Session *s = data;

  return session == 0 ? rtx_bin ("rtprtxsend", &s->rtxsend) : NULL;
}

static GstElement *
on_aux_receiver (GstElement * rtpbin, guint session, gpointer data)
{
  Session *s = data;

  return session == 0 ? rtx_bin ("rtprtxreceive", &s->rtxrecv) : NULL;
}

/* rtpbin puts the FEC decoder after the jitterbuffer; it rebuilds lost
 * packets from the session's rtpstorage when the jitterbuffer says they are
 * lost, and eats the FEC packets. */
static GstElement *
on_fec_decoder (GstElement * rtpbin, guint session, gpointer data)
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
on_new_jitterbuffer (GstElement * rtpbin, GstElement * jbuf, guint session,
    guint ssrc, gpointer data)
{
  Session *s = data;

  if (session == 0 && !s->jbuf)
    s->jbuf = gst_object_ref (jbuf);
}

static GstCaps *
on_request_key (GstElement * dec, guint ssrc, gpointer data)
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
  caps = gst_caps_new_simple ("application/x-srtp", "srtp-key",
      GST_TYPE_BUFFER, buf, "srtp-cipher", G_TYPE_STRING, "aes-128-icm",
      "srtp-auth", G_TYPE_STRING, "hmac-sha1-80", "srtcp-cipher",
      G_TYPE_STRING, "aes-128-icm", "srtcp-auth", G_TYPE_STRING,
      "hmac-sha1-80", NULL);
  gst_buffer_unref (buf);
  return caps;
}

static void
on_rx_pad (GstElement * rtpbin, GstPad * pad, gpointer data)
{
  Session *s = data;
  gchar *name = gst_pad_get_name (pad);
  const gchar *target = NULL;
  GstPadProbeCallback cb = NULL;

  if (g_str_has_prefix (name, "recv_rtp_src_0_")
      && g_str_has_suffix (name, "_" G_STRINGIFY (MESH_PT))) {
    target = "mdepay";
    cb = on_mesh_rtp;
  } else if (g_str_has_prefix (name, "recv_rtp_src_1_")
      && g_str_has_suffix (name, "_" G_STRINGIFY (AUDIO_PT))) {
    target = "adepay";
    cb = on_audio_rtp;
  }
  if (target) {
    GstElement *e = gst_bin_get_by_name (GST_BIN (s->rx), target);
    GstPad *sink = e ? gst_element_get_static_pad (e, "sink") : NULL;

    if (sink && !gst_pad_is_linked (sink)) {
      gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, cb, s, NULL);
      gst_pad_link (pad, sink);
    }
    if (sink)
      gst_object_unref (sink);
    if (e)
      gst_object_unref (e);
  } else if (g_str_has_prefix (name, "recv_rtp_src_")) {
    /* another payload type (FEC that nothing consumed): count it out */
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
check_key (const gchar * key)
{
  if (!key)
    return TRUE;
  if (strlen (key) != 60)
    return FALSE;
  for (const gchar * c = key; *c; c++)
    if (!g_ascii_isxdigit (*c))
      return FALSE;
  return TRUE;
}

static gchar *
sender_desc (const Session * s)
{
  GString *d = g_string_new (NULL);
  const gchar *profile = s->pli || s->rtx ? "avpf" : "avp";

  /* sender reports map capture times: the sources' latencies differ */
  g_string_append_printf (d, "rtpbin name=rb rtp-profile=%s "
      "rtcp-sync-send-time=false ", profile);
  if (s->fec)
    g_string_append_printf (d, "fec-encoders=\"fec,0=(string)\\\"rtpulpfecenc"
        "\\\\ percentage\\\\=%u\\\\ pt\\\\=%u\\\";\" ", s->fec, FEC_PT);
  g_string_append_printf (d,
      "wftestsrc name=msrc seed=1%s ! wfenc key-int-max=%u ! "
      "%s name=pay pt=%u ssrc=%u%s ! " NTP64_CAPS " ! clocksync name=mpace ",
      opt_live ? " is-live=true" : "", s->key_int,
      s->pay, MESH_PT, MESH_SSRC,
      /* the model before every I-frame: a receiver that lost the first one
       * starts at the next I-frame, PLI or not */
      strcmp (s->pay, "rtpwfpay") ? "" : " config-interval=-1");
  if (s->key_tx)
    g_string_append_printf (d, "srtpenc name=enc key=%s ", s->key_tx);
  /* mpace ! rb.send_rtp_sink_0 and rb.send_rtp_src_0 ! mout are linked
   * after the rtpbin signals are connected: the pad request makes the RTX
   * bin. The mesh is paced on the clock before rtpbin, not by a syncing
   * udpsink: a udpsink waiting for the next media packet's time would hold
   * back the retransmissions that rtprtxsend pushes in between */
  g_string_append_printf (d, "identity name=mout ! %s udpsink host=127.0.0.1 "
      "port=%u sync=false ", s->key_tx ? "enc.rtp_sink_0 enc.rtp_src_0 !" : "",
      s->port);
  g_string_append_printf (d, "rb.send_rtcp_src_0 ! %s udpsink host=127.0.0.1 "
      "port=%u sync=false async=false ",
      s->key_tx ? "enc.rtcp_sink_0 enc.rtcp_src_0 !" : "", s->port + 1);
  g_string_append_printf (d, "udpsrc address=127.0.0.1 port=%u %s ! "
      "rb.recv_rtcp_sink_0 ", s->port + 5,
      s->key_tx ? "caps=application/x-srtcp ! srtpdec name=dec ! "
      "application/x-rtcp" : "");
  if (s->audio)
    g_string_append_printf (d,
        "audiotestsrc name=asrc wave=ticks%s "
        "tick-interval=300000000 freq=1000 volume=0.8 samplesperbuffer=%u timestamp-offset=%" G_GUINT64_FORMAT " ! "
        "audio/x-raw,rate=%u,channels=1 ! audioconvert name=aconv ! "
        "audio/x-raw,format=S16LE ! audioconvert ! rtpL16pay pt=%u ! "
        NTP64_CAPS " ! rb.send_rtp_sink_1 "
        "rb.send_rtp_src_1 ! udpsink host=127.0.0.1 port=%u "
        "rb.send_rtcp_src_1 ! udpsink host=127.0.0.1 port=%u sync=false "
        "async=false udpsrc address=127.0.0.1 port=%u ! rb.recv_rtcp_sink_1 ",
        opt_live_audio ? " is-live=true" : "", AUDIO_SPB, AUDIO_SHIFT, AUDIO_RATE,
        AUDIO_PT, s->port + 2, s->port + 3, s->port + 7);
  return g_string_free (d, FALSE);
}

static gchar *
receiver_desc (const Session * s)
{
  GString *d = g_string_new (NULL);
  GstCaps *caps = pt_caps (MESH_PT);
  gchar *cs, *anet;
  const gchar *profile = s->pli || s->rtx ? "avpf" : "avp";

  gst_caps_set_simple (caps, "payload", G_TYPE_INT, MESH_PT,
      "extmap-" NTP64_ID, G_TYPE_STRING, NTP64_URI, NULL);
  if (s->pli)
    gst_caps_set_simple (caps, "rtcp-fb-nack-pli", G_TYPE_BOOLEAN, TRUE, NULL);
  if (s->rtx)
    gst_caps_set_simple (caps, "rtcp-fb-nack", G_TYPE_BOOLEAN, TRUE, NULL);
  if (s->key_rx)
    gst_structure_set_name (gst_caps_get_structure (caps, 0),
        "application/x-srtp");
  cs = gst_caps_to_string (caps);
  gst_caps_unref (caps);

  anet = s->adelay_ms || s->ajitter_ms ?
      g_strdup_printf ("netsim min-delay=%u max-delay=%u "
      "delay-probability=1.0 allow-reordering=false !", s->adelay_ms,
      s->adelay_ms + s->ajitter_ms) : g_strdup ("");
  g_string_append_printf (d, "rtpbin name=rb rtp-profile=%s latency=%u "
      "do-lost=true add-reference-timestamp-meta=true min-ts-offset=500000%s "
      "buffer-mode=%s ", profile,
      s->latency, s->rtx ? " do-retransmission=true" : "", opt_buffer_mode);
  g_string_append_printf (d, "udpsrc name=mudp address=127.0.0.1 port=%u "
      "caps=\"%s\" ! ", s->port, cs);
  if (s->key_rx)
    g_string_append (d, "srtpdec name=dec ! ");
  if (s->delay_ms || s->jitter_ms)
    g_string_append_printf (d, "netsim min-delay=%u max-delay=%u "
        "delay-probability=1.0 allow-reordering=false ! ", s->delay_ms,
        s->delay_ms + s->jitter_ms);
  if (s->loss > 0)
    g_string_append_printf (d, "gilbertloss loss-rate=%g burst-length=%g "
        "seed=%" G_GUINT64_FORMAT " mark-discont=false ! ", s->loss, s->burst,
        s->seed);
  g_string_append (d, "identity name=min ");
  if (s->key_rx)
    g_string_append_printf (d, "udpsrc address=127.0.0.1 port=%u "
        "caps=application/x-srtcp ! dec.rtcp_sink dec.rtcp_src ! "
        "rb.recv_rtcp_sink_0 ", s->port + 1);
  else
    g_string_append_printf (d, "udpsrc name=mrtcp address=127.0.0.1 "
        "port=%u ! rb.recv_rtcp_sink_0 ", s->port + 1);
  if (s->key_rx)
    g_string_append_printf (d, "srtpenc name=enc key=%s rb.send_rtcp_src_0 ! "
        "enc.rtcp_sink_0 enc.rtcp_src_0 ! ", s->key_rx);
  else
    g_string_append (d, "rb.send_rtcp_src_0 ! ");
  g_string_append_printf (d, "udpsink host=127.0.0.1 port=%u sync=false "
      "async=false ", s->port + 5);
  g_string_append_printf (d, "%s name=mdepay ! wfdec name=wdec ! "
      "fakesink name=msink sync=true ", s->depay);
  if (s->audio)
    g_string_append_printf (d, "udpsrc name=audp address=127.0.0.1 port=%u "
        "caps=\"application/x-rtp,media=audio,clock-rate=%u,"
        "encoding-name=L16,channels=1,payload=%u,extmap-" NTP64_ID
        "=(string)" NTP64_URI "\" ! %s rb.recv_rtp_sink_1 "
        "udpsrc name=artcp address=127.0.0.1 port=%u ! rb.recv_rtcp_sink_1 "
        "rb.send_rtcp_src_1 ! udpsink host=127.0.0.1 port=%u sync=false "
        "async=false rtpL16depay name=adepay ! audioconvert ! "
        "audio/x-raw,format=S16LE ! fakesink name=asink sync=true ",
        s->port + 2, AUDIO_RATE, AUDIO_PT, anet, s->port + 3, s->port + 7);
  g_free (anet);
  g_free (cs);
  return g_string_free (d, FALSE);
}

static void
add_probe (GstElement * bin, const gchar * name, const gchar * pad,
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

static void
set_rtcp_interval (GstElement * pipeline, guint sessions, guint64 ms)
{
  GstElement *rb = gst_bin_get_by_name (GST_BIN (pipeline), "rb");

  for (guint i = 0; i < sessions && rb; i++) {
    GObject *sess = NULL;

    g_signal_emit_by_name (rb, "get-internal-session", i, &sess);
    if (sess) {
      /* sender reports early and often, so sync starts within a second */
      g_object_set (sess, "rtcp-min-interval", ms * GST_MSECOND, NULL);
      g_object_unref (sess);
    }
  }
  if (rb)
    gst_object_unref (rb);
}

/* The receiver's mesh session when it asks for retransmissions. AVPF lets
 * it send one early RTCP packet (NACKs) per regular interval; any further
 * NACK waits for the next regular packet. That interval follows the RTCP
 * bandwidth, which rtpsession derives from at least 64 kbit/s of session
 * bandwidth (5%: some 0.5 s for two members), far longer than the
 * jitterbuffer latency: so the RTCP bandwidth is set absolutely
 * (rtcp-fraction above 1; rtpsession's interval arithmetic counts it in
 * bits per second). The retransmission stream has its own SSRC, which
 * rtpsession would hold on probation until a second packet of it arrives:
 * packets from new SSRCs are taken at once. */
static void
setup_rtx_receiver_session (GstElement * pipeline)
{
  GstElement *rb = gst_bin_get_by_name (GST_BIN (pipeline), "rb");
  GObject *sess = NULL;

  if (rb)
    g_signal_emit_by_name (rb, "get-internal-session", 0, &sess);
  if (sess) {
    g_object_set (sess, "rtcp-fraction", (gdouble) RTX_RTCP_BW, "probation",
        0u, NULL);
    g_object_unref (sess);
  }
  if (rb)
    gst_object_unref (rb);
}

/* Links an element of the pipeline to a request pad of its rtpbin. */
static gboolean
link_rtpbin (GstElement * pipeline, const gchar * name, const gchar * pad,
    const gchar * rb_pad)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipeline), name);
  GstElement *rb = gst_bin_get_by_name (GST_BIN (pipeline), "rb");
  gboolean ok = e && rb;

  if (ok && g_str_has_suffix (pad, "src"))
    ok = gst_element_link_pads (e, pad, rb, rb_pad);
  else if (ok)
    ok = gst_element_link_pads (rb, rb_pad, e, pad);
  if (e)
    gst_object_unref (e);
  if (rb)
    gst_object_unref (rb);
  return ok;
}

static gboolean
session_build (Session * s, gchar ** err)
{
  GError *e = NULL;
  gchar *d;
  GstElement *rb, *dec;
  gint status;
  guint32 up = G_MAXUINT32, lo = G_MAXUINT32;

  s->synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 1, FPS, &status);
  if (!s->synth) {
    *err = g_strdup_printf ("synth: %s", wf_strerror (status));
    return FALSE;
  }
  s->scene = wf_synth_scene (s->synth);
  for (guint32 i = 0; i < s->scene->num_nodes; i++) {
    if (!strcmp (s->scene->nodes[i].name, "UpperLip"))
      up = i;
    if (!strcmp (s->scene->nodes[i].name, "LowerLip"))
      lo = i;
  }
  if (up == G_MAXUINT32 || lo == G_MAXUINT32) {
    *err = g_strdup ("the talking head has no lip nodes");
    return FALSE;
  }
  s->up_off = wf_scene_node_offset (s->scene, up);
  s->up_n = s->scene->nodes[up].num_vertices;
  s->lo_off = wf_scene_node_offset (s->scene, lo);
  s->lo_n = s->scene->nodes[lo].num_vertices;
  s->max_frames = (guint32) (s->seconds * FPS) + 4 * FPS;
  s->orig = g_new (float, 3 * s->scene->num_vertices);
  s->metrics = wf_metrics_new (s->scene, s->max_frames);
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
  s->in_pts = GST_CLOCK_TIME_NONE;
  gst_segment_init (&s->mseg, GST_FORMAT_TIME);
  gst_segment_init (&s->aseg, GST_FORMAT_TIME);
  if (!s->metrics) {
    *err = g_strdup ("out of memory");
    return FALSE;
  }

  d = sender_desc (s);
  s->tx = gst_parse_launch_full (d, NULL, GST_PARSE_FLAG_FATAL_ERRORS, &e);
  g_free (d);
  if (!s->tx)
    goto parse_error;
  d = receiver_desc (s);
  s->rx = gst_parse_launch_full (d, NULL, GST_PARSE_FLAG_FATAL_ERRORS, &e);
  g_free (d);
  if (!s->rx)
    goto parse_error;

  rb = gst_bin_get_by_name (GST_BIN (s->tx), "rb");
  if (s->rtx)
    g_signal_connect (rb, "request-aux-sender", G_CALLBACK (on_aux_sender), s);
  gst_object_unref (rb);
  if (s->key_tx) {
    dec = gst_bin_get_by_name (GST_BIN (s->tx), "dec");
    g_signal_connect (dec, "request-key", G_CALLBACK (on_request_key),
        (gpointer) s->key_tx);
    gst_object_unref (dec);
  }
  rb = gst_bin_get_by_name (GST_BIN (s->rx), "rb");
  g_signal_connect (rb, "request-pt-map", G_CALLBACK (on_request_pt_map), s);
  if (s->rtx)
    g_signal_connect (rb, "request-aux-receiver",
        G_CALLBACK (on_aux_receiver), s);
  g_signal_connect (rb, "pad-added", G_CALLBACK (on_rx_pad), s);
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
  if (!link_rtpbin (s->tx, "mpace", "src", "send_rtp_sink_0")
      || !link_rtpbin (s->tx, "mout", "sink", "send_rtp_src_0")
      || !link_rtpbin (s->rx, "min", "src", "recv_rtp_sink_0")) {
    *err = g_strdup ("could not link the mesh session to rtpbin");
    return FALSE;
  }
  set_rtcp_interval (s->tx, s->audio ? 2 : 1, 500);
  /* AVPF feedback (NACK, PLI) waits for the receiver's next RTCP slot:
   * keep those short enough for retransmissions to beat the latency */
  set_rtcp_interval (s->rx, s->audio ? 2 : 1, s->rtx ? 50 : 500);
  if (s->rtx)
    setup_rtx_receiver_session (s->rx);

  add_probe (s->tx, "msrc", "src", GST_PAD_PROBE_TYPE_BUFFER,
      on_sender_first, &s->t0_mesh);
  if (s->audio)
    add_probe (s->tx, "asrc", "src", GST_PAD_PROBE_TYPE_BUFFER,
        on_sender_first, &s->t0_audio);
  if (s->audio)
    add_probe (s->tx, "aconv", "src", GST_PAD_PROBE_TYPE_BUFFER,
        on_sender_audio, s);
  add_probe (s->rx, "wdec", "sink", GST_PAD_PROBE_TYPE_BUFFER, on_coded, s);
  add_probe (s->rx, "wdec", "src", GST_PAD_PROBE_TYPE_BUFFER |
      GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_decoded, s);
  if (s->audio)
    add_probe (s->rx, "asink", "sink", GST_PAD_PROBE_TYPE_BUFFER |
        GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_audio, s);
  if (s->drop_ms > 0)
    add_probe (s->rx, "mudp", "src", GST_PAD_PROBE_TYPE_BUFFER, on_drop, s);
  if (s->join_at > 0) {
    const gchar *srcs[] = { "mudp", "mrtcp", "audp", "artcp" };

    for (guint i = 0; i < G_N_ELEMENTS (srcs); i++)
      add_probe (s->rx, srcs[i], "src", GST_PAD_PROBE_TYPE_BUFFER, on_join, s);
  }
  return TRUE;

parse_error:
  *err = g_strdup_printf ("pipeline: %s", e ? e->message : "parse error");
  g_clear_error (&e);
  return FALSE;
}

static void
session_free (Session * s)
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
  wf_metrics_free (s->metrics);
  wf_synth_free (s->synth);
  g_free (s->orig);
  g_free (s->gap);
  g_free (s->ntp_m);
  g_free (s->rt_m);
  g_free (s->rt_c);
  g_free (s->clean);
  g_free (s->error);
}

/* ---------------------------------------------------------- running */

static void
session_collect (Session * s)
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
      e2e = ((gdouble) gst_element_get_base_time (s->rx) / GST_SECOND +
          s->rt_m[k] + (gdouble) lat / GST_SECOND) -
          ((gdouble) gst_element_get_base_time (s->tx) / GST_SECOND +
          (gdouble) k / FPS);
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
on_bus (GstBus * bus, GstMessage * msg, gpointer data)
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
run_sessions (Session ** sessions, guint n)
{
  Runner r = { sessions, n, g_main_loop_new (NULL, FALSE), 0 };
  gdouble seconds = 0;
  guint latency = 0;
  GList *watches = NULL;

  for (guint i = 0; i < n; i++) {
    Session *s = sessions[i];
    GstBus *bus = gst_element_get_bus (s->rx);

    watches = g_list_prepend (watches, GUINT_TO_POINTER (gst_bus_add_watch
            (bus, on_bus, s)));
    gst_object_unref (bus);
    bus = gst_element_get_bus (s->tx);
    watches = g_list_prepend (watches, GUINT_TO_POINTER (gst_bus_add_watch
            (bus, on_bus, s)));
    gst_object_unref (bus);
    seconds = MAX (seconds, s->seconds);
    latency = MAX (latency, s->latency);
    if (gst_element_set_state (s->rx, GST_STATE_PLAYING) ==
        GST_STATE_CHANGE_FAILURE) {
      s->failed = TRUE;
      s->error = g_strdup ("the receiver did not start");
    }
  }
  for (guint i = 0; i < n; i++)
    if (gst_element_set_state (sessions[i]->tx, GST_STATE_PLAYING) ==
        GST_STATE_CHANGE_FAILURE && !sessions[i]->failed) {
      sessions[i]->failed = TRUE;
      sessions[i]->error = g_strdup ("the sender did not start");
    }
  g_timeout_add ((guint) (seconds * 1000), on_stop_senders, &r);
  g_timeout_add ((guint) (seconds * 1000) + latency + 600, on_quit, &r);
  g_main_loop_run (r.loop);
  for (guint i = 0; i < n; i++) {
    session_collect (sessions[i]);
    gst_element_set_state (sessions[i]->rx, GST_STATE_NULL);
  }
  for (GList * l = watches; l; l = l->next)
    g_source_remove (GPOINTER_TO_UINT (l->data));
  g_list_free (watches);
  g_main_loop_unref (r.loop);
}

/* ---------------------------------------------------------- reporting */

typedef struct
{
  guint scheduled, mouth, ticks, matched;
  gdouble sender_mean, sender_max;  /* NTP(mouth) - NTP(tick), ms */
  gdouble play_mean, play_max;      /* receiver running-time offset, ms */
  gdouble av_mean, av_max;          /* mouth - tick as played, ms */
  gdouble jb_mean, jb_max;          /* the same with the coded frame's PTS */
  guint schedule_errors;            /* detected onsets off the schedule */
  gdouble skew;                     /* sender: mesh grid - tick grid, ms */
  /* as played, split at 3 s: [0] onsets in the first 3 s, [1] after */
  guint part_n[2];
  gdouble part_sum[2], part_sq[2], part_max[2];
} LipSync;

static void
lipsync_analyse (Session * s, LipSync * ls)
{
  guint n = (guint) MIN ((gint64) s->max_frames, s->last_k + 1);
  gdouble *g0 = g_new (gdouble, s->max_frames);
  guint on0[MAX_ONSETS], on[MAX_ONSETS], n0, n1;
  double sched[MAX_ONSETS];
  gdouble step, open, maxg = 0, ming = G_MAXDOUBLE;
  gdouble skew = 0;
  const long k0 = (long) synth_k0 (s);

  memset (ls, 0, sizeof *ls);
  for (guint k = 0; k < n; k++) {
    wf_synth_frame (s->synth, k + synth_k0 (s), s->orig);
    g0[k] = lip_gap (s, s->orig);
    maxg = MAX (maxg, g0[k]);
    ming = MIN (ming, g0[k]);
  }
  /* thresholds from the original track: a rise of 0.2% of the full opening
   * between two frames starts an opening; 20% within 6 frames confirms it */
  step = 0.002 * (maxg - ming);
  open = 0.2 * (maxg - ming);
  n0 = detect_onsets (g0, NULL, n, step, open, on0, MAX_ONSETS);
  ls->scheduled = wf_synth_mouth_openings (s->synth, (double) n / FPS, sched,
      MAX_ONSETS);
  /* the detector itself must find the schedule on the originals */
  for (guint i = 0; i < n0; i++) {
    gboolean hit = FALSE;

    for (guint j = 0; j < MIN (ls->scheduled, MAX_ONSETS); j++)
      hit |= lround (sched[j] * FPS) - k0 == (long) on0[i];
    ls->schedule_errors += !hit;
  }
  for (guint j = 0; j < MIN (ls->scheduled, MAX_ONSETS); j++) {
    long f = lround (sched[j] * FPS) - k0;
    gboolean found = FALSE;

    if (f < 1 || f + 6 >= (long) n)
      continue;
    for (guint i = 0; i < n0; i++)
      found |= on0[i] == (guint) f;
    ls->schedule_errors += !found;
  }

  n1 = detect_onsets (s->gap, s->clean, n, step, open, on, MAX_ONSETS);
  ls->mouth = n1;
  ls->ticks = s->ticks;
  /* the schedule at the sender: mesh frame k (synth frame k + k0) at
   * t0_mesh + k / FPS, ticks on the grid through the first tick onset
   * actually produced; the mesh grid's origin is where synth frame 0 is */
  if (GST_CLOCK_TIME_IS_VALID (s->t0_mesh) && !isnan (s->tx_tick)) {
    gdouble t0 = (gdouble) s->t0_mesh / GST_SECOND - (gdouble) k0 / FPS;

    skew = t0 - (s->tx_tick - WF_SYNTH_SYLLABLE_INTERVAL *
        round ((s->tx_tick - t0) / WF_SYNTH_SYLLABLE_INTERVAL));
  }
  ls->skew = skew * 1000;
  for (guint i = 0; i < n1; i++) {
    guint k = on[i], best = G_MAXUINT;
    gboolean scheduled = FALSE;
    gdouble d_ntp, d_rt, d_av;

    for (guint j = 0; j < MIN (ls->scheduled, MAX_ONSETS); j++)
      scheduled |= lround (sched[j] * FPS) - k0 == (long) k;
    if (!scheduled)
      ls->schedule_errors++;
    if (isnan (s->ntp_m[k]) || isnan (s->rt_m[k]))
      continue;
    for (guint j = 0; j < s->ticks; j++)
      if (best == G_MAXUINT || fabs (s->tick_ntp[j] - s->ntp_m[k]) <
          fabs (s->tick_ntp[best] - s->ntp_m[k]))
        best = j;
    if (best == G_MAXUINT || fabs (s->tick_ntp[best] - s->ntp_m[k]) > 0.15)
      continue;
    /* at the sender: both onsets on the same 0.3 s grid, apart only by the
     * sources' start skew */
    d_ntp = (s->ntp_m[k] - s->tick_ntp[best] - skew) * 1000;
    /* at the receiver: when the two are played, relative to when the
     * sender says they happened */
    d_rt = ((s->rt_m[k] - s->tick_rt[best]) - (s->ntp_m[k] -
            s->tick_ntp[best])) * 1000;
    /* what a viewer sees: mouth against tick as played */
    d_av = (s->rt_m[k] - s->tick_rt[best] - skew) * 1000;
    {
      const guint part = k >= (guint) MAX (s->first_k, 0) + 3 * FPS;

      ls->part_n[part]++;
      ls->part_sum[part] += d_av;
      ls->part_sq[part] += d_av * d_av;
      ls->part_max[part] = MAX (ls->part_max[part], fabs (d_av));
      if (g_getenv ("WFNETLAB_ONSETS"))
        g_print ("onset: frame %u played at %.3f s, mouth - tick %+.2f ms\n",
            k, s->rt_m[k], d_av);
    }
    ls->matched++;
    ls->av_mean += d_av;
    ls->av_max = MAX (ls->av_max, fabs (d_av));
    d_av = (s->rt_c[k] - s->tick_rt[best] - skew) * 1000;
    ls->jb_mean += d_av;
    ls->jb_max = MAX (ls->jb_max, fabs (d_av));
    ls->sender_mean += d_ntp;
    ls->play_mean += d_rt;
    ls->sender_max = MAX (ls->sender_max, fabs (d_ntp));
    ls->play_max = MAX (ls->play_max, fabs (d_rt));
  }
  if (ls->matched) {
    ls->sender_mean /= ls->matched;
    ls->play_mean /= ls->matched;
    ls->av_mean /= ls->matched;
    ls->jb_mean /= ls->matched;
  }
  g_free (g0);
}

static gdouble
session_psnr (Session * s)
{
  WfMetricsSummary sum;

  wf_metrics_summary (s->metrics, &sum);
  return sum.psnr_frames ? sum.mean_psnr_db : NAN;
}

static GOptionEntry common_entries[] = {
  {"pay", 0, 0, G_OPTION_ARG_STRING, &opt_pay,
      "Mesh payloader (default rtpwfpay)", "ELEMENT"},
  {"depay", 0, 0, G_OPTION_ARG_STRING, &opt_depay,
      "Mesh depayloader (default rtpwfdepay)", "ELEMENT"},
  {"encoding-name", 0, 0, G_OPTION_ARG_STRING, &opt_encoding,
      "Mesh encoding-name in the receive caps (default X-WIREFRAME)", "NAME"},
  {"latency", 0, 0, G_OPTION_ARG_INT, &opt_latency,
      "Receiver jitterbuffer latency in ms (default 200)", "MS"},
  {"seconds", 0, 0, G_OPTION_ARG_DOUBLE, &opt_seconds,
      "Sending time in seconds (default 6)", "S"},
  {"burst", 0, 0, G_OPTION_ARG_DOUBLE, &opt_burst,
      "Mean Gilbert loss burst length in packets (default 3)", "B"},
  {"seed", 0, 0, G_OPTION_ARG_INT64, &opt_seed, "Loss seed (default 1)", "N"},
  G_OPTION_ENTRY_NULL
};

static GOptionEntry run_entries[] = {
  {"port", 0, 0, G_OPTION_ARG_INT, &opt_port,
      "Base UDP port (default: a free one)", "PORT"},
  {"key-int", 0, 0, G_OPTION_ARG_INT, &opt_key_int,
      "wfenc key-int-max (default 0 = first frame only)", "N"},
  {"pli", 0, 0, G_OPTION_ARG_NONE, &opt_pli,
      "AVPF with rtcp-fb-nack-pli: keyframe requests reach the sender", NULL},
  {"fec", 0, 0, G_OPTION_ARG_INT, &opt_fec,
      "ULP FEC (rtpulpfecenc/dec) with this overhead percentage", "PCT"},
  {"rtx", 0, 0, G_OPTION_ARG_NONE, &opt_rtx,
      "Retransmission (rtprtxsend/rtprtxreceive, NACK)", NULL},
  {"srtp-key", 0, 0, G_OPTION_ARG_STRING, &opt_key_tx,
      "SRTP master key of the sender (60 hex digits)", "HEX"},
  {"srtp-rx-key", 0, 0, G_OPTION_ARG_STRING, &opt_key_rx,
      "SRTP key of the receiver (default: the sender's)", "HEX"},
  {"loss", 0, 0, G_OPTION_ARG_DOUBLE, &opt_loss,
      "Gilbert loss rate in percent on the mesh RTP path", "PCT"},
  {"buffer-mode", 0, 0, G_OPTION_ARG_STRING, &opt_buffer_mode,
      "The receiver's rtpbin buffer-mode: slave (rtpbin's default: skew "
      "estimated from arrivals), synced (sender and receiver clocks in step: "
      "one host, NTP/PTP), none, buffer", "MODE"},
  {"join-at", 0, 0, G_OPTION_ARG_DOUBLE, &opt_join_at,
      "The receiver joins late: every packet (RTP and RTCP, both streams) "
      "arriving before S seconds is dropped", "S"},
  {"drop-at", 0, 0, G_OPTION_ARG_DOUBLE, &opt_drop_at,
      "Start of a burst of dropped mesh packets (s of receiver running time)",
      "S"},
  {"drop-ms", 0, 0, G_OPTION_ARG_DOUBLE, &opt_drop_ms,
      "Length of that burst in ms", "MS"},
  {"delay", 0, 0, G_OPTION_ARG_INT, &opt_delay,
      "Extra delay of the mesh RTP path in ms (netsim)", "MS"},
  {"jitter", 0, 0, G_OPTION_ARG_INT, &opt_jitter,
      "Jitter on top of it in ms (netsim uniform)", "MS"},
  {"live", 0, 0, G_OPTION_ARG_NONE, &opt_live,
      "A live wftestsrc at the sender (is-live=true); the ticks stay a "
      "non-live audiotestsrc paced by the clock, on the running time", NULL},
  {"live-audio", 0, 0, G_OPTION_ARG_NONE, &opt_live_audio,
      "Also a live audiotestsrc (its ticks start wherever it starts)", NULL},
  {"audio-delay", 0, 0, G_OPTION_ARG_INT, &opt_adelay,
      "Extra delay of the audio RTP path in ms (netsim)", "MS"},
  {"audio-jitter", 0, 0, G_OPTION_ARG_INT, &opt_ajitter,
      "Jitter on top of it in ms (netsim uniform)", "MS"},
  {"audio", 0, 0, G_OPTION_ARG_NONE, &opt_audio,
      "Send audio ticks (L16) in the same rtpbin and measure lip sync", NULL},
  {"expect-min-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_min_decoded,
      "Fail unless at least N frames were decoded", "N"},
  {"expect-max-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_max_decoded,
      "Fail if more than N frames were decoded", "N"},
  {"expect-max-sync-steady", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_sync_steady,
      "Fail unless every lip-sync offset after the first 3 s is within MS "
      "(and at least 3 onsets matched there)", "MS"},
  {"expect-max-join", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_join,
      "Fail unless the first frame decodes within MS of the join (--join-at)",
      "MS"},
  {"expect-max-recovery", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_recovery,
      "Fail unless every loss recovered within MS", "MS"},
  {"expect-min-psnr", 0, 0, G_OPTION_ARG_DOUBLE, &opt_min_psnr,
      "Fail unless the mean PSNR is at least DB", "DB"},
  {"expect-rtx-recovery", 0, 0, G_OPTION_ARG_NONE, &opt_expect_rtx,
      "With --rtx: also run the same session without RTX (same loss seed) "
        "and fail unless packets were retransmitted in time and the PSNR "
        "is higher than without", NULL},
  {"expect-exact-pts", 0, 0, G_OPTION_ARG_NONE, &opt_expect_pts,
      "Fail unless every decoded frame left wfdec with its input's PTS", NULL},
  {"expect-fec-recovery", 0, 0, G_OPTION_ARG_NONE, &opt_expect_fec,
      "Fail unless the FEC decoder rebuilt at least one packet", NULL},
  {"expect-max-sync", 0, 0, G_OPTION_ARG_DOUBLE, &opt_max_sync,
      "Fail unless every lip-sync offset is within MS", "MS"},
  G_OPTION_ENTRY_NULL
};

static GOptionEntry table_entries[] = {
  {"losses", 0, 0, G_OPTION_ARG_STRING, &opt_losses,
      "Loss rates in percent (default 0,5,10,20)", "LIST"},
  {"fec", 0, 0, G_OPTION_ARG_INT, &opt_fec,
      "FEC overhead percentage of the FEC columns (default 50)", "PCT"},
  {"parallel", 0, 0, G_OPTION_ARG_INT, &opt_parallel,
      "Sessions run at once (default 8)", "N"},
  {"seeds", 0, 0, G_OPTION_ARG_INT, &opt_seeds,
      "Loss seeds per cell, --seed, --seed + 1, ... (default 5)", "N"},
  {"csv", 0, 0, G_OPTION_ARG_NONE, &opt_csv, "Only the CSV", NULL},
  G_OPTION_ENTRY_NULL
};

static void
session_defaults (Session * s)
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
  if (!session_build (&s, &err) || (with_twin && (!twin.port
              || !session_build (&twin, &err)))) {
    g_printerr ("wfnetlab: %s\n", err ? err : "no free ports");
    g_free (err);
    session_free (&s);
    session_free (&twin);
    return 2;
  }
  run_sessions ((Session *[]) { &s, &twin }, with_twin ? 2 : 1);
  if (s.failed || twin.failed) {
    g_printerr ("wfnetlab: %s\n", s.failed ? s.error : twin.error);
    session_free (&s);
    session_free (&twin);
    return 1;
  }
  if (with_twin) {
    twin_psnr = session_psnr (&twin);
    g_print ("without rtx: decoded %" G_GUINT64_FORMAT " concealed %"
        G_GUINT64_FORMAT " mean-psnr %.2f dB, jitterbuffer lost %"
        G_GUINT64_FORMAT " packets\n", twin.decoded, twin.concealed,
        twin_psnr, twin.jb_lost);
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
  if (with_twin && (s.jb_rtx_ok == 0 || s.rtx_assoc == 0
          || !(psnr > twin_psnr))) {
    g_print ("FAIL: no packet retransmitted in time, or the PSNR is not "
        "higher than without RTX\n");
    rc = 1;
  }
  if (s.jbuf)
    g_print ("jitterbuffer: lost %" G_GUINT64_FORMAT " packets, "
        "retransmission requests %" G_GUINT64_FORMAT ", retransmitted in time %"
        G_GUINT64_FORMAT "\n", s.jb_lost, s.jb_rtx, s.jb_rtx_ok);
  if (s.rtxrecv)
    g_print ("rtx: requests %u, RTX packets received %u, associated %u\n",
        s.rtx_requests, s.rtx_packets, s.rtx_assoc);
  if (s.drop_ms > 0)
    g_print ("burst-dropped-packets: %" G_GUINT64_FORMAT "\n", s.dropped);
  g_print ("end-to-end: sender capture to receiver render mean %.1f ms, max "
      "%.1f ms (receiver pipeline latency %.1f ms)\n", s.e2e_mean, s.e2e_max,
      (gdouble) s.rx_latency / GST_MSECOND);
  if (GST_CLOCK_TIME_IS_VALID (s.join_first))
    g_print ("join: first decoded frame at %.1f ms, %.1f ms after the join "
        "(%.1f s)\n", (gdouble) s.join_first / GST_MSECOND,
        (gdouble) s.join_first / GST_MSECOND - s.join_at * 1000, s.join_at);
  if (opt_max_join >= 0 && (!GST_CLOCK_TIME_IS_VALID (s.join_first) ||
          (gdouble) s.join_first / GST_MSECOND - s.join_at * 1000 >
          opt_max_join)) {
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

    lipsync_analyse (&s, &ls);
    g_print ("lipsync: scheduled onsets %u, mouth onsets detected %u "
        "(off schedule %u), ticks %u, matched %u\n", ls.scheduled, ls.mouth,
        ls.schedule_errors, ls.ticks, ls.matched);
    g_print ("sender-schedule: mesh frame grid - tick grid %+.2f ms\n",
        ls.skew);
    g_print ("lipsync-sender: NTP(mouth) - NTP(tick) mean %+.2f ms, max |.| "
        "%.2f ms\n", ls.sender_mean, ls.sender_max);
    g_print ("lipsync-receiver: (running time - NTP) mouth minus tick mean "
        "%+.2f ms, max |.| %.2f ms\n", ls.play_mean, ls.play_max);
    g_print ("lipsync-playout: mouth onset - tick onset as played mean %+.2f "
        "ms, max |.| %.2f ms (frame interval %.1f ms)\n", ls.av_mean,
        ls.av_max, 1000.0 / FPS);
    g_print ("lipsync-jitterbuffer: the same with the coded frames' PTS (wfdec "
        "input) mean %+.2f ms, max |.| %.2f ms\n", ls.jb_mean,
        ls.jb_max);
    for (guint part = 0; part < 2; part++) {
      const guint pn = ls.part_n[part];
      const gdouble mean = pn ? ls.part_sum[part] / pn : 0;
      const gdouble var = pn > 1 ? (ls.part_sq[part] - pn * mean * mean) /
          (pn - 1) : 0;

      g_print ("lipsync-%s: as played mean %+.2f ms, sd %.2f ms, max |.| "
          "%.2f ms, n %u\n", part ? "steady" : "first-3s", mean,
          sqrt (MAX (var, 0)), ls.part_max[part], pn);
    }
    if (opt_max_sync_steady >= 0 && (ls.part_n[1] < 3 || ls.schedule_errors
            || ls.part_max[1] > opt_max_sync_steady)) {
      g_print ("FAIL: lip sync after the first 3 s off by more than %.1f ms, "
          "too few onsets matched, or onsets off the schedule\n",
          opt_max_sync_steady);
      rc = 1;
    }
    if (opt_max_sync >= 0 && (ls.matched < 3 || ls.schedule_errors
            || ls.play_max > opt_max_sync || ls.av_max > opt_max_sync)) {
      g_print ("FAIL: lip sync off by more than %.1f ms, too few onsets "
          "matched, or onsets off the schedule\n", opt_max_sync);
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
cell_stats (Session * cell, guint n, gdouble * mean, gdouble * sd)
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
          guint m = cell_stats (&all[((l * nk + k) * nv + v) * ns], ns,
              &mean, &sd);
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
        ",%" G_GUINT64_FORMAT ",%" G_GUINT64_FORMAT ",%s\n", s->loss,
        kname[(i / (nv * ns)) % nk], s->pli, s->fec, s->seed,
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

/* ------------------------------------------------------------- play */

static gchar **opt_eos_on = NULL;
static gdouble opt_timeout = 0;
static gchar *opt_bye = NULL;

typedef struct
{
  GstElement *pipeline;
  GMainLoop *loop;
  gint pending;                 /* --eos-on sinks still waiting for EOS */
  gboolean eos_sent, failed;
  guint grace;
  gint bye_seen;
} Player;

static gboolean
play_quit (gpointer data)
{
  g_main_loop_quit (((Player *) data)->loop);
  return G_SOURCE_REMOVE;
}

static GstPadProbeReturn
play_on_eos (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Player *p = data;

  if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) != GST_EVENT_EOS)
    return GST_PAD_PROBE_OK;
  /* quit from the main loop, which then stops the pipeline, a moment
   * later: the sink has handled the EOS by then (a wavenc before it has
   * written its header), and a sending rtpbin, which schedules its RTCP BYE
   * when the EOS passes, has sent it (its RTCP output does not always end:
   * rtpsession may make a new internal source after the BYE) */
  if (g_atomic_int_dec_and_test (&p->pending))
    g_timeout_add (250, play_quit, p);
  return GST_PAD_PROBE_REMOVE;
}

static gboolean
play_grace_over (gpointer data)
{
  Player *p = data;

  g_printerr ("wfnetlab play: the sinks did not all reach EOS in time\n");
  p->failed = TRUE;
  p->grace = 0;
  g_main_loop_quit (p->loop);
  return G_SOURCE_REMOVE;
}

/* Sends EOS into the pipeline (to its sources), then allows 5 s for it to
 * reach the sinks. */
static gboolean
play_end (gpointer data)
{
  Player *p = data;

  if (!p->eos_sent) {
    p->eos_sent = TRUE;
    gst_element_send_event (p->pipeline, gst_event_new_eos ());
    p->grace = g_timeout_add_seconds (5, play_grace_over, p);
  }
  return G_SOURCE_REMOVE;
}

/* The sender said BYE (its stream ended): give the jitterbuffers a second
 * to hand out what they hold, then end. */
static void
play_on_bye (GstElement * rtpbin, guint session, guint ssrc, gpointer data)
{
  Player *p = data;

  if (g_atomic_int_compare_and_exchange (&p->bye_seen, 0, 1))
    g_timeout_add (1000, play_end, p);
}

static gboolean
play_on_signal (gpointer data)
{
  play_end (data);
  return G_SOURCE_CONTINUE;
}

static gboolean
play_on_bus (GstBus * bus, GstMessage * msg, gpointer data)
{
  Player *p = data;

  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *e = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &e, &dbg);
    g_printerr ("wfnetlab play: %s: %s (%s)\n", GST_OBJECT_NAME (msg->src),
        e->message, dbg ? dbg : "");
    g_clear_error (&e);
    g_free (dbg);
    p->failed = TRUE;
    g_main_loop_quit (p->loop);
  } else if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS) {
    g_main_loop_quit (p->loop);
  }
  return TRUE;
}

static int
cmd_play (int argc, char **argv)
{
  Player p = { NULL, NULL, 0, FALSE, FALSE, 0, 0 };
  GError *e = NULL;
  GstBus *bus;
  guint watch, sig_int, sig_term, timer = 0;

  if (argc < 2) {
    g_printerr ("wfnetlab play: no pipeline given\n");
    return 2;
  }
  p.pipeline = gst_parse_launchv ((const gchar **) argv + 1, &e);
  if (!p.pipeline || e) {
    g_printerr ("wfnetlab play: %s\n", e ? e->message : "parse error");
    g_clear_error (&e);
    if (p.pipeline)
      gst_object_unref (p.pipeline);
    return 2;
  }
  for (guint i = 0; opt_eos_on && opt_eos_on[i]; i++) {
    GstElement *el = GST_IS_BIN (p.pipeline) ?
        gst_bin_get_by_name (GST_BIN (p.pipeline), opt_eos_on[i]) : NULL;
    GstPad *pad = el ? gst_element_get_static_pad (el, "sink") : NULL;

    if (!pad) {
      g_printerr ("wfnetlab play: no element \"%s\" with a sink pad\n",
          opt_eos_on[i]);
      if (el)
        gst_object_unref (el);
      gst_object_unref (p.pipeline);
      return 2;
    }
    p.pending++;
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, play_on_eos,
        &p, NULL);
    gst_object_unref (pad);
    gst_object_unref (el);
  }
  if (opt_bye) {
    GstElement *rb = GST_IS_BIN (p.pipeline) ?
        gst_bin_get_by_name (GST_BIN (p.pipeline), opt_bye) : NULL;

    if (!rb || !g_signal_lookup ("on-bye-ssrc", G_OBJECT_TYPE (rb))) {
      g_printerr ("wfnetlab play: no rtpbin \"%s\"\n", opt_bye);
      if (rb)
        gst_object_unref (rb);
      gst_object_unref (p.pipeline);
      return 2;
    }
    g_signal_connect (rb, "on-bye-ssrc", G_CALLBACK (play_on_bye), &p);
    gst_object_unref (rb);
  }
  p.loop = g_main_loop_new (NULL, FALSE);
  bus = gst_element_get_bus (p.pipeline);
  watch = gst_bus_add_watch (bus, play_on_bus, &p);
  gst_object_unref (bus);
  sig_int = g_unix_signal_add (SIGINT, play_on_signal, &p);
  sig_term = g_unix_signal_add (SIGTERM, play_on_signal, &p);
  if (opt_timeout > 0)
    timer = g_timeout_add ((guint) (opt_timeout * 1000), play_end, &p);
  if (gst_element_set_state (p.pipeline, GST_STATE_PLAYING) ==
      GST_STATE_CHANGE_FAILURE) {
    g_printerr ("wfnetlab play: the pipeline did not start\n");
    p.failed = TRUE;
  } else {
    g_main_loop_run (p.loop);
  }
  /* stopping finishes the files (wfsink writes the PC2 frame count) */
  gst_element_set_state (p.pipeline, GST_STATE_NULL);
  if (timer && !p.eos_sent)
    g_source_remove (timer);
  if (p.grace)
    g_source_remove (p.grace);
  g_source_remove (sig_int);
  g_source_remove (sig_term);
  g_source_remove (watch);
  g_main_loop_unref (p.loop);
  gst_object_unref (p.pipeline);
  g_strfreev (opt_eos_on);
  g_free (opt_bye);
  return p.failed ? 1 : 0;
}

static GOptionEntry play_entries[] = {
  {"eos-on", 0, 0, G_OPTION_ARG_STRING_ARRAY, &opt_eos_on,
      "End when this element (by name) has had EOS; repeat for several "
        "(default: when the whole pipeline reaches EOS)", "NAME"},
  {"timeout", 0, 0, G_OPTION_ARG_DOUBLE, &opt_timeout,
      "After S seconds send EOS into the pipeline (0 = never)", "S"},
  {"end-on-bye", 0, 0, G_OPTION_ARG_STRING, &opt_bye,
      "Send EOS into the pipeline 1 s after the first RTCP BYE that this "
        "rtpbin (by name) receives", "NAME"},
  G_OPTION_ENTRY_NULL
};

int
main (int argc, char **argv)
{
  GOptionContext *ctx;
  GOptionGroup *group;
  GError *err = NULL;
  const gchar *cmd = argc > 1 ? argv[1] : "";
  int rc;

  if (strcmp (cmd, "run") && strcmp (cmd, "table") && strcmp (cmd, "play")) {
    g_printerr ("usage: wfnetlab run|table|play [options]  (--help after "
        "the command lists them)\n");
    return 2;
  }
  if (!strcmp (cmd, "play")) {
    ctx = g_option_context_new ("-- PIPELINE");
    g_option_context_add_main_entries (ctx, play_entries, NULL);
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
    rc = cmd_play (argc, argv);
    gst_deinit ();
    return rc;
  }
  ctx = g_option_context_new (cmd);
  g_option_context_add_main_entries (ctx, common_entries, NULL);
  group = g_option_group_new (cmd, "Options of this command:", "Show them",
      NULL, NULL);
  g_option_group_add_entries (group, strcmp (cmd, "run") ? table_entries :
      run_entries);
  g_option_context_add_group (ctx, group);
  if (!strcmp (cmd, "table"))
    g_option_context_add_main_entries (ctx, (GOptionEntry[]) {
          {"expect-min-decoded", 0, 0, G_OPTION_ARG_INT64, &opt_min_decoded,
              "Fail unless every session decoded N frames", "N"}, G_OPTION_ENTRY_NULL},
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
