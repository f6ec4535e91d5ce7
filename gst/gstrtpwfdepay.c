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
 * The receive logic (reassembly, the end of a frame, duplicates, late
 * packets, joining, frames of another model, sender restarts) is the core's
 * WfRtpReceiver (codec/rtpreceiver.c); this element maps its output to
 * buffers, caps, GAP events and key unit requests.
 *
 * A receiver that joins in the middle outputs nothing until it has the
 * model and an I-frame, and asks upstream for a key unit meanwhile (rtpbin
 * turns that into an RTCP PLI when the receive caps allow it). A frame
 * leaves with the PTS the jitterbuffer gave its first packet that arrived,
 * so that every lip-sync correction rtpbin makes reaches the sink. Lost
 * frames are not signalled by time: the frame counter of the next frame
 * tells wfdec how many were lost (the frame after a loss is flagged
 * DISCONT, the first of a new stream RESYNC); only frames lost at the end
 * of the stream (GstRTPPacketLost events after the last frame,
 * rtpjitterbuffer do-lost=true) become a GAP event before EOS. A sliced
 * frame with missing slice packets is not lost: once a packet of a later
 * frame, a lost event of a later frame or EOS shows that no more will come,
 * the slices that arrived go out as one buffer and wfdec conceals only the
 * vertex ranges of the missing ones. Fragments of one frame may arrive in
 * any order (the base class property max-reorder is 0 here so that
 * reordered packets reach the element). A frame whose 16-bit model
 * checksum is not the config's (another model, a forged or damaged packet)
 * is counted as foreign-frames and not output, never an error. A new SSRC
 * or an RTP timestamp jump (either way) larger than
 * #GstRtpWfDepay:restart-threshold, confirmed by the next packet, is a
 * sender restart: the new stream is followed from its first I-frame. A
 * config of another model with the stream's SSRC and no restart is held
 * until a frame of that model comes (a forged one does not stop the
 * stream); an empty run above #GstRtpWfDepay:max-empty-run is dropped.
 * Garbage is counted in #GstRtpWfDepay:wf-stats and dropped; frames-lost
 * counts every frame that never came out after the first one output.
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
#include <gst/wireframe/wfinfo.h>
#include "wfutil.h"
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_rtp_wf_depay_debug);
#define GST_CAT_DEFAULT gst_rtp_wf_depay_debug

#define DEFAULT_REQUEST_KEYFRAME TRUE
#define DEFAULT_KEYFRAME_REQUEST_INTERVAL (GST_SECOND / 2)
#define DEFAULT_MAX_EMPTY_RUN WF_RTP_MAX_RUN_DEFAULT
#define DEFAULT_RESTART_THRESHOLD \
  (WF_RTP_RESTART_TICKS_DEFAULT / (WF_RTP_CLOCK_RATE / 1000))

enum
{
  PROP_0,
  PROP_REQUEST_KEYFRAME,
  PROP_KEYFRAME_REQUEST_INTERVAL,
  PROP_RESTART_THRESHOLD,
  PROP_MAX_EMPTY_RUN,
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

static void gst_rtp_wf_depay_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_rtp_wf_depay_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static void gst_rtp_wf_depay_finalize (GObject *object);
static GstStateChangeReturn gst_rtp_wf_depay_change_state (GstElement *element,
    GstStateChange transition);
static gboolean gst_rtp_wf_depay_set_caps (GstRTPBaseDepayload *depay,
    GstCaps *caps);
static GstBuffer *gst_rtp_wf_depay_process (GstRTPBaseDepayload *depay,
    GstRTPBuffer *rtp);
static gboolean gst_rtp_wf_depay_packet_lost (GstRTPBaseDepayload *depay,
    GstEvent *event);
static gboolean gst_rtp_wf_depay_handle_event (GstRTPBaseDepayload *depay,
    GstEvent *event);

static void
gst_rtp_wf_depay_class_init (GstRtpWfDepayClass *klass)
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
          "the model or an I-frame, for a frame of another model, and when "
          "the jitterbuffer reports a lost packet",
          DEFAULT_REQUEST_KEYFRAME,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class,
      PROP_KEYFRAME_REQUEST_INTERVAL,
      g_param_spec_uint64 ("keyframe-request-interval",
          "Key frame request interval",
          "Least stream time (ns) between two key unit requests (0 = on "
          "every packet while waiting)",
          0, G_MAXUINT64, DEFAULT_KEYFRAME_REQUEST_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_RESTART_THRESHOLD,
      g_param_spec_uint ("restart-threshold", "Restart threshold",
          "RTP timestamp jump (ms, either way) that counts as a sender "
          "restart when the next packet confirms it; smaller jumps are "
          "late or reordered packets",
          1, (1u << 30) / 90, DEFAULT_RESTART_THRESHOLD,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_EMPTY_RUN,
      g_param_spec_uint ("max-empty-run", "Max empty run",
          "Most empty frames one EMPTY_RUN packet may carry (rtpwfpay sends "
          "at most its max-empty-run, 64 at most); a run with more, or "
          "reaching further than restart-threshold (and than its frames' "
          "intervals), is dropped whole and counted as runs-refused",
          1, 65535, DEFAULT_MAX_EMPTY_RUN,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_WF_STATS,
      g_param_spec_boxed ("wf-stats", "Wireframe statistics",
          "rtpwfdepay-stats: packets, frames, fragments-lost, frames-lost "
          "(every frame that never came out), partial-frames, slices-lost, "
          "config-received, bad-packets, duplicates, late, skipped, "
          "foreign-frames (another model's checksum), restarts, "
          "lost-events, keyframe-requests, configs-held (another model's "
          "config waiting for a frame of that model), runs-refused "
          "(guint64 counts; the base class keeps \"stats\")",
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "RTP wireframe depayloader", "Codec/Depayloader/Network/RTP",
      "Extracts coded wireframe animation frames from RTP packets "
      "(reassembly, empty-frame runs, in-band scene model, loss signalling)",
      "gst-wireframe developers");

  element_class->change_state = GST_DEBUG_FUNCPTR (
      gst_rtp_wf_depay_change_state);
  depay_class->set_caps = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_set_caps);
  depay_class->process_rtp_packet = GST_DEBUG_FUNCPTR (
      gst_rtp_wf_depay_process);
  depay_class->packet_lost = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_packet_lost);
  depay_class->handle_event = GST_DEBUG_FUNCPTR (gst_rtp_wf_depay_handle_event);
}

static void
gst_rtp_wf_depay_reset (GstRtpWfDepay *self)
{
  wf_rtp_receiver_reset (self->rx);
  gst_clear_caps (&self->ref_caps);
  self->last_request = GST_CLOCK_TIME_NONE;
}

static void
gst_rtp_wf_depay_init (GstRtpWfDepay *self)
{
  self->request_keyframe = DEFAULT_REQUEST_KEYFRAME;
  self->kf_interval = DEFAULT_KEYFRAME_REQUEST_INTERVAL;
  self->restart_ms = DEFAULT_RESTART_THRESHOLD;
  self->max_empty_run = DEFAULT_MAX_EMPTY_RUN;
  self->last_request = GST_CLOCK_TIME_NONE;
  /* let reordered and duplicated packets through: the receiver tells them
   * apart itself and can still use a reordered fragment */
  g_object_set (self, "max-reorder", 0, NULL);
}

static void
gst_rtp_wf_depay_clear (GstRtpWfDepay *self)
{
  wf_rtp_receiver_free (self->rx);
  self->rx = NULL;
  gst_clear_caps (&self->ref_caps);
}

static void
gst_rtp_wf_depay_finalize (GObject *object)
{
  gst_rtp_wf_depay_clear (GST_RTP_WF_DEPAY (object));
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static GstStructure *
gst_rtp_wf_depay_stats (GstRtpWfDepay *self)
{
  GstStructure *s;
  const WfRtpReceiverStats *st = &self->stats;

  GST_OBJECT_LOCK (self);
  s = gst_structure_new ("rtpwfdepay-stats", "packets", G_TYPE_UINT64,
      st->packets, "frames", G_TYPE_UINT64, st->frames, "fragments-lost",
      G_TYPE_UINT64, st->fragments_lost, "frames-lost", G_TYPE_UINT64,
      st->frames_lost, "partial-frames", G_TYPE_UINT64, st->partial_frames,
      "slices-lost", G_TYPE_UINT64, st->slices_lost, "config-received",
      G_TYPE_UINT64, st->configs, "bad-packets", G_TYPE_UINT64, st->bad_packets,
      "duplicates", G_TYPE_UINT64, st->duplicates, "late", G_TYPE_UINT64,
      st->late, "skipped", G_TYPE_UINT64, st->skipped, "foreign-frames",
      G_TYPE_UINT64, st->foreign, "restarts", G_TYPE_UINT64, st->restarts,
      "lost-events", G_TYPE_UINT64, st->lost_notices, "keyframe-requests",
      G_TYPE_UINT64, self->kf_requests, "configs-held", G_TYPE_UINT64,
      st->configs_held, "runs-refused", G_TYPE_UINT64, st->runs_refused, NULL);
  GST_OBJECT_UNLOCK (self);
  return s;
}

/* Copies the receiver's counters for the property (read on any thread). */
static void
gst_rtp_wf_depay_sync_stats (GstRtpWfDepay *self)
{
  guint ms, run;

  GST_OBJECT_LOCK (self);
  wf_rtp_receiver_stats (self->rx, &self->stats);
  ms = self->restart_ms;
  run = self->max_empty_run;
  GST_OBJECT_UNLOCK (self);
  wf_rtp_receiver_set_restart_ticks (self->rx, ms * (WF_RTP_CLOCK_RATE / 1000));
  wf_rtp_receiver_set_max_run (self->rx, run);
}

static void
gst_rtp_wf_depay_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec)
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
    case PROP_RESTART_THRESHOLD:
      self->restart_ms = g_value_get_uint (value);
      break;
    case PROP_MAX_EMPTY_RUN:
      self->max_empty_run = g_value_get_uint (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_rtp_wf_depay_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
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
    case PROP_RESTART_THRESHOLD:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->restart_ms);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_EMPTY_RUN:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->max_empty_run);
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

static void gst_rtp_wf_depay_event (const WfRtpEvent *ev, void *user);

static GstStateChangeReturn
gst_rtp_wf_depay_change_state (GstElement *element, GstStateChange transition)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    int st = WF_OK;

    if (!self->rx)
      self->rx = wf_rtp_receiver_new (WF_RTP_MAX_UNIT, gst_rtp_wf_depay_event,
          self, &st);
    if (!self->rx) {
      GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
          ("could not create the RTP receiver: %s", wf_strerror (st)));
      return GST_STATE_CHANGE_FAILURE;
    }
    gst_rtp_wf_depay_reset (self);
    GST_OBJECT_LOCK (self);
    memset (&self->stats, 0, sizeof (self->stats));
    self->kf_requests = 0;
    GST_OBJECT_UNLOCK (self);
    gst_rtp_wf_depay_sync_stats (self);
    self->warned = FALSE;
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_rtp_wf_depay_clear (self);
  return ret;
}

static void
gst_rtp_wf_depay_bad (GstRtpWfDepay *self, const gchar *what, int st)
{
  if (!self->warned) {
    self->warned = TRUE;
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Dropped an invalid RTP packet."), ("%s: %s", what, wf_strerror (st)));
  }
  GST_DEBUG_OBJECT (self, "bad packet: %s: %s", what, wf_strerror (st));
}

/* Sends a rate-limited upstream key unit request while waiting. */
static void
gst_rtp_wf_depay_request_key (GstRtpWfDepay *self, GstClockTime pts)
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
  GST_OBJECT_LOCK (self);
  self->kf_requests++;
  GST_OBJECT_UNLOCK (self);
  wf_gst_push_key_request (GST_RTP_BASE_DEPAYLOAD_SINKPAD (self),
      &self->request_count);
}

/* Frames lost at the end of the stream: a GAP (after the first output:
 * before it there is no segment and nothing to conceal). */
static void
gst_rtp_wf_depay_push_gap (GstRtpWfDepay *self, GstClockTime ts,
    GstClockTime duration)
{
  GstEvent *seg, *gap;

  seg = gst_pad_get_sticky_event (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self),
      GST_EVENT_SEGMENT, 0);
  if (!seg)
    return;
  gst_event_unref (seg);
  GST_DEBUG_OBJECT (self, "gap at %" GST_TIME_FORMAT " for %" GST_TIME_FORMAT,
      GST_TIME_ARGS (ts), GST_TIME_ARGS (duration));
  gap = gst_event_new_gap (ts, duration);
  gst_event_set_gap_flags (gap, GST_GAP_FLAG_MISSING_DATA);
  gst_pad_push_event (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self), gap);
}

static gboolean
gst_rtp_wf_depay_set_caps (GstRTPBaseDepayload *depay, GstCaps *caps)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  const GstStructure *s = gst_caps_get_structure (caps, 0);
  const gchar *b64 = gst_structure_get_string (s, "config");
  const gchar *crc_str = gst_structure_get_string (s, "model-crc");
  guint64 crc = 0;
  gboolean check = FALSE;
  guchar *record;
  gsize size = 0;
  int st;

  depay->clock_rate = WF_RTP_CLOCK_RATE;
  if (crc_str) {
    gchar *end = NULL;

    crc = g_ascii_strtoull (crc_str, &end, 16);
    check = end && *end == '\0' && end != crc_str && crc <= G_MAXUINT32;
  }
  if (!b64 || !self->rx)
    return TRUE; /* the model comes in-band */
  record = g_base64_decode (b64, &size);
  if (!record || size == 0) {
    GST_WARNING_OBJECT (self, "the config in the caps is not base64");
    g_free (record);
    return TRUE;
  }
  st = wf_rtp_receiver_set_config (self->rx, record, size, (guint32) crc,
      check);
  if (st != WF_OK) {
    gst_rtp_wf_depay_bad (self, "config in the caps", st);
    GST_WARNING_OBJECT (self,
        "ignoring the config in the caps; waiting for "
        "an in-band one");
  }
  g_free (record);
  gst_rtp_wf_depay_sync_stats (self);
  return TRUE;
}

/* Adds the reference timestamp of the packet at rtptime to out, shifted by
 * offset ticks (entries of an empty run). */
static void
gst_rtp_wf_depay_ref_meta (GstRtpWfDepay *self, GstBuffer *out, guint32 rtptime,
    guint32 offset)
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

static GstClockTime
gst_rtp_wf_depay_time (guint64 ts)
{
  return ts == WF_RTP_TS_NONE ? GST_CLOCK_TIME_NONE : (GstClockTime) ts;
}

/* The caps of a config record, made as every wireframe element makes caps
 * (WfGstInfo): the model, the profile and the frame rate. The model is
 * parsed again from the record: the event's scene is the receiver's. */
static GstCaps *
gst_rtp_wf_depay_config_caps (const WfRtpEvent *ev)
{
  WfRtpConfig cfg;
  WfScene *scene = NULL;
  WfGstModel *model;
  WfGstInfo *info;
  GstCaps *caps;

  if (wf_rtp_config_parse (ev->data, ev->size, &cfg, &scene) != WF_OK)
    return NULL;
  if (scene->num_vertices == 0) {
    wf_scene_free (scene);
    return NULL;
  }
  model = wf_gst_model_new_take_scene (scene);
  info = wf_gst_info_new_coded (model, (gint) cfg.fps_n, (gint) cfg.fps_d,
      (gint) cfg.profile);
  wf_gst_model_unref (model);
  if (!info)
    return NULL;
  caps = wf_gst_info_to_caps (info);
  wf_gst_info_free (info);
  return caps;
}

/* What the receiver reports, mapped to caps, buffers, GAPs and requests. */
static void
gst_rtp_wf_depay_event (const WfRtpEvent *ev, void *user)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (user);
  GstClockTime dur = wf_rtp_receiver_frame_duration (self->rx);
  GstBuffer *out;
  GstCaps *caps;

  switch (ev->type) {
    case WF_RTP_EVENT_CONFIG:
      caps = gst_rtp_wf_depay_config_caps (ev);
      if (!caps) {
        gst_rtp_wf_depay_bad (self, "config caps", WF_ERR_NOMEM);
        return;
      }
      GST_INFO_OBJECT (self, "model %08x: %" GST_PTR_FORMAT, ev->crc, caps);
      gst_pad_set_caps (GST_RTP_BASE_DEPAYLOAD_SRCPAD (self), caps);
      gst_caps_unref (caps);
      break;
    case WF_RTP_EVENT_FRAME:
      out = gst_buffer_new_memdup (ev->data, ev->size);
      GST_BUFFER_PTS (out) = gst_rtp_wf_depay_time (ev->ts);
      GST_BUFFER_DURATION (out) = dur ? dur : GST_CLOCK_TIME_NONE;
      if (!ev->key)
        GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DELTA_UNIT);
      if (ev->discont)
        GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
      if (ev->restart)
        GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_RESYNC);
      gst_rtp_wf_depay_ref_meta (self, out, ev->rtptime - ev->run_offset,
          ev->run_offset);
      GST_LOG_OBJECT (self,
          "frame %u (rtptime %u, %u lost before) at %" GST_TIME_FORMAT,
          ev->number, ev->rtptime, ev->lost,
          GST_TIME_ARGS (GST_BUFFER_PTS (out)));
      if (self->flow == GST_FLOW_OK)
        self->flow = gst_rtp_base_depayload_push (GST_RTP_BASE_DEPAYLOAD (self),
            out);
      else
        gst_buffer_unref (out);
      break;
    case WF_RTP_EVENT_LOST:
      if (ev->ts != WF_RTP_TS_NONE && dur)
        gst_rtp_wf_depay_push_gap (self, ev->ts, ev->lost * dur);
      break;
    case WF_RTP_EVENT_NEED_KEY:
      gst_rtp_wf_depay_request_key (self, gst_rtp_wf_depay_time (ev->ts));
      break;
  }
}

static GstBuffer *
gst_rtp_wf_depay_process (GstRTPBaseDepayload *depay, GstRTPBuffer *rtp)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  GstBuffer *in = rtp->buffer;
  GstClockTime pts = GST_BUFFER_PTS (in);
  guint32 rtptime = gst_rtp_buffer_get_timestamp (rtp);
  const guint8 *payload = gst_rtp_buffer_get_payload (rtp);
  guint size = gst_rtp_buffer_get_payload_len (rtp);
  GstReferenceTimestampMeta *meta;
  int st;

  /* the base class strips a reference timestamp repeated on the packets of
   * one frame: remember it with its RTP time */
  meta = gst_buffer_get_reference_timestamp_meta (in, NULL);
  if (meta) {
    gst_caps_replace (&self->ref_caps, meta->reference);
    self->ref_ts = meta->timestamp;
    self->ref_duration = meta->duration;
    self->ref_rtptime = rtptime;
  }
  self->flow = GST_FLOW_OK;
  st = wf_rtp_receiver_packet (self->rx, gst_rtp_buffer_get_ssrc (rtp), rtptime,
      GST_CLOCK_TIME_IS_VALID (pts) ? pts : WF_RTP_TS_NONE,
      GST_BUFFER_FLAG_IS_SET (in, GST_BUFFER_FLAG_DISCONT),
      size ? payload : NULL, size);
  if (st != WF_OK)
    gst_rtp_wf_depay_bad (self, "packet", st);
  gst_rtp_wf_depay_sync_stats (self);
  return NULL;
}

static gboolean
gst_rtp_wf_depay_packet_lost (GstRTPBaseDepayload *depay, GstEvent *event)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);
  const GstStructure *s = gst_event_get_structure (event);
  GstClockTime ts = GST_CLOCK_TIME_NONE, duration = GST_CLOCK_TIME_NONE;

  gst_structure_get_clock_time (s, "timestamp", &ts);
  gst_structure_get_clock_time (s, "duration", &duration);
  GST_DEBUG_OBJECT (self, "packet lost at %" GST_TIME_FORMAT,
      GST_TIME_ARGS (ts));
  self->flow = GST_FLOW_OK;
  wf_rtp_receiver_lost (self->rx,
      GST_CLOCK_TIME_IS_VALID (ts) ? ts : WF_RTP_TS_NONE,
      GST_CLOCK_TIME_IS_VALID (duration) ? duration : WF_RTP_TS_NONE);
  gst_rtp_wf_depay_sync_stats (self);
  return TRUE;
}

static gboolean
gst_rtp_wf_depay_handle_event (GstRTPBaseDepayload *depay, GstEvent *event)
{
  GstRtpWfDepay *self = GST_RTP_WF_DEPAY (depay);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_EOS:
      self->flow = GST_FLOW_OK;
      wf_rtp_receiver_finish (self->rx);
      gst_rtp_wf_depay_sync_stats (self);
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_rtp_wf_depay_reset (self);
      break;
    default:
      break;
  }
  return GST_RTP_BASE_DEPAYLOAD_CLASS (parent_class)
      ->handle_event (depay, event);
}
