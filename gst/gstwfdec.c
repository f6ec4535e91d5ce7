/**
 * SECTION:element-wfdec
 * @title: wfdec
 *
 * Decodes application/x-wireframe-coded frames into raw animation frames.
 *
 * The output timeline has one raw frame per frame interval. Decoded frames
 * keep their input timestamps (so that lip-sync corrections upstream reach
 * the sink); frames concealed for lost ones are placed on the frame grid
 * after the last decoded frame. Loss is told by the 16-bit frame counter:
 * a jump of k in it means k-1 frames were lost, an older or repeated
 * counter is a late frame or a duplicate (dropped), and a buffer flagged
 * RESYNC starts a new count (a sender restart); timestamps do not count
 * frames. A GAP event covers the frames of its interval (rtpwfdepay sends
 * one for frames lost at the end of a stream); a frame that does not
 * decode (corrupt, or a P-frame without the I-frame it depends on) is
 * counted, warned about and stands for a lost one. Each lost frame is
 * concealed as #GstWfDec:concealment says (repeat the last frame, or
 * continue its motion) and the concealed state drifts until the next
 * I-frame, as in the paper. While concealing, the decoder asks upstream for
 * a key unit (a force-key-unit event, at most once per
 * #GstWfDec:keyframe-request-interval of stream time). Jumps longer than
 * #GstWfDec:max-gap (forward or backward) restart the timeline instead of
 * being filled.
 *
 * Nothing a frame says stops the decoder, and only frames that decode
 * move its timeline: an undecodable frame after a gap (or more than max-gap
 * away) is refused as stray, and three frames in a row older than the
 * output restart the timeline at them (a sender restart, or a timeline a
 * frame moved ahead). A frame whose model checksum is
 * not the one of the model in the caps (a frame of another model, a forged
 * packet, a flipped bit) is refused: counted, reported once on the bus,
 * and it takes no slot on the timeline, so the stream's own frame for that
 * slot still decodes, and a slot that nothing decodable fills is concealed
 * as a lost frame when the next frame arrives; the decoder asks for a key
 * unit (a sender with a new model sends its config with it). It recovers
 * at the next good frame of its model, at an I-frame when frames were
 * concealed, or at new caps.
 *
 * Receiver limits (#GstWfDec:max-vertices, #GstWfDec:max-face-indices,
 * #GstWfDec:max-model-bytes, #GstWfDec:max-framerate,
 * #GstWfDec:max-vertex-rate, #GstWfDec:max-gap)
 * bound what a sender can make the receiver allocate and compute; they are
 * checked before the model is decoded. Caps beyond them are refused (once
 * reported on the bus as a warning, counted in configs-refused): the decoder
 * keeps the model it had, and frames of the refused model are counted as
 * refused. A gap longer than max-gap (at most max-gap x max-framerate
 * frames) is not filled.
 *
 * The counters of #GstWfDec:stats add up: received = decoded + undecodable
 * + refused (refused = late + foreign + beyond-limits), concealed =
 * undecodable + lost, and every output frame is decoded or concealed.
 *
 * The ends of a stream are concealed when the timeline says where they
 * are: frames lost before the first one that arrives, when that frame is
 * numbered (buffer offset, as wfsrc and wftestsrc set it and wfenc keeps)
 * and its number and timestamp agree on how many frames after the segment
 * start it comes; frames lost after the last one, at EOS, up to the
 * segment stop or else the upstream duration, when known.
 *
 * Every output buffer's OFFSET is its frame number on the output timeline
 * (0, 1, 2, ... concealed frames included; OFFSET_END = OFFSET + 1) and it
 * carries a #WfGstFrameMeta (libgstwireframe-1.0) saying whether it was
 * concealed, whether it drifts from the sender's (decoded on a concealed
 * state, until the next I-frame), how many vertices were concealed, and the
 * coded frame's counter.
 *
 * A stream of profile=segment (caps profile "segment", from wfenc or
 * rtpwfdepay) is decoded by the segment decoder: one access unit per frame
 * (a segment's first one brings the segment's basis), its counter and
 * timestamps as above. A frame whose basis was lost does not decode
 * (counted undecodable, concealed as #GstWfDec:concealment says) until the
 * next key basis, which the key unit requests ask for.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=300 ! wfenc key-int-max=30 ! \
 *     wfdec concealment=extrapolate ! wfsink location=out.pc2
 * ]|
 */
#include "gstwfdec.h"
#include "wfcaps.h"
#include "wfmeta.h"
#include "wfutil.h"

GST_DEBUG_CATEGORY_STATIC (gst_wf_dec_debug);
#define GST_CAT_DEFAULT gst_wf_dec_debug

#define DEFAULT_CONCEALMENT WF_CONCEAL_REPEAT
#define DEFAULT_KEYFRAME_REQUEST_INTERVAL (GST_SECOND / 2)
#define DEFAULT_MAX_VERTICES WF_LIMITS_DEFAULT_VERTICES
#define DEFAULT_MAX_FACE_INDICES WF_LIMITS_DEFAULT_FACE_INDICES
#define DEFAULT_MAX_MODEL_BYTES WF_LIMITS_DEFAULT_MODEL_BYTES
#define DEFAULT_MAX_FRAMERATE WF_LIMITS_DEFAULT_FPS
#define DEFAULT_MAX_GAP (WF_LIMITS_DEFAULT_GAP_MS * GST_MSECOND)
#define DEFAULT_MAX_VERTEX_RATE WF_LIMITS_DEFAULT_VERTEX_RATE
/* this many frames in a row older than the output restart the timeline */
#define LATE_RUN_RESTART 3
/* bits of limit_warned */
#define WARNED_CAPS 1u

enum
{
  PROP_0,
  PROP_CONCEALMENT,
  PROP_KEYFRAME_REQUEST_INTERVAL,
  PROP_STATS,
  PROP_MAX_VERTICES,
  PROP_MAX_FACE_INDICES,
  PROP_MAX_MODEL_BYTES,
  PROP_MAX_FRAMERATE,
  PROP_MAX_GAP,
  PROP_MAX_VERTEX_RATE
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

#define gst_wf_dec_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfDec, gst_wf_dec, GST_TYPE_ELEMENT,
    GST_DEBUG_CATEGORY_INIT (gst_wf_dec_debug, "wfdec", 0,
        "wireframe decoder"));
GST_ELEMENT_REGISTER_DEFINE (wfdec, "wfdec", GST_RANK_PRIMARY, GST_TYPE_WF_DEC);

static void gst_wf_dec_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_dec_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static GstStateChangeReturn gst_wf_dec_change_state (GstElement *element,
    GstStateChange transition);
static gboolean gst_wf_dec_sink_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static GstFlowReturn gst_wf_dec_chain (GstPad *pad, GstObject *parent,
    GstBuffer *buf);

static void
gst_wf_dec_class_init (GstWfDecClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_wf_dec_set_property;
  gobject_class->get_property = gst_wf_dec_get_property;

  g_object_class_install_property (gobject_class, PROP_CONCEALMENT,
      g_param_spec_enum ("concealment", "Concealment",
          "What a lost or corrupt frame is replaced with",
          WF_GST_TYPE_CONCEALMENT, DEFAULT_CONCEALMENT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class,
      PROP_KEYFRAME_REQUEST_INTERVAL,
      g_param_spec_uint64 ("keyframe-request-interval",
          "Key frame request interval",
          "Least stream time (ns) between two upstream key unit requests "
          "while concealing (0 = on every concealed frame)",
          0, G_MAXUINT64, DEFAULT_KEYFRAME_REQUEST_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_STATS,
      g_param_spec_boxed ("stats", "Statistics",
          "wfdec-stats (guint64 counts): received (coded frames in) = "
          "decoded + undecodable (concealed in their slot: corrupt, or a "
          "P-frame without its reference) + refused (no slot: late "
          "(duplicate or older than the output) + foreign (another model's "
          "checksum) + beyond-limits (while the caps were refused) + "
          "stray (undecodable after a gap or off the timeline)); "
          "concealed = undecodable + lost (never arrived); corrupt, "
          "i-frames, p-frames, empty-frames, keyframe-requests, "
          "configs-refused (caps beyond the limits)",
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_MAX_VERTICES,
      g_param_spec_uint ("max-vertices", "Max vertices",
          "Largest model accepted, in vertices (checked before it is "
          "decoded; applies from the next caps)",
          1, WF_MAX_VERTICES, DEFAULT_MAX_VERTICES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_FACE_INDICES,
      g_param_spec_uint ("max-face-indices", "Max face indices",
          "Largest model accepted, in face indices (checked before it is "
          "decoded; applies from the next caps)",
          3, WF_MAX_FACE_INDICES, DEFAULT_MAX_FACE_INDICES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_MODEL_BYTES,
      g_param_spec_uint ("max-model-bytes", "Max model bytes",
          "Largest serialised model accepted in the caps, in bytes "
          "(applies from the next caps)",
          16, G_MAXUINT32, DEFAULT_MAX_MODEL_BYTES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_FRAMERATE,
      g_param_spec_uint ("max-framerate", "Max frame rate",
          "Highest frame rate accepted in the caps, in frames per second "
          "(applies from the next caps)",
          1, G_MAXINT32, DEFAULT_MAX_FRAMERATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_GAP,
      g_param_spec_uint64 ("max-gap", "Max gap",
          "Longest run of lost frames concealed, in ns of stream time "
          "(whole milliseconds); a longer jump of the timestamps restarts "
          "the timeline instead (at most max-gap x max-framerate frames "
          "are filled per gap)",
          GST_MSECOND, G_MAXUINT32 * GST_MSECOND, DEFAULT_MAX_GAP,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_VERTEX_RATE,
      g_param_spec_uint ("max-vertex-rate", "Max vertex rate",
          "Most vertices decoded per second accepted in the caps: model "
          "vertices x frame rate, what a stream costs to decode (0 = no "
          "limit; applies from the next caps)",
          0, G_MAXUINT32, DEFAULT_MAX_VERTEX_RATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Wireframe animation decoder", "Codec/Decoder/Wireframe",
      "Decodes animated 3-D wireframe meshes, concealing lost frames on a "
      "regular timeline and asking for key units",
      "gst-wireframe developers");

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_wf_dec_change_state);

  gst_type_mark_as_plugin_api (WF_GST_TYPE_CONCEALMENT, 0);
}

static void
gst_wf_dec_reset_timeline (GstWfDec *self)
{
  self->base_pts = GST_CLOCK_TIME_NONE;
  self->n_out = 0;
  self->last_number = -1;
  self->need_key = FALSE;
  self->last_request = GST_CLOCK_TIME_NONE;
  self->late_run = 0;
  self->warned = FALSE;
  self->discont = TRUE;
}

static void
gst_wf_dec_init (GstWfDec *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wf_dec_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wf_dec_sink_event));
  GST_PAD_SET_ACCEPT_TEMPLATE (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->concealment = DEFAULT_CONCEALMENT;
  self->kf_interval = DEFAULT_KEYFRAME_REQUEST_INTERVAL;
  wf_limits_default (&self->limits);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
  gst_wf_dec_reset_timeline (self);
}

static GstStructure *
gst_wf_dec_stats (GstWfDec *self)
{
  GstStructure *s;

  GST_OBJECT_LOCK (self);
  s = gst_structure_new ("wfdec-stats", "decoded", G_TYPE_UINT64, self->decoded,
      "concealed", G_TYPE_UINT64, self->concealed, "corrupt", G_TYPE_UINT64,
      self->corrupt, "late", G_TYPE_UINT64, self->late, "i-frames",
      G_TYPE_UINT64, self->i_frames, "p-frames", G_TYPE_UINT64, self->p_frames,
      "empty-frames", G_TYPE_UINT64, self->empty_frames, "keyframe-requests",
      G_TYPE_UINT64, self->kf_requests, "received", G_TYPE_UINT64,
      self->received, "undecodable", G_TYPE_UINT64, self->undecodable,
      "refused", G_TYPE_UINT64, self->refused, "lost", G_TYPE_UINT64,
      self->concealed - self->undecodable, "foreign", G_TYPE_UINT64,
      self->foreign, "beyond-limits", G_TYPE_UINT64, self->beyond_limits,
      "stray", G_TYPE_UINT64, self->stray, "configs-refused", G_TYPE_UINT64,
      self->configs_refused, NULL);
  GST_OBJECT_UNLOCK (self);
  return s;
}

static void
gst_wf_dec_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstWfDec *self = GST_WF_DEC (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_CONCEALMENT:
      self->concealment = g_value_get_enum (value);
      break;
    case PROP_KEYFRAME_REQUEST_INTERVAL:
      self->kf_interval = g_value_get_uint64 (value);
      break;
    case PROP_MAX_VERTICES:
      self->limits.max_vertices = g_value_get_uint (value);
      break;
    case PROP_MAX_FACE_INDICES:
      self->limits.max_face_indices = g_value_get_uint (value);
      break;
    case PROP_MAX_MODEL_BYTES:
      self->limits.max_model_bytes = g_value_get_uint (value);
      break;
    case PROP_MAX_FRAMERATE:
      self->limits.max_fps = g_value_get_uint (value);
      break;
    case PROP_MAX_VERTEX_RATE:
      self->limits.max_vertex_rate = g_value_get_uint (value);
      break;
    case PROP_MAX_GAP:
      self->limits.max_gap_ms = (guint32) MAX (g_value_get_uint64 (value)
              / GST_MSECOND,
          1);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_dec_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfDec *self = GST_WF_DEC (object);

  switch (prop_id) {
    case PROP_CONCEALMENT:
      GST_OBJECT_LOCK (self);
      g_value_set_enum (value, self->concealment);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_KEYFRAME_REQUEST_INTERVAL:
      GST_OBJECT_LOCK (self);
      g_value_set_uint64 (value, self->kf_interval);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_STATS:
      g_value_take_boxed (value, gst_wf_dec_stats (self));
      break;
    case PROP_MAX_VERTICES:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->limits.max_vertices);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_FACE_INDICES:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->limits.max_face_indices);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_MODEL_BYTES:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->limits.max_model_bytes);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_FRAMERATE:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->limits.max_fps);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_GAP:
      GST_OBJECT_LOCK (self);
      g_value_set_uint64 (value, self->limits.max_gap_ms * GST_MSECOND);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_VERTEX_RATE:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->limits.max_vertex_rate);
      GST_OBJECT_UNLOCK (self);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

static void
gst_wf_dec_clear (GstWfDec *self)
{
  wf_access_decoder_free (self->dec);
  self->dec = NULL;
  wf_scene_free (self->scene);
  self->scene = NULL;
  self->frame_bytes = 0;
  wf_gst_out_pool_clear (&self->pool);
  self->caps_refused = FALSE;
}

static GstStateChangeReturn
gst_wf_dec_change_state (GstElement *element, GstStateChange transition)
{
  GstWfDec *self = GST_WF_DEC (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    gst_segment_init (&self->segment, GST_FORMAT_TIME);
    self->segment_pending = FALSE;
    gst_wf_dec_reset_timeline (self);
    GST_OBJECT_LOCK (self);
    self->decoded = self->concealed = self->corrupt = self->late = 0;
    self->i_frames = self->p_frames = self->empty_frames = 0;
    self->kf_requests = 0;
    self->received = self->undecodable = self->refused = 0;
    self->foreign = self->beyond_limits = self->configs_refused = 0;
    self->stray = 0;
    GST_OBJECT_UNLOCK (self);
    self->limit_warned = 0;
    self->foreign_warned = FALSE;
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_wf_dec_clear (self);
  return ret;
}

static gboolean
gst_wf_dec_set_caps (GstWfDec *self, GstCaps *caps)
{
  WfScene *scene;
  WfAccessDecoder *dec;
  GstCaps *out;
  gchar *err = NULL;
  gint n, d;
  int st = WF_OK;
  gboolean ret;
  guint32 crc;
  WfLimits limits;
  WfProfile profile = WF_PROFILE_PAPER;

  GST_OBJECT_LOCK (self);
  limits = self->limits;
  GST_OBJECT_UNLOCK (self);
  scene = wf_gst_caps_parse_limited (caps, WF_CAPS_CODED_NAME, &limits, &n, &d,
      &st, &err);
  if (!scene && st == WF_ERR_LIMIT)
    goto refused;
  if (!scene)
    goto bad_caps;
  self->caps_refused = FALSE;
  crc = wf_scene_checksum (scene);
  /* the caps' profile (wf_gst_caps_parse checked the rest): only the
   * segment mode needs another decoder, every frame names its profile */
  wf_gst_profile_from_name (
      gst_structure_get_string (gst_caps_get_structure (caps, 0), "profile"),
      &profile);
  /* new caps for the same model (e.g. other levels) keep the state */
  if (self->dec && n == self->fps_n && d == self->fps_d
      && (profile == WF_PROFILE_SEGMENT)
          == wf_access_decoder_is_segment (self->dec)
      && (crc & 0xffffu) == self->model_tag
      && crc == wf_scene_checksum (self->scene)) {
    wf_scene_free (scene);
    return TRUE;
  }
  dec = wf_access_decoder_new (scene, profile, &st);
  if (!dec)
    goto no_decoder;
  gst_wf_dec_clear (self);
  self->scene = scene;
  self->dec = dec;
  self->profile = profile;
  self->fps_n = n;
  self->fps_d = d;
  self->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  self->model_tag = crc & 0xffffu;
  self->last_number = -1;
  self->foreign_warned = FALSE;

  out = wf_gst_caps_new_raw (scene, n, d);
  if (!out)
    return FALSE;
  ret = gst_pad_push_event (self->srcpad, gst_event_new_caps (out));
  gst_caps_unref (out);
  if (ret && self->segment_pending) {
    self->segment_pending = FALSE;
    ret = gst_pad_push_event (self->srcpad,
        gst_event_new_segment (&self->segment));
  }
  return ret;

refused:
  /* a sender cannot stop the receiver with a config it may not make it
   * decode: keep the model there was (its frames still decode), refuse the
   * frames of this one */
  GST_OBJECT_LOCK (self);
  self->configs_refused++;
  GST_OBJECT_UNLOCK (self);
  self->caps_refused = TRUE;
  if (!(self->limit_warned & WARNED_CAPS)) {
    self->limit_warned |= WARNED_CAPS;
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Refused a stream beyond the receiver limits: %s.", err),
        ("caps %" GST_PTR_FORMAT, caps));
  }
  GST_DEBUG_OBJECT (self, "caps refused: %s", err);
  g_free (err);
  return TRUE;
bad_caps:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Unusable input caps: %s.", err),
      ("caps %" GST_PTR_FORMAT, caps));
  g_free (err);
  return FALSE;
no_decoder:
  GST_ELEMENT_ERROR (self, LIBRARY, INIT,
      ("Could not create the decoder: %s.", wf_strerror (st)), (NULL));
  wf_scene_free (scene);
  return FALSE;
}

static GstClockTime
gst_wf_dec_frame_pts (GstWfDec *self, guint64 index)
{
  return self->base_pts + wf_gst_frame_time (self->fps_n, self->fps_d, index);
}

/* Index of the output frame a timestamp falls on (nearest). */
static guint64
gst_wf_dec_frame_index (GstWfDec *self, GstClockTime ts)
{
  return gst_util_uint64_scale_round (ts - self->base_pts,
      (guint64) self->fps_n, (guint64) self->fps_d * GST_SECOND);
}

/* Sends a key unit request upstream, at most one per
 * keyframe-request-interval of stream time. */
static void
gst_wf_dec_request_key (GstWfDec *self, GstClockTime pts)
{
  GstClockTime interval;

  GST_OBJECT_LOCK (self);
  interval = self->kf_interval;
  GST_OBJECT_UNLOCK (self);
  if (wf_gst_key_request_due (&self->last_request, pts, interval)) {
    GST_DEBUG_OBJECT (self, "requesting a key unit at %" GST_TIME_FORMAT,
        GST_TIME_ARGS (pts));
    wf_gst_push_key_request (self->sinkpad, &self->request_count);
    GST_OBJECT_LOCK (self);
    self->kf_requests++;
    GST_OBJECT_UNLOCK (self);
  }
}

/* Pushes output frame n_out (whose data is filled in) and sends a rate
 * limited key unit request while concealing. */
static GstFlowReturn
gst_wf_dec_push (GstWfDec *self, GstBuffer *out)
{
  GstClockTime pts = gst_wf_dec_frame_pts (self, self->n_out);

  GST_BUFFER_PTS (out) = pts;
  GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (out) = gst_wf_dec_frame_pts (self, self->n_out + 1)
      - pts;
  GST_BUFFER_OFFSET (out) = self->n_out;
  GST_BUFFER_OFFSET_END (out) = self->n_out + 1;
  if (self->discont) {
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
    self->discont = FALSE;
  }
  self->n_out++;

  if (self->need_key)
    gst_wf_dec_request_key (self, pts);
  return gst_pad_push (self->srcpad, out);
}

/* Conceals `count` lost frames, pushing each on the timeline. */
static GstFlowReturn
gst_wf_dec_conceal (GstWfDec *self, guint64 count)
{
  WfConcealment mode;
  GstFlowReturn ret = GST_FLOW_OK;

  GST_OBJECT_LOCK (self);
  mode = self->concealment;
  GST_OBJECT_UNLOCK (self);
  while (count-- > 0 && ret == GST_FLOW_OK) {
    GstMapInfo map;
    GstBuffer *out = wf_gst_out_pool_acquire (&self->pool, self->frame_bytes,
        &map);

    if (!out)
      return GST_FLOW_ERROR;
    wf_access_decoder_lost (self->dec, mode, (float *) map.data);
    gst_buffer_unmap (out, &map);
    wf_gst_buffer_add_frame_meta (out, TRUE, TRUE, self->scene->num_vertices,
        -1);
    GST_OBJECT_LOCK (self);
    self->concealed++;
    GST_OBJECT_UNLOCK (self);
    self->need_key = TRUE;
    if (self->last_number >= 0)
      self->last_number = (self->last_number + 1) & 0xffff;
    ret = gst_wf_dec_push (self, out);
  }
  return ret;
}

/* Fills the timeline up to (not including) the frame at index `upto`. */
static GstFlowReturn
gst_wf_dec_fill_to (GstWfDec *self, guint64 upto)
{
  guint64 limit;

  GST_OBJECT_LOCK (self);
  limit = wf_limits_gap_frames (&self->limits, (guint32) self->fps_n,
      (guint32) self->fps_d);
  GST_OBJECT_UNLOCK (self);

  if (upto <= self->n_out)
    return GST_FLOW_OK;
  if (upto - self->n_out > limit) {
    GST_WARNING_OBJECT (self,
        "timestamps jumped %" G_GUINT64_FORMAT
        " frames: restarting the timeline",
        upto - self->n_out);
    return GST_FLOW_CUSTOM_SUCCESS;
  }
  GST_DEBUG_OBJECT (self, "%" G_GUINT64_FORMAT " frame(s) lost",
      upto - self->n_out);
  return gst_wf_dec_conceal (self, upto - self->n_out);
}

static gboolean
gst_wf_dec_gap (GstWfDec *self, GstEvent *event)
{
  GstClockTime ts, dur;
  guint64 upto;
  GstFlowReturn ret;

  gst_event_parse_gap (event, &ts, &dur);
  if (!self->dec || !GST_CLOCK_TIME_IS_VALID (ts))
    return TRUE;
  if (!GST_CLOCK_TIME_IS_VALID (self->base_pts))
    self->base_pts = ts;
  /* a gap that starts before the last decoded frame (its timestamp jittered
   * later than the gap's) still covers the frames after it */
  if (GST_CLOCK_TIME_IS_VALID (dur) && dur > 0) {
    if (ts + dur <= self->base_pts)
      return TRUE;
    upto = gst_wf_dec_frame_index (self, ts + dur);
  } else {
    if (ts < self->base_pts)
      return TRUE;
    upto = gst_wf_dec_frame_index (self, ts) + 1;
  }
  ret = gst_wf_dec_fill_to (self, upto);
  if (ret == GST_FLOW_CUSTOM_SUCCESS) {
    /* a gap too long to fill: continue after it */
    self->base_pts = GST_CLOCK_TIME_IS_VALID (dur) ? ts + dur : ts;
    self->n_out = 0;
    self->discont = TRUE;
    self->need_key = TRUE;
    ret = GST_FLOW_OK;
  }
  return ret == GST_FLOW_OK;
}

/* The first frame that arrives: when it is numbered (offset set, as by
 * wfsrc and wftestsrc) and the segment starts before it, the frames between
 * were lost and are concealed (up to max-gap), the grid starting at the
 * segment start. */
static void
gst_wf_dec_start_grid (GstWfDec *self, GstBuffer *in, GstClockTime pts)
{
  GstClockTime start = self->segment.start;
  guint64 k, limit;

  if (!GST_BUFFER_OFFSET_IS_VALID (in)
      || self->segment.format != GST_FORMAT_TIME
      || !GST_CLOCK_TIME_IS_VALID (start) || pts <= start)
    return;
  k = gst_util_uint64_scale_round (pts - start, (guint64) self->fps_n,
      (guint64) self->fps_d * GST_SECOND);
  /* the frame number agrees: it is k frames after the segment start's */
  if (GST_BUFFER_OFFSET (in)
      != k
          + gst_util_uint64_scale_round (start, (guint64) self->fps_n,
              (guint64) self->fps_d * GST_SECOND))
    return;
  GST_OBJECT_LOCK (self);
  limit = wf_limits_gap_frames (&self->limits, (guint32) self->fps_n,
      (guint32) self->fps_d);
  GST_OBJECT_UNLOCK (self);
  if (k == 0 || k > limit
      || wf_gst_frame_time (self->fps_n, self->fps_d, k) > pts)
    return;
  GST_DEBUG_OBJECT (self, "%" G_GUINT64_FORMAT " frame(s) lost at the start",
      k);
  self->base_pts = pts - wf_gst_frame_time (self->fps_n, self->fps_d, k);
}


/* At EOS: the frames lost after the last one that arrived, up to the end
 * the segment (or else the upstream duration) says, are concealed. */
static void
gst_wf_dec_fill_end (GstWfDec *self)
{
  GstClockTime end = self->segment.stop;
  gint64 duration = -1;

  if (!self->dec || !GST_CLOCK_TIME_IS_VALID (self->base_pts)
      || self->segment.format != GST_FORMAT_TIME)
    return;
  if (!GST_CLOCK_TIME_IS_VALID (end)
      && gst_pad_peer_query_duration (self->sinkpad, GST_FORMAT_TIME, &duration)
      && duration > 0)
    end = gst_segment_position_from_stream_time (&self->segment,
        GST_FORMAT_TIME, (guint64) duration);
  if (!GST_CLOCK_TIME_IS_VALID (end) || end <= self->base_pts)
    return;
  /* frames that start before the end */
  if (gst_wf_dec_fill_to (self,
          gst_util_uint64_scale_ceil (end - self->base_pts,
              (guint64) self->fps_n, (guint64) self->fps_d * GST_SECOND))
      == GST_FLOW_CUSTOM_SUCCESS)
    GST_DEBUG_OBJECT (self, "the end is more than max-gap away: not filled");
}

static gboolean
gst_wf_dec_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfDec *self = GST_WF_DEC (parent);
  gboolean ret;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps;

      gst_event_parse_caps (event, &caps);
      ret = gst_wf_dec_set_caps (self, caps);
      gst_event_unref (event);
      return ret;
    }
    case GST_EVENT_SEGMENT:
      gst_event_copy_segment (event, &self->segment);
      if (!gst_pad_has_current_caps (self->srcpad)) {
        /* caps refused so far: the segment follows the first output caps */
        self->segment_pending = TRUE;
        gst_event_unref (event);
        return TRUE;
      }
      break;
    case GST_EVENT_GAP:
      /* replaced by concealed frames */
      ret = gst_wf_dec_gap (self, event);
      gst_event_unref (event);
      return ret;
    case GST_EVENT_EOS:
      gst_wf_dec_fill_end (self);
      break;
    case GST_EVENT_FLUSH_STOP:
      wf_access_decoder_reset (self->dec);
      gst_wf_dec_reset_timeline (self);
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

/* How many frames after the last output the timestamp places a frame
 * (-1: no timestamp to tell), and the slack that rtpbin's lip-sync
 * corrections (steps of up to ~110 ms) and jitter take: a quarter second,
 * at least 2 frames. */
static gint64
gst_wf_dec_room (GstWfDec *self, GstClockTime pts, guint64 *slack)
{
  guint64 index;

  *slack = MAX (2,
      gst_util_uint64_scale (1, (guint64) self->fps_n,
          (guint64) self->fps_d * 4));
  if (!GST_CLOCK_TIME_IS_VALID (pts) || pts < self->base_pts)
    return -1;
  index = gst_wf_dec_frame_index (self, pts);
  return index > self->n_out ? (gint64) (index - self->n_out) : 0;
}

static GstFlowReturn
gst_wf_dec_chain (GstPad *pad, GstObject *parent, GstBuffer *in)
{
  GstWfDec *self = GST_WF_DEC (parent);
  GstClockTime pts = GST_BUFFER_PTS (in);
  GstFlowReturn ret = GST_FLOW_OK;
  GstMapInfo imap, omap;
  GstBuffer *out;
  WfFrameInfo info;
  WfAccessInfo access;
  WfConcealment mode;
  gboolean restart = FALSE;
  int st;

  if (!self->dec && self->caps_refused)
    goto beyond_limits;
  if (!self->dec)
    goto not_negotiated;
  if (!gst_buffer_map (in, &imap, GST_MAP_READ))
    goto map_failed;
  GST_OBJECT_LOCK (self);
  self->received++;
  GST_OBJECT_UNLOCK (self);

  /* a frame of another model is not this stream's: it takes no slot and
   * moves nothing (its timestamp is as untrusted as its checksum) */
  if (wf_access_decoder_peek (self->dec, imap.data, imap.size, &access) == WF_OK
      && access.tag != self->model_tag)
    goto foreign;

  if (!GST_CLOCK_TIME_IS_VALID (self->base_pts)) {
    self->base_pts = GST_CLOCK_TIME_IS_VALID (pts) ? pts : 0;
    if (GST_CLOCK_TIME_IS_VALID (pts)) {
      gst_wf_dec_start_grid (self, in, pts);
      /* frames lost before the first one (the grid was moved back) */
      if (pts > self->base_pts)
        ret = gst_wf_dec_fill_to (self, gst_wf_dec_frame_index (self, pts));
    }
  }
  /* loss by one route, the frame counter: a gap of k means k frames lost,
   * an older or repeated counter a late frame or a duplicate; RESYNC (a new
   * stream) starts counting again. Timestamps only place the frames. */
  if (ret == GST_FLOW_OK
      && wf_access_decoder_peek (self->dec, imap.data, imap.size, &access)
          == WF_OK
      && self->last_number >= 0
      && !GST_BUFFER_FLAG_IS_SET (in, GST_BUFFER_FLAG_RESYNC)) {
    guint32 number = access.number;
    guint32 lost = (number - (guint32) self->last_number - 1) & 0xffffu;
    guint64 slack;
    gint64 room = gst_wf_dec_room (self, pts, &slack);
    /* the counter and the timestamp tell the same story (a larger room is
     * a sender that paused, a smaller one a damaged or forged counter) */
    gboolean ahead = room >= 0 && lost > (guint64) room + slack;
    gboolean agree = room < 0 || (!ahead && (guint64) room <= lost + slack);

    if (lost >= 0x8000u) {
      /* a run of frames older than the output means the count is ahead of
       * the stream (a garbage frame moved it, or the sender restarted
       * without a RESYNC): count again from the next frame that decodes */
      if (++self->late_run >= LATE_RUN_RESTART) {
        GST_WARNING_OBJECT (self,
            "%u frames in a row older than the output:"
            " restarting the timeline at %" GST_TIME_FORMAT,
            self->late_run, GST_TIME_ARGS (pts));
        restart = TRUE;
      } else {
        GST_OBJECT_LOCK (self);
        self->late++;
        self->refused++;
        GST_OBJECT_UNLOCK (self);
        GST_DEBUG_OBJECT (self,
            "dropping a late frame (%u after %d) at %" GST_TIME_FORMAT, number,
            self->last_number, GST_TIME_ARGS (pts));
        goto done;
      }
    } else if (lost > 0 && ahead) {
      /* more frames lost than the timestamps leave room for: a damaged or
       * forged counter, not loss (the next frame of the stream conceals
       * this one's slot); a run of them is a new count (an encoder that
       * restarted without a RESYNC) */
      if (++self->late_run >= LATE_RUN_RESTART) {
        GST_WARNING_OBJECT (self,
            "%u frames in a row counted ahead of their "
            "timestamps: restarting the timeline at %" GST_TIME_FORMAT,
            self->late_run, GST_TIME_ARGS (pts));
        restart = TRUE;
      } else {
        GST_OBJECT_LOCK (self);
        self->stray++;
        self->refused++;
        GST_OBJECT_UNLOCK (self);
        GST_DEBUG_OBJECT (self,
            "refused frame %u after %d at %" GST_TIME_FORMAT
            ": its timestamp allows no gap of %u",
            number, self->last_number, GST_TIME_ARGS (pts), lost);
        goto done;
      }
    } else if ((lost > 0 || !agree)
        && (st = wf_access_decoder_check (self->dec, imap.data, imap.size))
            != WF_OK
        && st != WF_ERR_NO_REFERENCE) {
      /* a corrupt frame says nothing about the frames before it, nor where
       * it belongs when its counter and timestamp disagree (either may be
       * damaged): only a frame of the stream conceals a gap
       * (a P-frame without its I-frame is one: joining, or the I-frame
       * with a new quantiser table lost; a forged one with an unknown
       * table id cannot be told apart) */
      GST_OBJECT_LOCK (self);
      self->stray++;
      self->refused++;
      GST_OBJECT_UNLOCK (self);
      GST_DEBUG_OBJECT (self,
          "refused an undecodable frame at %" GST_TIME_FORMAT
          " after a gap or off its slot: %s",
          GST_TIME_ARGS (pts), wf_strerror (st));
      goto done;
    } else if (lost > 0) {
      /* only as many concealed frames as fit before this one's timestamp
       * (a lip-sync correction may have moved it back), so output
       * timestamps never go backwards */
      ret = gst_wf_dec_fill_to (self,
          self->n_out
              + (room >= 0 && (guint64) room < lost ? (guint64) room : lost));
    }
  }
  if (ret == GST_FLOW_CUSTOM_SUCCESS) {
    /* a gap longer than max-gap: a new timeline */
    restart = TRUE;
    ret = GST_FLOW_OK;
  }
  if (ret != GST_FLOW_OK)
    goto done;

  out = wf_gst_out_pool_acquire (&self->pool, self->frame_bytes, &omap);
  if (!out) {
    gst_buffer_unmap (in, &imap);
    goto map_failed;
  }
  /* the vertex ranges of missing slices are concealed as lost frames are */
  GST_OBJECT_LOCK (self);
  wf_access_decoder_set_concealment (self->dec, self->concealment);
  GST_OBJECT_UNLOCK (self);
  st = wf_access_decoder_decode (self->dec, imap.data, imap.size,
      (float *) omap.data, &info);
  if (st != WF_OK && restart) {
    /* only a frame that decodes moves the timeline that far */
    gst_buffer_unmap (out, &omap);
    gst_buffer_unref (out);
    GST_OBJECT_LOCK (self);
    self->stray++;
    self->refused++;
    GST_OBJECT_UNLOCK (self);
    GST_DEBUG_OBJECT (self,
        "refused an undecodable frame at %" GST_TIME_FORMAT
        " off the timeline: %s",
        GST_TIME_ARGS (pts), wf_strerror (st));
    goto done;
  }
  if (restart) {
    if (GST_CLOCK_TIME_IS_VALID (pts))
      self->base_pts = pts;
    self->n_out = 0;
    self->discont = TRUE;
  }
  self->late_run = 0;
  if (st == WF_OK) {
    self->last_number = (gint) info.frame_number;
    self->warned = FALSE;
    self->foreign_warned = FALSE;
    /* a partial frame (slices lost) drifts like a concealed one */
    if (info.vertices_concealed > 0)
      self->need_key = TRUE;
    else if (info.type == WF_FRAME_I)
      self->need_key = FALSE;
    GST_OBJECT_LOCK (self);
    self->decoded++;
    if (info.type == WF_FRAME_I)
      self->i_frames++;
    else if (info.type == WF_FRAME_P)
      self->p_frames++;
    else
      self->empty_frames++;
    GST_OBJECT_UNLOCK (self);
  } else {
    /* corrupt, unknown version, no reference, or a later slice of another
     * model: stands for a lost frame */
    GST_OBJECT_LOCK (self);
    mode = self->concealment;
    self->concealed++;
    self->undecodable++;
    if (st != WF_ERR_NO_REFERENCE)
      self->corrupt++;
    GST_OBJECT_UNLOCK (self);
    if (st != WF_ERR_NO_REFERENCE && !self->warned) {
      self->warned = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("A corrupt frame was concealed."),
          ("frame at %" GST_TIME_FORMAT ": %s", GST_TIME_ARGS (pts),
              wf_strerror (st)));
    }
    GST_DEBUG_OBJECT (self, "frame at %" GST_TIME_FORMAT " not decoded: %s",
        GST_TIME_ARGS (pts), wf_strerror (st));
    wf_access_decoder_lost (self->dec, mode, (float *) omap.data);
    self->need_key = TRUE;
    /* it stands for one frame (its own counter may be damaged) */
    if (self->last_number >= 0)
      self->last_number = (self->last_number + 1) & 0xffff;
  }
  gst_buffer_unmap (out, &omap);
  wf_gst_buffer_add_frame_meta (out, st != WF_OK, self->need_key,
      st == WF_OK ? info.vertices_concealed : self->scene->num_vertices,
      st == WF_OK ? (gint) info.frame_number : -1);
  if (GST_CLOCK_TIME_IS_VALID (pts) && (st == WF_OK || restart)) {
    /* the frame keeps its own timestamp (snapping it to a grid fixed long
     * ago would move it by up to half a frame against the audio; a frame
     * that did not decode is placed on the grid: its timestamp is as
     * untrusted as its bytes): the grid
     * ago would move it by up to half a frame against the audio): the grid
     * is moved to pass through it and only places the frames concealed
     * after it (moved, not restarted, so that exact timestamps keep the
     * exact grid) */
    GstClockTime offset = gst_wf_dec_frame_pts (self, self->n_out)
        - self->base_pts;

    if (pts >= offset) {
      self->base_pts = pts - offset;
    } else {
      self->base_pts = pts;
      self->n_out = 0;
    }
  }
  ret = gst_wf_dec_push (self, out);

done:
  gst_buffer_unmap (in, &imap);
  gst_buffer_unref (in);
  return ret;

not_negotiated:
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("a buffer arrived before the caps"));
  gst_buffer_unref (in);
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not map or allocate a buffer"));
  gst_buffer_unref (in);
  return GST_FLOW_ERROR;
foreign:
  GST_OBJECT_LOCK (self);
  if (self->caps_refused)
    self->beyond_limits++; /* most likely the refused model's */
  else
    self->foreign++;
  self->refused++;
  GST_OBJECT_UNLOCK (self);
  if (self->caps_refused) {
    gst_buffer_unmap (in, &imap);
    gst_buffer_unref (in);
    return GST_FLOW_OK;
  }
  if (!self->foreign_warned) {
    self->foreign_warned = TRUE;
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("A frame of another model than the caps announce was refused; "
         "waiting for the stream's own frames or new caps."),
        ("frame at %" GST_TIME_FORMAT ": model checksum %04x, the caps' %04x",
            GST_TIME_ARGS (pts), access.tag, self->model_tag));
  }
  GST_DEBUG_OBJECT (self, "refused a frame of model %04x at %" GST_TIME_FORMAT,
      access.tag, GST_TIME_ARGS (pts));
  /* a sender that changed its model sends its config with the key unit */
  gst_wf_dec_request_key (self,
      GST_CLOCK_TIME_IS_VALID (self->base_pts)
          ? gst_wf_dec_frame_pts (self, self->n_out)
          : GST_CLOCK_TIME_NONE);
  gst_buffer_unmap (in, &imap);
  gst_buffer_unref (in);
  return GST_FLOW_OK;
beyond_limits:
  GST_OBJECT_LOCK (self);
  self->received++;
  self->beyond_limits++;
  self->refused++;
  GST_OBJECT_UNLOCK (self);
  gst_buffer_unref (in);
  return GST_FLOW_OK;
}
