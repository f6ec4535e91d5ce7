/**
 * SECTION:element-rtpwfdepay
 * @title: rtpwfdepay
 * @see_also: rtpwfpay, wfdec
 *
 * Extracts application/x-wireframe-coded frames from RTP packets of the
 * payload format in docs/rtp-payload.md: reassembles fragmented and sliced
 * frames, expands grouped empty frames and takes the scene model from the
 * caps (`config`, base64, from SDP) or from in-band config packets.
 *
 * A receiver that joins in the middle outputs nothing until it has the
 * model and an I-frame, and asks upstream for a key unit meanwhile (rtpbin
 * turns that into an RTCP PLI when the receive caps allow it). A frame with
 * a missing fragment is dropped: the next output is flagged DISCONT and a
 * GAP event covers the lost frame so that wfdec conceals it. A sliced frame
 * with missing slice packets is not lost: once a packet of a later frame
 * (or EOS) shows that no more will come, the slices that arrived go out as
 * one buffer, flagged DISCONT, and wfdec decodes them and conceals only the
 * vertex ranges of the missing ones. A
 * GstRTPPacketLost event (rtpjitterbuffer do-lost=true) becomes a GAP unless
 * the frame it belongs to still completes (a lost config packet, say).
 * Duplicates and frames older than the last one output are dropped;
 * fragments of one frame may arrive in any order (the base class property
 * max-reorder is 0 here so that reordered packets reach the element).
 * Garbage is counted in #GstRtpWfDepay:wf-stats and dropped.
 *
 * Output buffers keep the GstReferenceTimestampMeta of their packets (for
 * lip-sync measurements with rtpbin add-reference-timestamp-meta=true).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 udpsrc port=5004 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-WIREFRAME" ! rtpjitterbuffer do-lost=true ! \
 *     rtpwfdepay ! wfdec ! wfrender ! autovideosink
 * ]|
 */
#include "gstrtpwfdepay.h"
#include "wfcaps.h"
#include "wfutil.h"
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_rtp_wf_depay_debug);
#define GST_CAT_DEFAULT gst_rtp_wf_depay_debug

#define DEFAULT_REQUEST_KEYFRAME TRUE
#define DEFAULT_KEYFRAME_REQUEST_INTERVAL (GST_SECOND / 2)

enum
{
  PROP_0,
  PROP_REQUEST_KEYFRAME,
  PROP_KEYFRAME_REQUEST_INTERVAL,
  PROP_WF_STATS
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("application/x-rtp, media = (string) application, "
        "clock-rate = (int) 90000, "
        "encoding-name = (string) " WF_RTP_ENCODING_NAME));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));

#define gst_rtp_wf_depay_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstRtpWfDepay, gst_rtp_wf_depay,
    GST_TYPE_RTP_BASE_DEPAYLOAD,
    GST_DEBUG_CATEGORY_INIT (gst_rtp_wf_depay_debug, "wfrtpdepay", 0,
        "wireframe RTP depayloader"));
GST_ELEMENT_REGISTER_DEFINE (rtpwfdepay, "rtpwfdepay", GST_RANK_SECONDARY,
    GST_TYPE_RTP_WF_DEPAY);

static void gst_rtp_wf_depay_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_rtp_wf_depay_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);
static void gst_rtp_wf_depay_finalize (GObject * object);
static GstStateChangeReturn gst_rtp_wf_depay_change_state (GstElement *
    element, GstStateChange transition);
static gboolean gst_rtp_wf_depay_set_caps (GstRTPBaseDepayload * depay,
    GstCaps * caps);
static GstBuffer *gst_rtp_wf_depay_process (GstRTPBaseDepayload * depay,
    GstRTPBuffer * rtp);
static gboolean gst_rtp_wf_depay_packet_lost (GstRTPBaseDepayload * depay,
    GstEvent * event);
static gboolean gst_rtp_wf_depay_handle_event (GstRTPBaseDepayload * depay,
    GstEvent * event);

static void
gst_rtp_wf_depay_class_init (GstRtpWfDepayClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstRTPBaseDepayloadClass *depay_class = GST_RTP_BASE_DEPAYLOAD_CLASS (klass);

  gobject_class->set_property = gst_rtp_wf_depay_set_property;
  gobject_class->get_property = gst_rtp_wf_depay_get_property;
  gobject_class->finalize = gst_rtp_wf_depay_finalize;

  g_object_class_install_property (gobject_class, PROP_REQUEST_KEYFRAME,
      g_param_spec_boolean ("request-keyframe", "Request key frame",
          "Ask upstream for a key unit (config + I-frame) while waiting for "
          "the model or an I-frame", DEFAULT_REQUEST_KEYFRAME,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class,
      PROP_KEYFRAME_REQUEST_INTERVAL,
      g_param_spec_uint64 ("keyframe-request-interval",
          "Key frame request interval",
          "Least stream time (ns) between two key unit requests (0 = on "
          "every packet while waiting)", 0, G_MAXUINT64,
          DEFAULT_KEYFRAME_REQUEST_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_WF_STATS,
      g_param_spec_boxed ("wf-stats", "Wireframe statistics",
          "rtpwfdepay-stats: packets, frames, fragments-lost, frames-lost, "
          "partial-frames, slices-lost, config-received, bad-packets, "
          "duplicates, late, skipped, lost-events, keyframe-requests "
          "(guint64 counts; the base class keeps \"stats\")",
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "RTP wireframe depayloader", "Codec/Depayloader/Network/RTP",
      "Extracts coded wireframe animation frames from RTP packets "
      "(reassembly, empty-frame runs, in-band scene model, loss signalling)",
      "gst-wireframe developers");

  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_change_state);
  depay_class->set_caps = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_set_caps);
  depay_class->process_rtp_packet = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_process);
  depay_class->packet_lost = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_packet_lost);
  depay_class->handle_event = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_handle_event);
}

static void
gst_rtp_wf_depay_reset (GstRtpWfDepay * self)
{
  wf_rtp_assembler_reset (self->frame_asm);
  wf_rtp_assembler_reset (self->config_asm);
  wf_rtp_slices_reset (self->slice_asm);
  self->wait_key = TRUE;
  self->last_valid = FALSE;
  self->last_pts = GST_CLOCK_TIME_NONE;
  self->unit_pts = GST_CLOCK_TIME_NONE;
  self->discont = TRUE;
  self->gap_pending = FALSE;
  self->gap_end = GST_CLOCK_TIME_NONE;
  gst_clear_caps (&self->ref_caps);
  self->last_request = GST_CLOCK_TIME_NONE;
}

static void
gst_rtp_wf_depay_init (GstRtpWfDepay * self)
{
  self->request_keyframe = DEFAULT_REQUEST_KEYFRAME;
  self->kf_interval = DEFAULT_KEYFRAME_REQUEST_INTERVAL;
  self->frame_duration = GST_CLOCK_TIME_NONE;
  self->last_pts = GST_CLOCK_TIME_NONE;
  self->unit_pts = GST_CLOCK_TIME_NONE;
  self->last_request = GST_CLOCK_TIME_NONE;
  self->wait_key = TRUE;
  /* let reordered and duplicated packets through: the element tells them
   * apart itself and can still use a reordered fragment */
  g_object_set (self, "max-reorder", 0, NULL);
}

static void
gst_rtp_wf_depay_clear (GstRtpWfDepay * self)
{
  wf_rtp_assembler_free (self->frame_asm);
  self->frame_asm = NULL;
  wf_rtp_assembler_free (self->config_asm);
  self->config_asm = NULL;
  wf_rtp_slices_free (self->slice_asm);
  self->slice_asm = NULL;
  g_clear_pointer (&self->record, g_free);
  self->record_size = 0;
  gst_clear_caps (&self->ref_caps);
}

static void
gst_rtp_wf_depay_finalize (GObject * object)
{
  gst_rtp_wf_depay_clear (GST_RTP_WF_DEPAY (object));
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static GstStructure *
gst_rtp_wf_depay_stats (GstRtpWfDepay * self)
{
  GstStructure *s;

  GST_OBJECT_LOCK (self);
  s = gst_structure_new ("rtpwfdepay-stats",
      "packets", G_TYPE_UINT64, self->packets,
      "frames", G_TYPE_UINT64, self->frames,
      "fragments-lost", G_TYPE_UINT64, self->fragments_lost,
      "frames-lost", G_TYPE_UINT64, self->frames_lost,
      "partial-frames", G_TYPE_UINT64, self->partial_frames,
      "slices-lost", G_TYPE_UINT64, self->slices_lost,
      "config-received", G_TYPE_UINT64, self->config_received,
      "bad-packets", G_TYPE_UINT64, self->bad_packets,
      "duplicates", G_TYPE_UINT64, self->duplicates,
      "late", G_TYPE_UINT64, self->late,
      "skipped", G_TYPE_UINT64, self->skipped,
      "lost-events", G_TYPE_UINT64, self->lost_events,
      "keyframe-requests", G_TYPE_UINT64, self->kf_requests, NULL);
  GST_OBJECT_UNLOCK (self);
  return s;
}

static void
gst_rtp_wf_depay_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_REQUEST_KEYFRAME:
      self->request_keyframe = g_value_get_boolean (value);
      break;
    case PROP_KEYFRAME_REQUEST_INTERVAL:
      self->kf_interval = g_value_get_uint64 (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_rtp_wf_depay_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (object);

  switch (prop_id) {
    case PROP_REQUEST_KEYFRAME:
      GST_OBJECT_LOCK (self);
      g_value_set_boolean (value, self->request_keyframe);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_KEYFRAME_REQUEST_INTERVAL:
      GST_OBJECT_LOCK (self);
      g_value_set_uint64 (value, self->kf_interval);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_WF_STATS:
      g_value_take_boxed (value, gst_rtp_wf_depay_stats (self));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

static GstStateChangeReturn
gst_rtp_wf_depay_change_state (GstElement * element, GstStateChange transition)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    int st_f = WF_OK, st_c = WF_OK, st_s = WF_OK;

    if (!self->frame_asm)
      self->frame_asm = wf_rtp_assembler_new (WF_RTP_MAX_UNIT, &st_f);
    if (!self->config_asm)
      self->config_asm = wf_rtp_assembler_new (WF_RTP_MAX_UNIT, &st_c);
    if (!self->slice_asm)
      self->slice_asm = wf_rtp_slices_new (WF_RTP_MAX_UNIT, &st_s);
    if (!self->frame_asm || !self->config_asm || !self->slice_asm) {
      GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
          ("could not create the reassemblers: %s",
              wf_strerror (st_f != WF_OK ? st_f : st_c != WF_OK ? st_c :
                  st_s)));
      gst_rtp_wf_depay_clear (self);
      return GST_STATE_CHANGE_FAILURE;
    }
    gst_rtp_wf_depay_reset (self);
    GST_OBJECT_LOCK (self);
    self->packets = self->frames = self->fragments_lost = 0;
    self->frames_lost = self->config_received = self->bad_packets = 0;
    self->duplicates = self->late = self->skipped = 0;
    self->lost_events = self->kf_requests = 0;
    self->partial_frames = self->slices_lost = 0;
    GST_OBJECT_UNLOCK (self);
    self->warned = FALSE;
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_rtp_wf_depay_clear (self);
  return ret;
}

#define COUNT(self, field) G_STMT_START { \
    GST_OBJECT_LOCK (self); (self)->field++; GST_OBJECT_UNLOCK (self); \
  } G_STMT_END

static void
gst_rtp_wf_depay_bad (GstRtpWfDepay * self, const gchar * what, int st)
{
  COUNT (self, bad_packets);
  if (!self->warned) {
    self->warned = TRUE;
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Dropped an invalid RTP packet."), ("%s: %s", what, wf_strerror (st)));
  }
  GST_DEBUG_OBJECT (self, "bad packet: %s: %s", what, wf_strerror (st));
}

/* Sends a rate-limited upstream key unit request while waiting. */
static void
gst_rtp_wf_depay_request_key (GstRtpWfDepay * self, GstClockTime pts)
{
  gboolean enabled;
  GstClockTime interval;

  GST_OBJECT_LOCK (self);
  enabled = self->request_keyframe;
  interval = self->kf_interval;
  GST_OBJECT_UNLOCK (self);
  if (!enabled || !wf_gst_key_request_due (&self->last_request, pts, interval))
    return;
  GST_DEBUG_OBJECT (self, "asking for a key unit");
  COUNT (self, kf_requests);
  wf_gst_push_key_request (GST_RTP_BASE_DEPAYLOAD_SINKPAD (self),
      &self->request_count);
}

/* GAP events only after the first output: before it there is no segment
 * and nothing to conceal. */
static void
gst_rtp_wf_depay_push_gap (GstRtpWfDepay * self, GstClockTime ts,
    GstClockTime duration)
{
  GstEvent *seg, *gap;

  if (!GST_CLOCK_TIME_IS_VALID (ts) || !self->last_valid)
    return;
  seg = gst_pad_get_sticky_event (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self),
      GST_EVENT_SEGMENT, 0);
  if (!seg)
    return;
  gst_event_unref (seg);
  GST_DEBUG_OBJECT (self, "gap at %" GST_TIME_FORMAT, GST_TIME_ARGS (ts));
  if (GST_CLOCK_TIME_IS_VALID (self->gap_end) && ts < self->gap_end)
    return;                     /* already covered */
  self->gap_end = ts + (GST_CLOCK_TIME_IS_VALID (duration) ? duration : 1);
  gap = gst_event_new_gap (ts, duration);
  gst_event_set_gap_flags (gap, GST_GAP_FLAG_MISSING_DATA);
  gst_pad_push_event (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self), gap);
}

/* Resolves a pending packet-lost against a frame at `at` that is output
 * or known lost (NONE: end of stream): the jitterbuffer only estimates the
 * time of a lost packet, and the packet may have been a piece of that very
 * frame or a config before it. A loss before the frame becomes a GAP that
 * ends at it, a loss at the frame (within half a frame) is forgotten, a
 * later one stays pending. */
static void
gst_rtp_wf_depay_flush_gap (GstRtpWfDepay * self, GstClockTime at)
{
  GstClockTime duration = self->gap_duration, tol;

  if (!self->gap_pending)
    return;
  tol = GST_CLOCK_TIME_IS_VALID (self->frame_duration) ?
      self->frame_duration / 2 : 0;
  if (GST_CLOCK_TIME_IS_VALID (at)) {
    if (self->gap_ts > at + tol)
      return;
    self->gap_pending = FALSE;
    if (self->gap_ts + tol >= at)
      return;
    if (!GST_CLOCK_TIME_IS_VALID (duration) || self->gap_ts + duration > at)
      duration = at - self->gap_ts;
  }
  self->gap_pending = FALSE;
  if (GST_CLOCK_TIME_IS_VALID (self->last_pts) && self->gap_ts <= self->last_pts)
    return;
  gst_rtp_wf_depay_push_gap (self, self->gap_ts, duration);
}

/* The PTS of the frame at rtptime: the packet's own PTS, unless it strays
 * more than half a frame from where the RTP clock puts it after the last
 * frame output (rtpjitterbuffer clamps late packets to the previous PTS,
 * and wfdec places frames on a regular grid by PTS). Near the RTP time the
 * packet PTS is kept, so that skew correction upstream still applies. */
static GstClockTime
gst_rtp_wf_depay_pts (GstRtpWfDepay * self, guint32 rtptime, GstClockTime pts)
{
  GstClockTime expected, tol;
  gint32 d;

  if (!self->last_valid || !GST_CLOCK_TIME_IS_VALID (self->last_pts))
    return pts;
  d = (gint32) (rtptime - self->last_rtptime);
  if (d <= 0)
    return pts;
  expected = self->last_pts + gst_util_uint64_scale_round ((guint64) d,
      GST_SECOND, WF_RTP_CLOCK_RATE);
  if (!GST_CLOCK_TIME_IS_VALID (pts))
    return expected;
  tol = GST_CLOCK_TIME_IS_VALID (self->frame_duration) ?
      self->frame_duration / 2 : 10 * GST_MSECOND;
  if (pts + tol < expected || pts > expected + tol)
    return expected;
  return pts;
}

/* A fragmented frame that will not complete. */
static void
gst_rtp_wf_depay_unit_lost (GstRtpWfDepay * self, const WfRtpUnit * unit)
{
  GstClockTime ts;

  GST_DEBUG_OBJECT (self, "frame %u lost: %u of %u fragments",
      unit->header.number, unit->received, unit->header.count);
  GST_OBJECT_LOCK (self);
  self->frames_lost++;
  self->fragments_lost += unit->header.count - unit->received;
  GST_OBJECT_UNLOCK (self);
  self->discont = TRUE;
  ts = gst_rtp_wf_depay_pts (self, unit->unit_id, self->unit_pts);
  gst_rtp_wf_depay_flush_gap (self, ts);
  gst_rtp_wf_depay_push_gap (self, ts, self->frame_duration);
}

/* Takes a config record (from the caps or in-band). */
static gboolean
gst_rtp_wf_depay_apply_config (GstRtpWfDepay * self, const guint8 * data,
    gsize size, guint32 crc, gboolean check_crc)
{
  WfRtpConfig cfg;
  WfScene *scene = NULL;
  GstCaps *caps;
  guint32 got;
  int st;

  if (self->record && self->record_size == size
      && memcmp (self->record, data, size) == 0)
    return TRUE;                /* a repeat */
  st = wf_rtp_config_parse (data, size, &cfg, &scene);
  if (st != WF_OK) {
    gst_rtp_wf_depay_bad (self, "config record", st);
    return FALSE;
  }
  got = wf_scene_checksum (scene);
  if (check_crc && got != crc) {
    wf_scene_free (scene);
    gst_rtp_wf_depay_bad (self, "config CRC", WF_ERR_MISMATCH);
    return FALSE;
  }
  caps = wf_gst_caps_new_coded (scene, (gint) cfg.fps_n, (gint) cfg.fps_d,
      cfg.profile, cfg.levels, cfg.range_mode);
  wf_scene_free (scene);
  if (!caps) {
    gst_rtp_wf_depay_bad (self, "config caps", WF_ERR_NOMEM);
    return FALSE;
  }
  GST_INFO_OBJECT (self, "model %08x: %" GST_PTR_FORMAT, got, caps);
  gst_pad_set_caps (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self), caps);
  gst_caps_unref (caps);
  /* frames of a new model are decodable from its first I-frame on */
  if (!self->record || got != self->crc)
    self->wait_key = TRUE;
  g_free (self->record);
  self->record = g_memdup2 (data, size);
  self->record_size = size;
  self->crc = got;
  self->frame_duration = gst_util_uint64_scale (GST_SECOND, cfg.fps_d,
      cfg.fps_n);
  return TRUE;
}

static gboolean
gst_rtp_wf_depay_set_caps (GstRTPBaseDepayload * depay, GstCaps * caps)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  const GstStructure *s = gst_caps_get_structure (caps, 0);
  const gchar *b64 = gst_structure_get_string (s, "config");
  const gchar *crc_str = gst_structure_get_string (s, "model-crc");
  guint64 crc = 0;
  gboolean check = FALSE;
  guchar *record;
  gsize size = 0;

  depay->clock_rate = WF_RTP_CLOCK_RATE;
  if (crc_str) {
    gchar *end = NULL;

    crc = g_ascii_strtoull (crc_str, &end, 16);
    check = end && *end == '\0' && end != crc_str && crc <= G_MAXUINT32;
  }
  if (!b64)
    return TRUE;                /* the model comes in-band */
  record = g_base64_decode (b64, &size);
  if (!record || size == 0) {
    GST_WARNING_OBJECT (self, "the config in the caps is not base64");
    g_free (record);
    return TRUE;
  }
  if (!gst_rtp_wf_depay_apply_config (self, record, size, (guint32) crc, check))
    GST_WARNING_OBJECT (self, "ignoring the config in the caps; waiting for "
        "an in-band one");
  g_free (record);
  return TRUE;
}

/* Adds the reference timestamp of the packet at rtptime to out, shifted by
 * offset ticks (entries of an empty run). */
static void
gst_rtp_wf_depay_ref_meta (GstRtpWfDepay * self, GstBuffer * out,
    guint32 rtptime, guint32 offset)
{
  GstReferenceTimestampMeta *meta;
  GstClockTime shift;

  if (!self->ref_caps || self->ref_rtptime != rtptime)
    return;
  shift = gst_util_uint64_scale_round (offset, GST_SECOND, WF_RTP_CLOCK_RATE);
  meta = gst_buffer_get_reference_timestamp_meta (out, self->ref_caps);
  if (meta)
    meta->timestamp = self->ref_ts + shift;
  else
    gst_buffer_add_reference_timestamp_meta (out, self->ref_caps,
        self->ref_ts + shift, self->ref_duration);
}

/* Checks a complete frame against its payload header and pushes it. */
static GstFlowReturn
gst_rtp_wf_depay_output (GstRtpWfDepay * self, GstBuffer * out,
    gboolean key, guint16 number, gboolean empty_run, guint32 rtptime,
    guint32 offset, GstClockTime pts)
{
  WfFrameType type;
  guint32 fnum = 0;
  GstMapInfo map;
  int st = WF_ERR_CORRUPT;

  if (gst_buffer_map (out, &map, GST_MAP_READ)) {
    st = wf_frame_peek (map.data, map.size, &type, &fnum);
    gst_buffer_unmap (out, &map);
  }
  if (st == WF_OK && ((type == WF_FRAME_I) != key || (fnum & 0xffff) != number
          || (empty_run && type != WF_FRAME_EMPTY)))
    st = WF_ERR_CORRUPT;
  if (st != WF_OK) {
    gst_buffer_unref (out);
    gst_rtp_wf_depay_bad (self, "frame disagrees with its payload header", st);
    return GST_FLOW_OK;
  }
  if (key)
    self->wait_key = FALSE;
  pts = gst_rtp_wf_depay_pts (self, rtptime, pts);
  gst_rtp_wf_depay_flush_gap (self, pts);

  out = gst_buffer_make_writable (out);
  GST_BUFFER_PTS (out) = pts;
  GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (out) = self->frame_duration;
  if (key)
    GST_BUFFER_FLAG_UNSET (out, GST_BUFFER_FLAG_DELTA_UNIT);
  else
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DELTA_UNIT);
  if (self->discont) {
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
    self->discont = FALSE;
  } else {
    GST_BUFFER_FLAG_UNSET (out, GST_BUFFER_FLAG_DISCONT);
  }
  gst_rtp_wf_depay_ref_meta (self, out, rtptime - offset, offset);

  GST_LOG_OBJECT (self, "frame %u (rtptime %u) at %" GST_TIME_FORMAT,
      number, rtptime, GST_TIME_ARGS (pts));
  self->last_valid = TRUE;
  self->last_rtptime = rtptime;
  self->last_pts = pts;
  COUNT (self, frames);
  return gst_rtp_base_depayload_push (GST_RTP_BASE_DEPAYLOAD (self), out);
}

/* Ends the sliced frame in progress: the slices that arrived go out as a
 * partial frame (wfdec conceals the missing vertex ranges); only a frame
 * whose slices do not hold together is lost. */
static GstFlowReturn
gst_rtp_wf_depay_slices_end (GstRtpWfDepay * self)
{
  WfRtpSliceFrame fr;
  const guint8 *data;
  gsize n = 0;
  int r = wf_rtp_slices_finish (self->slice_asm, &fr);

  if (r == 0)
    return GST_FLOW_OK;
  GST_DEBUG_OBJECT (self, "frame %u: %u of %u slices (%u vertices)",
      fr.header.number, fr.received, fr.count, fr.vertices);
  GST_OBJECT_LOCK (self);
  self->slices_lost += fr.count - fr.received;
  GST_OBJECT_UNLOCK (self);
  data = r == 1 ? wf_rtp_slices_data (self->slice_asm, &n) : NULL;
  if (!data) {
    WfRtpUnit unit;

    gst_rtp_wf_depay_bad (self, "slices of one frame", WF_ERR_CORRUPT);
    memset (&unit, 0, sizeof (unit));
    unit.unit_id = fr.unit_id;
    unit.header = fr.header;
    /* counted above as slices, here as a lost frame only */
    unit.header.count = 0;
    unit.received = 0;
    gst_rtp_wf_depay_unit_lost (self, &unit);
    return GST_FLOW_OK;
  }
  COUNT (self, partial_frames);
  self->discont = TRUE;
  return gst_rtp_wf_depay_output (self, gst_buffer_new_memdup (data, n),
      fr.header.key, fr.header.number, FALSE, fr.unit_id, 0, self->unit_pts);
}

/* TRUE when a frame at rtptime comes after the last one output. */
static gboolean
gst_rtp_wf_depay_is_new (GstRtpWfDepay * self, guint32 rtptime)
{
  if (!self->last_valid)
    return TRUE;
  if ((gint32) (rtptime - self->last_rtptime) > 0)
    return TRUE;
  if (rtptime == self->last_rtptime)
    COUNT (self, duplicates);
  else
    COUNT (self, late);
  return FALSE;
}

static void
gst_rtp_wf_depay_config_packet (GstRtpWfDepay * self, const WfRtpHeader * h,
    const guint8 * data, gsize size, guint32 rtptime)
{
  int r = wf_rtp_assembler_add (self->config_asm, rtptime, h, data, size,
      NULL, NULL);
  const guint8 *record;
  gsize record_size = 0;

  if (r < 0) {
    gst_rtp_wf_depay_bad (self, "config packet", r);
    return;
  }
  if (r == WF_RTP_DUPLICATE)
    COUNT (self, duplicates);
  if (r != WF_RTP_COMPLETE)
    return;
  COUNT (self, config_received);
  record = wf_rtp_assembler_data (self->config_asm, &record_size);
  if (record)
    gst_rtp_wf_depay_apply_config (self, record, record_size, h->crc, TRUE);
}

static GstBuffer *
gst_rtp_wf_depay_process (GstRTPBaseDepayload * depay, GstRTPBuffer * rtp)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  GstBuffer *in = rtp->buffer;
  GstClockTime pts = GST_BUFFER_PTS (in);
  guint32 rtptime = gst_rtp_buffer_get_timestamp (rtp);
  const guint8 *payload = gst_rtp_buffer_get_payload (rtp);
  guint size = gst_rtp_buffer_get_payload_len (rtp);
  GstReferenceTimestampMeta *meta;
  WfRtpSliceFrame sframe;
  WfRtpUnit unit;
  WfRtpHeader h;
  gsize hsize = 0;
  int st;

  COUNT (self, packets);
  if (GST_BUFFER_FLAG_IS_SET (in, GST_BUFFER_FLAG_DISCONT))
    self->discont = TRUE;
  /* the base class strips a reference timestamp repeated on the packets of
   * one frame: remember it with its RTP time */
  meta = gst_buffer_get_reference_timestamp_meta (in, NULL);
  if (meta) {
    gst_caps_replace (&self->ref_caps, meta->reference);
    self->ref_ts = meta->timestamp;
    self->ref_duration = meta->duration;
    self->ref_rtptime = rtptime;
  }

  st = payload ? wf_rtp_header_parse (payload, size, &h, &hsize)
      : WF_ERR_CORRUPT;
  if (st != WF_OK) {
    gst_rtp_wf_depay_bad (self, "payload header", st);
    return NULL;
  }

  /* any packet of a later frame ends the fragmented or sliced frame in
   * progress */
  if (wf_rtp_assembler_pending (self->frame_asm, &unit)
      && unit.unit_id != rtptime && (gint32) (rtptime - unit.unit_id) > 0) {
    wf_rtp_assembler_drop (self->frame_asm, NULL);
    gst_rtp_wf_depay_unit_lost (self, &unit);
  }
  if (wf_rtp_slices_pending (self->slice_asm, &sframe)
      && (gint32) (rtptime - sframe.unit_id) > 0)
    gst_rtp_wf_depay_slices_end (self);

  if (h.type == WF_RTP_CONFIG) {
    gst_rtp_wf_depay_config_packet (self, &h, payload + hsize, size - hsize,
        rtptime);
    return NULL;
  }
  if (h.type != WF_RTP_EMPTY_RUN && !gst_rtp_wf_depay_is_new (self, rtptime))
    return NULL;
  if (!self->record || h.config_tag != (self->crc & 0xff)
      || (self->wait_key && !h.key)) {
    /* joining: wait for the model and an I-frame */
    COUNT (self, skipped);
    gst_rtp_wf_depay_request_key (self, pts);
    return NULL;
  }

  switch (h.type) {
    case WF_RTP_FRAME:
      gst_rtp_wf_depay_output (self,
          gst_rtp_buffer_get_payload_subbuffer (rtp, hsize, -1), h.key,
          h.number, FALSE, rtptime, 0, pts);
      break;
    case WF_RTP_FRAGMENT:{
      int r, dropped = 0;
      gboolean first = TRUE;

      if (wf_rtp_assembler_pending (self->frame_asm, &unit)) {
        if ((gint32) (rtptime - unit.unit_id) < 0) {
          /* a fragment of a frame older than the one in progress */
          COUNT (self, late);
          break;
        }
        first = FALSE;
      }
      r = wf_rtp_assembler_add (self->frame_asm, rtptime, &h,
          payload + hsize, size - hsize, &unit, &dropped);
      if (dropped)
        gst_rtp_wf_depay_unit_lost (self, &unit);
      if (r < 0) {
        gst_rtp_wf_depay_bad (self, "fragment", r);
      } else if (r == WF_RTP_DUPLICATE) {
        COUNT (self, duplicates);
      } else {
        if (first || dropped)
          self->unit_pts = pts;
        if (r == WF_RTP_COMPLETE) {
          gsize n = 0;
          const guint8 *data = wf_rtp_assembler_data (self->frame_asm, &n);

          gst_rtp_wf_depay_output (self, gst_buffer_new_memdup (data, n),
              h.key, h.number, FALSE, rtptime, 0, self->unit_pts);
        }
      }
      break;
    }
    case WF_RTP_SLICE:{
      gboolean first = !wf_rtp_slices_pending (self->slice_asm, &sframe);
      int r;

      if (!first && sframe.unit_id != rtptime) {
        /* a slice of a frame older than the one in progress */
        COUNT (self, late);
        break;
      }
      r = wf_rtp_slices_add (self->slice_asm, rtptime, &h, payload + hsize,
          size - hsize, &sframe);
      if (r < 0) {
        gst_rtp_wf_depay_bad (self, "slice packet", r);
        if (!first && !wf_rtp_slices_pending (self->slice_asm, NULL)) {
          /* the last slice came, but the slices do not make one frame */
          memset (&unit, 0, sizeof (unit));
          unit.unit_id = rtptime;
          unit.header = h;
          unit.header.count = 0;
          gst_rtp_wf_depay_unit_lost (self, &unit);
        }
      } else if (r == WF_RTP_DUPLICATE) {
        COUNT (self, duplicates);
      } else {
        if (first)
          self->unit_pts = pts;
        if (r == WF_RTP_COMPLETE) {
          gsize n = 0;
          const guint8 *data = wf_rtp_slices_data (self->slice_asm, &n);

          gst_rtp_wf_depay_output (self, gst_buffer_new_memdup (data, n),
              h.key, h.number, FALSE, rtptime, 0, self->unit_pts);
        }
      }
      break;
    }
    case WF_RTP_EMPTY_RUN:{
      gsize pos = hsize;
      guint i;

      for (i = 0; i < h.count; i++) {
        guint32 offset = 0;
        const guint8 *frame;
        gsize len;
        GstClockTime epts = pts;

        if (wf_rtp_run_entry_next (payload, size, &pos, &offset, &frame,
                &len) != WF_OK)
          break;                /* cannot happen: the parser walked them */
        if (!gst_rtp_wf_depay_is_new (self, rtptime + offset))
          continue;
        if (GST_CLOCK_TIME_IS_VALID (pts))
          epts = pts + gst_util_uint64_scale_round (offset, GST_SECOND,
              WF_RTP_CLOCK_RATE);
        if (gst_rtp_wf_depay_output (self,
                gst_rtp_buffer_get_payload_subbuffer (rtp,
                    (guint) (frame - payload), (guint) len), FALSE,
                (guint16) (h.number + i), TRUE, rtptime + offset, offset,
                epts) != GST_FLOW_OK)
          break;
      }
      break;
    }
    default:
      break;
  }
  return NULL;
}

static gboolean
gst_rtp_wf_depay_packet_lost (GstRTPBaseDepayload * depay, GstEvent * event)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  const GstStructure *s = gst_event_get_structure (event);
  GstClockTime ts = GST_CLOCK_TIME_NONE, duration = GST_CLOCK_TIME_NONE;

  COUNT (self, lost_events);
  self->discont = TRUE;
  if (!gst_structure_get_clock_time (s, "timestamp", &ts)
      || !GST_CLOCK_TIME_IS_VALID (ts))
    return TRUE;
  gst_structure_get_clock_time (s, "duration", &duration);
  GST_DEBUG_OBJECT (self, "packet lost at %" GST_TIME_FORMAT,
      GST_TIME_ARGS (ts));
  /* rtpjitterbuffer reports losses in sequence order: a lost packet of a
   * later frame (its time an estimate: more than half a frame later) ends
   * the frame in progress, as an arriving packet would */
  if (GST_CLOCK_TIME_IS_VALID (self->unit_pts) && ts > self->unit_pts +
      (GST_CLOCK_TIME_IS_VALID (self->frame_duration) ?
          self->frame_duration / 2 : 0)) {
    WfRtpUnit unit;

    if (wf_rtp_slices_pending (self->slice_asm, NULL))
      gst_rtp_wf_depay_slices_end (self);
    if (wf_rtp_assembler_drop (self->frame_asm, &unit))
      gst_rtp_wf_depay_unit_lost (self, &unit);
  }
  if (!self->record || self->wait_key)
    return TRUE;                /* nothing to conceal yet */
  /* decided when the next frame shows whether the lost packet's frame
   * completed anyway */
  if (self->gap_pending && ts > self->gap_ts) {
    /* an earlier loss still pending: it ends where this one starts */
    GstClockTime next = ts;

    gst_rtp_wf_depay_flush_gap (self, next);
  }
  if (self->gap_pending)
    return TRUE;                /* the same (or an earlier) time: merged */
  self->gap_pending = TRUE;
  self->gap_ts = ts;
  self->gap_duration = duration;
  return TRUE;
}

static gboolean
gst_rtp_wf_depay_handle_event (GstRTPBaseDepayload * depay, GstEvent * event)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  WfRtpUnit unit;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_EOS:
      if (wf_rtp_assembler_drop (self->frame_asm, &unit))
        gst_rtp_wf_depay_unit_lost (self, &unit);
      gst_rtp_wf_depay_slices_end (self);
      gst_rtp_wf_depay_flush_gap (self, GST_CLOCK_TIME_NONE);
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_rtp_wf_depay_reset (self);
      break;
    default:
      break;
  }
  return GST_RTP_BASE_DEPAYLOAD_CLASS (parent_class)->handle_event (depay,
      event);
}
