/**
 * SECTION:element-wfenc
 * @title: wfenc
 *
 * Codes animated wireframe frames with the paper's DPCM scheme: per node and
 * axis, the displacement (I-frame, from the reference model) or the
 * prediction error (P-frame, from the previous decoded frame) is quantised
 * and arithmetic coded; only vertices and nodes that moved are sent.
 *
 * I-frames are pushed without %GST_BUFFER_FLAG_DELTA_UNIT, P-frames and
 * empty frames with it. An I-frame is coded every #GstWfEnc:key-int-max
 * frames (0: only the first, the paper's "I, P, P, ..."), and at once on a
 * force-key-unit event, which is then forwarded downstream right before it.
 *
 * The element codes frame by frame, so it offers the core's live range
 * modes only: `fixed` (a range set up front) and `adaptive` (the default:
 * widened, with an I-frame, when samples clip). The core's two-pass
 * "sequence" mode needs the whole sequence and is left to `wfcodec`.
 *
 * With profile=segment the element codes segments of
 * #GstWfEnc:segment-frames frames (default: one second) in the segment mode
 * (docs/segment-mode.md): a basis per segment, the frames' residuals to
 * #GstWfEnc:max-error. It holds a segment before it codes it, so its
 * output lags its input by a segment; every output buffer keeps its source
 * frame's timestamps, and the latency query reports the segment's duration
 * so that sinks (and audio in sync) wait for it. A segment's first buffer
 * carries the segment's basis before the frame (a key unit, without
 * %GST_BUFFER_FLAG_DELTA_UNIT, when the basis is a key basis); a
 * force-key-unit event makes the next segment coded start with a key basis,
 * and the downstream event goes out right before it. At end of stream the
 * frames held are coded as a shorter segment. levels, range, range-limit
 * and max-slice-size do not apply; key-int-max asks for a key basis at
 * least every that many frames (in whole segments; 0: every 10 segments).
 * #GstWfEnc:bitrate chooses the error of every segment (a segment that
 * misses its budget is coded again); a change of it, or of max-error,
 * takes effect at the next segment coded: the one being held.
 *
 * #GstWfEnc:max-slice-size codes I- and P-frames as slices of at most that
 * many bytes, each decodable without the others (codec/FORMAT.md
 * "Slices"). For RTP set it to the payloader's MTU minus 28 (12 bytes of
 * RTP header, 16 of SLICE header; 1372 at the default MTU of 1400): rtpwfpay
 * then sends whole slices per packet and one lost packet costs only the
 * vertices of its slices instead of the frame.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=764 ! wfenc levels=256 key-int-max=30 ! \
 *     wfdec ! fakesink
 * ]|
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=764 ! wfenc profile=segment bitrate=10 ! \
 *     wfdec ! fakesink
 * ]|
 */
#include "gstwfenc.h"
#include "wfcaps.h"
#include <gst/video/video.h>

GST_DEBUG_CATEGORY_STATIC (gst_wf_enc_debug);
#define GST_CAT_DEFAULT gst_wf_enc_debug

#define DEFAULT_LEVELS 256
#define DEFAULT_KEY_INT_MAX 0
#define DEFAULT_PROFILE WF_PROFILE_PAPER
#define DEFAULT_RANGE WF_RANGE_ADAPTIVE
#define DEFAULT_RANGE_LIMIT 0.0f
#define DEFAULT_MAX_SLICE_SIZE 0
#define DEFAULT_MAX_ERROR 0.0f
#define DEFAULT_BITRATE 0
#define DEFAULT_SEGMENT_FRAMES 0

enum
{
  PROP_0,
  PROP_LEVELS,
  PROP_KEY_INT_MAX,
  PROP_PROFILE,
  PROP_RANGE,
  PROP_RANGE_LIMIT,
  PROP_MAX_SLICE_SIZE,
  PROP_CLIPPED,
  PROP_MAX_ERROR,
  PROP_BITRATE,
  PROP_SEGMENT_FRAMES
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));

#define gst_wf_enc_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfEnc, gst_wf_enc, GST_TYPE_ELEMENT,
    GST_DEBUG_CATEGORY_INIT (gst_wf_enc_debug, "wfenc", 0,
        "wireframe encoder"));
GST_ELEMENT_REGISTER_DEFINE (wfenc, "wfenc", GST_RANK_PRIMARY, GST_TYPE_WF_ENC);

static void gst_wf_enc_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_enc_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static GstStateChangeReturn gst_wf_enc_change_state (GstElement *element,
    GstStateChange transition);
static gboolean gst_wf_enc_sink_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static gboolean gst_wf_enc_src_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static gboolean gst_wf_enc_src_query (GstPad *pad, GstObject *parent,
    GstQuery *query);
static GstFlowReturn gst_wf_enc_chain (GstPad *pad, GstObject *parent,
    GstBuffer *buf);
static GstFlowReturn gst_wf_enc_segment_flush (GstWfEnc *self);
static void gst_wf_enc_segment_restart (GstWfEnc *self);

static void
gst_wf_enc_class_init (GstWfEncClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_wf_enc_set_property;
  gobject_class->get_property = gst_wf_enc_get_property;

  g_object_class_install_property (gobject_class, PROP_LEVELS,
      g_param_spec_uint ("levels", "Quantiser levels",
          "Quantiser levels per node and axis (a change takes effect with an "
          "I-frame coded at once)",
          WF_LEVELS_MIN, WF_LEVELS_MAX, DEFAULT_LEVELS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_KEY_INT_MAX,
      g_param_spec_uint ("key-int-max", "Key frame interval",
          "Code an I-frame every this many frames (0 = only the first frame; "
          "profile=segment: a key basis at least every this many frames, in "
          "whole segments, 0 = every 10 segments)",
          0, G_MAXINT, DEFAULT_KEY_INT_MAX,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_PROFILE,
      g_param_spec_enum ("profile", "Profile", "Coding profile",
          WF_GST_TYPE_PROFILE, DEFAULT_PROFILE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_RANGE,
      g_param_spec_enum ("range", "Range mode",
          "How the quantiser range is chosen (the two-pass sequence mode "
          "needs the whole sequence and is not offered)",
          WF_GST_TYPE_RANGE_MODE, DEFAULT_RANGE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_RANGE_LIMIT,
      g_param_spec_float ("range-limit", "Range limit",
          "Largest |displacement| per axis the quantiser covers at start, in "
          "model units (0 = 25% of each node's bounding box)",
          0.0f, G_MAXFLOAT, DEFAULT_RANGE_LIMIT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MAX_SLICE_SIZE,
      g_param_spec_uint ("max-slice-size", "Max slice size",
          "Code I- and P-frames as independently decodable slices of at most "
          "this many bytes (0 = one slice per frame; values below 128 mean "
          "128). For rtpwfpay: its mtu minus 28",
          0, WF_SLICE_BYTES_MAX, DEFAULT_MAX_SLICE_SIZE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

  g_object_class_install_property (gobject_class, PROP_CLIPPED,
      g_param_spec_uint64 ("clipped", "Clipped samples",
          "Samples clipped by the quantiser range since the element started "
          "(they carry more error than the levels allow; range=fixed with a "
          "range-limit smaller than the motion clips, range=adaptive does "
          "not). The first clipped frame posts a warning",
          0, G_MAXUINT64, 0, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  g_object_class_install_property (gobject_class, PROP_MAX_ERROR,
      g_param_spec_float ("max-error", "Max error",
          "profile=lowdelay: the largest error of a decoded coordinate, in "
          "model units (0 = 1/4096 of the model's largest extent; levels and "
          "range are unused). A change takes effect with an I-frame coded at "
          "once; with bitrate set it is the ceiling of the error the rate "
          "control chooses (0 = none), a change then forces no I-frame; "
          "profile=segment: the same bound and ceiling, a change takes effect "
          "at the next segment coded",
          0.0f, WF_MAX_ERROR_MAX, DEFAULT_MAX_ERROR,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

  g_object_class_install_property (gobject_class, PROP_BITRATE,
      g_param_spec_uint ("bitrate", "Bitrate",
          "profile=lowdelay: target rate in kbit/s; the error is then chosen "
          "per frame by a buffer model of 1 s (max-error, when not 0, is its "
          "ceiling), without forcing I-frames: every 1 s window within about "
          "10 % of the target where the content can use the bits. A change "
          "takes effect from the next frame, every window from one second "
          "after it at the new target. profile=segment: the error chosen per "
          "segment by the same model, a change takes effect at the next "
          "segment coded (within one segment). 0 = off (max-error fixed). "
          "The other profiles ignore it with a warning",
          0, 10000000, DEFAULT_BITRATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

  g_object_class_install_property (gobject_class, PROP_SEGMENT_FRAMES,
      g_param_spec_uint ("segment-frames", "Segment frames",
          "profile=segment: frames per segment, the delay the encoder adds "
          "(reported as latency); 0 = one second at the stream's frame rate "
          "(at most 256)",
          0, WF_SEGMENT_MAX_FRAMES, DEFAULT_SEGMENT_FRAMES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Wireframe animation encoder", "Codec/Encoder/Wireframe",
      "Codes animated 3-D wireframe meshes with DPCM and adaptive arithmetic "
      "coding (I- and P-frames)",
      "gst-wireframe developers");

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_wf_enc_change_state);

  gst_type_mark_as_plugin_api (WF_GST_TYPE_PROFILE, 0);
  gst_type_mark_as_plugin_api (WF_GST_TYPE_RANGE_MODE, 0);
}

static void
gst_wf_enc_init (GstWfEnc *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wf_enc_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wf_enc_sink_event));
  GST_PAD_SET_ACCEPT_TEMPLATE (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_event_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_wf_enc_src_event));
  gst_pad_set_query_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_wf_enc_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->levels = DEFAULT_LEVELS;
  self->key_int_max = DEFAULT_KEY_INT_MAX;
  self->profile = DEFAULT_PROFILE;
  self->range = DEFAULT_RANGE;
  self->range_limit = DEFAULT_RANGE_LIMIT;
  self->max_slice_size = DEFAULT_MAX_SLICE_SIZE;
  self->max_error = DEFAULT_MAX_ERROR;
  self->bitrate = DEFAULT_BITRATE;
  self->segment_frames = DEFAULT_SEGMENT_FRAMES;
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
}

static void
gst_wf_enc_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstWfEnc *self = GST_WF_ENC (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LEVELS:
      self->levels = g_value_get_uint (value);
      break;
    case PROP_KEY_INT_MAX:
      self->key_int_max = g_value_get_uint (value);
      break;
    case PROP_PROFILE:
      self->profile = g_value_get_enum (value);
      break;
    case PROP_RANGE:
      self->range = g_value_get_enum (value);
      break;
    case PROP_RANGE_LIMIT:
      self->range_limit = g_value_get_float (value);
      break;
    case PROP_MAX_ERROR:
      self->max_error = g_value_get_float (value);
      /* below the codec's smallest: its smallest */
      if (self->max_error > 0.0f && self->max_error < WF_MAX_ERROR_MIN)
        self->max_error = WF_MAX_ERROR_MIN;
      break;
    case PROP_BITRATE:
      self->bitrate = g_value_get_uint (value);
      break;
    case PROP_SEGMENT_FRAMES:
      self->segment_frames = g_value_get_uint (value);
      break;
    case PROP_MAX_SLICE_SIZE:
      self->max_slice_size = g_value_get_uint (value);
      if (self->max_slice_size > 0 && self->max_slice_size < WF_SLICE_BYTES_MIN)
        self->max_slice_size = WF_SLICE_BYTES_MIN;
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_enc_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfEnc *self = GST_WF_ENC (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LEVELS:
      g_value_set_uint (value, self->levels);
      break;
    case PROP_KEY_INT_MAX:
      g_value_set_uint (value, self->key_int_max);
      break;
    case PROP_PROFILE:
      g_value_set_enum (value, self->profile);
      break;
    case PROP_RANGE:
      g_value_set_enum (value, self->range);
      break;
    case PROP_RANGE_LIMIT:
      g_value_set_float (value, self->range_limit);
      break;
    case PROP_MAX_SLICE_SIZE:
      g_value_set_uint (value, self->max_slice_size);
      break;
    case PROP_CLIPPED:
      g_value_set_uint64 (value, self->clipped);
      break;
    case PROP_MAX_ERROR:
      g_value_set_float (value, self->max_error);
      break;
    case PROP_BITRATE:
      g_value_set_uint (value, self->bitrate);
      break;
    case PROP_SEGMENT_FRAMES:
      g_value_set_uint (value, self->segment_frames);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_enc_clear (GstWfEnc *self)
{
  wf_rate_free (self->rate);
  self->rate = NULL;
  self->cur_bitrate = 0;
  wf_encoder_free (self->enc);
  self->enc = NULL;
  wf_segment_encoder_free (self->seg);
  self->seg = NULL;
  self->seg_ts_head = self->seg_ts_len = 0;
  self->seg_fku = FALSE;
  wf_scene_free (self->scene);
  self->scene = NULL;
  self->frame_bytes = 0;
  wf_gst_out_pool_clear (&self->pool);
  self->caps_pending = FALSE;
  GST_OBJECT_LOCK (self);
  self->fku_pending = FALSE;
  GST_OBJECT_UNLOCK (self);
}

static GstStateChangeReturn
gst_wf_enc_change_state (GstElement *element, GstStateChange transition)
{
  GstWfEnc *self = GST_WF_ENC (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    gst_segment_init (&self->segment, GST_FORMAT_TIME);
    GST_OBJECT_LOCK (self);
    self->clipped = 0;
    GST_OBJECT_UNLOCK (self);
    self->clip_warned = FALSE;
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_wf_enc_clear (self);
  return ret;
}

static gboolean
gst_wf_enc_push_caps (GstWfEnc *self)
{
  WfEncoderParams params;
  GstCaps *caps;
  WfProfile profile;
  WfRangeMode range;
  gboolean ret;

  GST_OBJECT_LOCK (self);
  profile = self->profile;
  range = self->range;
  GST_OBJECT_UNLOCK (self);
  if (self->seg) {
    /* levels and range are not the segment mode's */
    caps = wf_gst_caps_new_coded_stream (self->scene, self->fps_n, self->fps_d,
        WF_PROFILE_SEGMENT);
    if (!caps)
      return FALSE;
    ret = gst_pad_push_event (self->srcpad, gst_event_new_caps (caps));
    gst_caps_unref (caps);
    return ret;
  }
  wf_encoder_get_params (self->enc, &params);
  caps = wf_gst_caps_new_coded (self->scene, self->fps_n, self->fps_d, profile,
      params.levels, range);
  if (!caps)
    return FALSE;
  ret = gst_pad_push_event (self->srcpad, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  return ret;
}

/* bitrate (kbit/s) or max-error changed, or a new encoder: starts, retunes
 * or stops the rate controller. Off, the encoder codes max-error again
 * (from the next frame, no I-frame). */
static void
gst_wf_enc_update_rate (GstWfEnc *self, guint bitrate, gfloat max_error)
{
  WfRateParams rp;
  int st = WF_OK;

  if (bitrate && self->rate && max_error == self->cur_max_error) {
    wf_rate_set_bitrate (self->rate, bitrate * 1000.0);
    self->cur_bitrate = bitrate;
    return;
  }
  if (self->rate && !bitrate) {
    if (self->seg)
      wf_segment_encoder_set_max_error (self->seg, max_error);
    else
      wf_encoder_set_frame_max_error (self->enc, max_error);
  }
  wf_rate_free (self->rate);
  self->rate = NULL;
  self->cur_bitrate = bitrate;
  if (!bitrate)
    return;
  self->cur_max_error = max_error;
  if (self->cur_profile != WF_PROFILE_LOWDELAY
      && self->cur_profile != WF_PROFILE_SEGMENT) {
    if (!self->rate_warned) {
      self->rate_warned = TRUE;
      GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
          ("The bitrate property needs profile=lowdelay or profile=segment; "
           "it is ignored."),
          ("bitrate %u kbit/s", bitrate));
    }
    return;
  }
  wf_rate_params_default (&rp);
  rp.bitrate = bitrate * 1000.0;
  if (self->fps_n > 0 && self->fps_d > 0)
    rp.fps = (double) self->fps_n / self->fps_d;
  rp.max_error = max_error;
  if (self->seg)
    self->rate = wf_rate_new_segment (self->seg, self->scene, &rp, &st);
  else
    self->rate = wf_rate_new (self->enc, &rp, &st);
  if (!self->rate)
    GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
        ("Could not start the rate control: %s.", wf_strerror (st)),
        ("bitrate %u kbit/s", bitrate));
}

/* profile=segment: a segment encoder of segment-frames frames (one second
 * by default) instead of the frame encoder. Takes scene. */
static gboolean
gst_wf_enc_set_caps_segment (GstWfEnc *self, WfScene *scene, gint n, gint d,
    const WfEncoderParams *fp)
{
  WfSegmentParams sp;
  WfSegmentEncoder *seg;
  guint frames, bitrate;
  int st = WF_OK;

  wf_segment_params_default (&sp);
  GST_OBJECT_LOCK (self);
  frames = self->segment_frames;
  GST_OBJECT_UNLOCK (self);
  if (frames == 0)
    frames = (guint) CLAMP (gst_util_uint64_scale_round (1, n, d), 1,
        WF_SEGMENT_MAX_FRAMES);
  sp.frames = frames;
  sp.max_error = fp->max_error;
  if (fp->key_int > 0)
    sp.key_segments = MAX (1, fp->key_int / frames);
  seg = wf_segment_encoder_new (scene, &sp, &st);
  if (!seg) {
    GST_ELEMENT_ERROR (self, LIBRARY, INIT,
        ("Could not create the segment encoder: %s.", wf_strerror (st)),
        (NULL));
    wf_scene_free (scene);
    return FALSE;
  }
  gst_wf_enc_clear (self);
  self->scene = scene;
  self->seg = seg;
  self->seg_params = sp;
  self->seg_frames = frames;
  self->fps_n = n;
  self->fps_d = d;
  self->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  self->cur_max_error = fp->max_error;
  self->cur_profile = WF_PROFILE_SEGMENT;
  GST_OBJECT_LOCK (self);
  bitrate = self->bitrate;
  GST_OBJECT_UNLOCK (self);
  gst_wf_enc_update_rate (self, bitrate, fp->max_error);
  GST_INFO_OBJECT (self, "segment mode, %u frames per segment, %u vertices",
      frames, scene->num_vertices);
  /* the latency changed */
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_latency (GST_OBJECT (self)));
  return gst_wf_enc_push_caps (self);
}

static gboolean
gst_wf_enc_set_caps (GstWfEnc *self, GstCaps *caps)
{
  WfEncoderParams params;
  WfScene *scene;
  WfEncoder *enc;
  gchar *err = NULL;
  gint n, d;
  guint max_slice, bitrate;
  int st = WF_OK;

  /* the frames a segment encoder holds go out before it is replaced */
  if (self->seg && wf_segment_encoder_held (self->seg) > 0
      && gst_wf_enc_segment_flush (self) != GST_FLOW_OK)
    GST_DEBUG_OBJECT (self, "the frames held could not be pushed");
  scene = wf_gst_caps_parse (caps, WF_CAPS_RAW_NAME, &n, &d, &err);
  if (!scene)
    goto bad_caps;

  wf_encoder_params_default (&params);
  GST_OBJECT_LOCK (self);
  params.profile = self->profile;
  params.levels = self->levels;
  params.key_int = self->key_int_max;
  params.range_mode = self->range;
  params.range = self->range_limit;
  params.max_error = self->max_error;
  max_slice = self->max_slice_size;
  bitrate = self->bitrate;
  GST_OBJECT_UNLOCK (self);

  if (params.profile == WF_PROFILE_SEGMENT)
    return gst_wf_enc_set_caps_segment (self, scene, n, d, &params);
  enc = wf_encoder_new (scene, &params, &st);
  if (!enc)
    goto no_encoder;
  if ((st = wf_encoder_set_max_slice_bytes (enc, max_slice)) != WF_OK) {
    wf_encoder_free (enc);
    goto no_encoder;
  }

  gst_wf_enc_clear (self);
  self->scene = scene;
  self->enc = enc;
  self->fps_n = n;
  self->fps_d = d;
  self->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  self->bound = wf_encoder_frame_bound (enc);
  self->cur_max_error = params.max_error;
  self->cur_profile = params.profile;
  gst_wf_enc_update_rate (self, bitrate, params.max_error);
  GST_INFO_OBJECT (self,
      "%u nodes, %u vertices, %d/%d fps, bound %" G_GSIZE_FORMAT " bytes",
      scene->num_nodes, scene->num_vertices, n, d, self->bound);
  return gst_wf_enc_push_caps (self);

bad_caps:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Unusable input caps: %s.", err),
      ("caps %" GST_PTR_FORMAT, caps));
  g_free (err);
  return FALSE;
no_encoder:
  GST_ELEMENT_ERROR (self, LIBRARY, INIT,
      ("Could not create the encoder: %s.", wf_strerror (st)), (NULL));
  wf_scene_free (scene);
  return FALSE;
}

/* Takes a force-key-unit request; the event itself is not forwarded, a new
 * downstream one goes out right before the I-frame. */
static void
gst_wf_enc_request_key (GstWfEnc *self, gboolean all_headers, guint count)
{
  GST_OBJECT_LOCK (self);
  self->fku_pending = TRUE;
  self->fku_all_headers = all_headers;
  self->fku_count = count;
  GST_OBJECT_UNLOCK (self);
  GST_DEBUG_OBJECT (self, "key unit requested (count %u)", count);
}

static gboolean
gst_wf_enc_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfEnc *self = GST_WF_ENC (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps;
      gboolean ret;

      gst_event_parse_caps (event, &caps);
      ret = gst_wf_enc_set_caps (self, caps);
      gst_event_unref (event);
      return ret;
    }
    case GST_EVENT_SEGMENT:
      gst_event_copy_segment (event, &self->segment);
      if (self->segment.format != GST_FORMAT_TIME) {
        GST_ELEMENT_ERROR (self, STREAM, FORMAT, (NULL),
            ("only TIME segments are supported"));
        gst_event_unref (event);
        return FALSE;
      }
      break;
    case GST_EVENT_EOS:
      /* the frames held go out as a shorter segment before EOS */
      if (self->seg && gst_wf_enc_segment_flush (self) != GST_FLOW_OK)
        GST_DEBUG_OBJECT (self, "the last segment could not be pushed");
      break;
    case GST_EVENT_FLUSH_STOP:
      /* after a flush the decoder may have lost its state */
      if (self->enc)
        wf_encoder_reset (self->enc);
      if (self->seg)
        gst_wf_enc_segment_restart (self);
      gst_segment_init (&self->segment, GST_FORMAT_TIME);
      break;
    case GST_EVENT_CUSTOM_DOWNSTREAM:
      if (gst_video_event_is_force_key_unit (event)) {
        gboolean all_headers = FALSE;
        guint count = 0;

        gst_video_event_parse_downstream_force_key_unit (event, NULL, NULL,
            NULL, &all_headers, &count);
        gst_wf_enc_request_key (self, all_headers, count);
        gst_event_unref (event);
        return TRUE;
      }
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_wf_enc_src_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfEnc *self = GST_WF_ENC (parent);

  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_UPSTREAM
      && gst_video_event_is_force_key_unit (event)) {
    gboolean all_headers = FALSE;
    guint count = 0;

    gst_video_event_parse_upstream_force_key_unit (event, NULL, &all_headers,
        &count);
    gst_wf_enc_request_key (self, all_headers, count);
    gst_event_unref (event);
    return TRUE;
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_wf_enc_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstWfEnc *self = GST_WF_ENC (parent);

  if (GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    gboolean live;
    GstClockTime min, max;

    GstClockTime hold = 0;

    if (!gst_pad_peer_query (self->sinkpad, query))
      return FALSE;
    /* one frame in, one frame out: the frame encoders add no latency; the
     * segment mode holds a segment (its first frame goes out when its last
     * one came) and codes it: a segment's duration */
    gst_query_parse_latency (query, &live, &min, &max);
    GST_OBJECT_LOCK (self);
    if (self->seg && self->fps_n > 0 && self->fps_d > 0)
      hold = gst_util_uint64_scale_ceil ((guint64) self->seg_frames
              * GST_SECOND,
          self->fps_d, self->fps_n);
    GST_OBJECT_UNLOCK (self);
    min += hold;
    if (GST_CLOCK_TIME_IS_VALID (max))
      max += hold;
    GST_DEBUG_OBJECT (self, "adding %" GST_TIME_FORMAT " of latency",
        GST_TIME_ARGS (hold));
    gst_query_set_latency (query, live, min, max);
    return TRUE;
  }
  return gst_pad_query_default (pad, parent, query);
}

/* profile=segment: pushes the access units coded (one per frame held),
 * each with its source frame's timestamps. */
static GstFlowReturn
gst_wf_enc_segment_drain (GstWfEnc *self)
{
  GstFlowReturn ret = GST_FLOW_OK;

  while (wf_segment_encoder_pending (self->seg)) {
    WfSegmentAccess au;
    GstMapInfo omap;
    GstBuffer *out;
    gsize need = wf_segment_encoder_access_size (self->seg);
    size_t written = 0;
    int st;

    if (need == 0 || self->seg_ts_len == 0) {
      GST_ELEMENT_ERROR (self, STREAM, ENCODE, (NULL),
          ("segment units without a frame to time them"));
      return GST_FLOW_ERROR;
    }
    /* one pool of the largest size seen: replaced only when it grows */
    if (need > self->seg_cap)
      self->seg_cap = MAX (need + need / 4, self->seg_cap);
    out = wf_gst_out_pool_acquire (&self->pool, self->seg_cap, &omap);
    if (!out) {
      GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
          ("could not allocate a buffer"));
      return GST_FLOW_ERROR;
    }
    st = wf_segment_encoder_next_access (self->seg, omap.data, omap.size,
        &written, &au);
    gst_buffer_unmap (out, &omap);
    if (st != WF_OK) {
      gst_buffer_unref (out);
      GST_ELEMENT_ERROR (self, STREAM, ENCODE,
          ("Could not code a segment: %s.", wf_strerror (st)), (NULL));
      return GST_FLOW_ERROR;
    }
    gst_buffer_set_size (out, written);
    {
      guint i = self->seg_ts_head;

      GST_BUFFER_PTS (out) = self->seg_ts[i].pts;
      GST_BUFFER_DTS (out) = self->seg_ts[i].dts;
      GST_BUFFER_DURATION (out) = self->seg_ts[i].duration;
      GST_BUFFER_OFFSET (out) = self->seg_ts[i].offset;
      GST_BUFFER_OFFSET_END (out) = self->seg_ts[i].offset_end;
      if (self->seg_ts[i].discont)
        GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
      self->seg_ts_head++;
      self->seg_ts_len--;
      if (self->seg_ts_len == 0)
        self->seg_ts_head = 0;
    }
    if (au.key)
      GST_BUFFER_FLAG_UNSET (out, GST_BUFFER_FLAG_DELTA_UNIT);
    else
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DELTA_UNIT);
    if (au.key && self->seg_fku) {
      GstClockTime pts = GST_BUFFER_PTS (out);

      self->seg_fku = FALSE;
      gst_pad_push_event (self->srcpad,
          gst_video_event_new_downstream_force_key_unit (pts,
              gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME, pts),
              gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME,
                  pts),
              self->seg_fku_all_headers, self->seg_fku_count));
    }
    GST_LOG_OBJECT (self, "access unit %u%s%s: %" G_GSIZE_FORMAT " bytes",
        au.number, au.basis_size ? " with its basis" : "",
        au.key ? " (key)" : "", written);
    ret = gst_pad_push (self->srcpad, out);
    if (ret != GST_FLOW_OK)
      break;
  }
  /* units not pushed (downstream refused one) are dropped with their
   * timestamps: the encoder takes no frame while any is pending */
  if (wf_segment_encoder_pending (self->seg)) {
    while (wf_segment_encoder_pending (self->seg)) {
      gsize n = wf_segment_encoder_next_size (self->seg);
      guint8 *scratch = g_malloc (n);

      wf_segment_encoder_next (self->seg, scratch, n, NULL, NULL);
      g_free (scratch);
    }
    /* a segment was just coded: nothing is held */
    self->seg_ts_head = self->seg_ts_len = 0;
  }
  return ret;
}

/* Codes the frames held as a shorter segment (end of stream). */
static GstFlowReturn
gst_wf_enc_segment_flush (GstWfEnc *self)
{
  int st = self->rate ? wf_rate_flush (self->rate)
                      : wf_segment_encoder_flush (self->seg);

  if (st != WF_OK) {
    GST_ELEMENT_ERROR (self, STREAM, ENCODE,
        ("Could not code the last segment: %s.", wf_strerror (st)), (NULL));
    return GST_FLOW_ERROR;
  }
  return gst_wf_enc_segment_drain (self);
}

/* After a flush: the frames held are dropped, a new segment encoder starts
 * (its first segment a key unit). */
static void
gst_wf_enc_segment_restart (GstWfEnc *self)
{
  WfSegmentEncoder *seg = wf_segment_encoder_new (self->scene,
      &self->seg_params, NULL);

  if (!seg)
    return; /* keep the old one: it still codes */
  /* the controller goes with the encoder it drives: a new one starts
   * with the next frame */
  wf_rate_free (self->rate);
  self->rate = NULL;
  self->cur_bitrate = 0;
  wf_segment_encoder_set_max_error (seg, self->cur_max_error);
  wf_segment_encoder_free (self->seg);
  self->seg = seg;
  self->seg_ts_head = self->seg_ts_len = 0;
}

/* A frame (in, mapped as imap, of the model's size) for the segment
 * encoder; unmaps and unrefs it. */
static GstFlowReturn
gst_wf_enc_chain_segment (GstWfEnc *self, GstBuffer *in, GstMapInfo *imap,
    gboolean fku, gboolean fku_all_headers, guint fku_count, guint bitrate,
    gfloat max_error)
{
  guint i;
  int st;

  /* bitrate and max-error apply to the next segment coded: the one held */
  if (bitrate != self->cur_bitrate
      || (self->rate && max_error != self->cur_max_error))
    gst_wf_enc_update_rate (self, bitrate, max_error);
  if (!self->rate && max_error != self->cur_max_error
      && wf_segment_encoder_set_max_error (self->seg, max_error) == WF_OK)
    self->cur_max_error = max_error;

  if (fku) {
    wf_segment_encoder_force_key (self->seg);
    self->seg_fku = TRUE;
    self->seg_fku_all_headers = fku_all_headers;
    self->seg_fku_count = fku_count;
  }
  if (self->seg_ts_len >= WF_SEGMENT_MAX_FRAMES) {
    gst_buffer_unmap (in, imap);
    gst_buffer_unref (in);
    GST_ELEMENT_ERROR (self, STREAM, ENCODE, (NULL),
        ("more frames held than a segment has"));
    return GST_FLOW_ERROR;
  }
  i = self->seg_ts_head + self->seg_ts_len;
  self->seg_ts[i].pts = GST_BUFFER_PTS (in);
  self->seg_ts[i].dts = GST_BUFFER_DTS (in);
  self->seg_ts[i].duration = GST_BUFFER_DURATION (in);
  self->seg_ts[i].offset = GST_BUFFER_OFFSET (in);
  self->seg_ts[i].offset_end = GST_BUFFER_OFFSET_END (in);
  self->seg_ts[i].discont = GST_BUFFER_FLAG_IS_SET (in,
      GST_BUFFER_FLAG_DISCONT);
  st = self->rate
      ? wf_rate_push (self->rate, (const float *) imap->data)
      : wf_segment_encoder_push (self->seg, (const float *) imap->data);
  gst_buffer_unmap (in, imap);
  if (st == WF_ERR_BAD_ARG) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("Dropped a frame with non-finite coordinates."),
        ("frame at %" GST_TIME_FORMAT, GST_TIME_ARGS (GST_BUFFER_PTS (in))));
    gst_buffer_unref (in);
    return GST_FLOW_OK;
  }
  gst_buffer_unref (in);
  if (st != WF_OK) {
    GST_ELEMENT_ERROR (self, STREAM, ENCODE,
        ("Could not code a segment: %s.", wf_strerror (st)), (NULL));
    return GST_FLOW_ERROR;
  }
  self->seg_ts_len++;
  return gst_wf_enc_segment_drain (self);
}

static GstFlowReturn
gst_wf_enc_chain (GstPad *pad, GstObject *parent, GstBuffer *in)
{
  GstWfEnc *self = GST_WF_ENC (parent);
  WfEncoderParams cur;
  WfFrameInfo info;
  GstMapInfo imap, omap;
  GstBuffer *out = NULL;
  guint levels, key_int, max_slice, bitrate, fku_count = 0;
  gfloat max_error;
  gboolean fku = FALSE, fku_all_headers = FALSE;
  size_t written = 0;
  int st;

  if (!self->enc && !self->seg)
    goto not_negotiated;

  GST_OBJECT_LOCK (self);
  levels = self->levels;
  key_int = self->key_int_max;
  max_slice = self->max_slice_size;
  max_error = self->max_error;
  bitrate = self->bitrate;
  if (self->fku_pending) {
    fku = TRUE;
    fku_all_headers = self->fku_all_headers;
    fku_count = self->fku_count;
    self->fku_pending = FALSE;
  }
  GST_OBJECT_UNLOCK (self);
  if (!gst_buffer_map (in, &imap, GST_MAP_READ))
    goto map_failed;
  if (imap.size != self->frame_bytes) {
    gst_buffer_unmap (in, &imap);
    goto wrong_size;
  }
  if (self->seg)
    return gst_wf_enc_chain_segment (self, in, &imap, fku, fku_all_headers,
        fku_count, bitrate, max_error);

  wf_encoder_get_params (self->enc, &cur);
  /* the encoder codes the new table in the next frame, an I-frame: caps
   * before it */
  if (levels != cur.levels
      && wf_encoder_set_levels_now (self->enc, levels) == WF_OK)
    self->caps_pending = TRUE;
  if (bitrate != self->cur_bitrate
      || (self->rate && max_error != self->cur_max_error))
    gst_wf_enc_update_rate (self, bitrate, max_error);
  if (max_error != self->cur_max_error) {
    /* low-delay only (other profiles refuse it); the new step travels in
     * an I-frame, coded now */
    if (wf_encoder_set_max_error (self->enc, max_error) == WF_OK)
      wf_encoder_force_key (self->enc);
    self->cur_max_error = max_error;
  }
  if (key_int != cur.key_int)
    wf_encoder_set_key_int (self->enc, key_int);
  if (fku)
    wf_encoder_force_key (self->enc);
  if (max_slice != wf_encoder_get_max_slice_bytes (self->enc)
      && wf_encoder_set_max_slice_bytes (self->enc, max_slice) == WF_OK) {
    /* applies from this frame on; the worst case grows with slicing */
    self->bound = wf_encoder_frame_bound (self->enc);
  }

  out = wf_gst_out_pool_acquire (&self->pool, self->bound, &omap);
  if (!out) {
    gst_buffer_unmap (in, &imap);
    goto map_failed;
  }
  if (self->rate)
    st = wf_rate_encode (self->rate, (const float *) imap.data, omap.data,
        omap.size, &written, &info);
  else
    st = wf_encoder_encode (self->enc, (const float *) imap.data, omap.data,
        omap.size, &written, &info);
  gst_buffer_unmap (out, &omap);
  gst_buffer_unmap (in, &imap);
  if (st == WF_ERR_BAD_ARG)
    goto bad_frame;
  if (st != WF_OK)
    goto encode_failed;
  gst_buffer_set_size (out, written);
  if (info.clipped) {
    GST_OBJECT_LOCK (self);
    self->clipped += info.clipped;
    GST_OBJECT_UNLOCK (self);
    if (!self->clip_warned) {
      self->clip_warned = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, ENCODE,
          ("Samples were clipped by the quantiser range: the motion exceeds "
           "it. Use range=adaptive or a larger range-limit."),
          ("frame %u: %u samples clipped (property \"clipped\" counts them)",
              info.frame_number, info.clipped));
    }
  }

  gst_buffer_copy_into (out, in, GST_BUFFER_COPY_TIMESTAMPS, 0, -1);
  if (GST_BUFFER_FLAG_IS_SET (in, GST_BUFFER_FLAG_DISCONT))
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
  if (info.type == WF_FRAME_I)
    GST_BUFFER_FLAG_UNSET (out, GST_BUFFER_FLAG_DELTA_UNIT);
  else
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DELTA_UNIT);
  gst_buffer_unref (in);

  if (info.type == WF_FRAME_I && self->caps_pending) {
    self->caps_pending = FALSE;
    gst_wf_enc_push_caps (self);
  }
  if (fku) {
    GstClockTime pts = GST_BUFFER_PTS (out);
    GstClockTime running = gst_segment_to_running_time (&self->segment,
        GST_FORMAT_TIME, pts);
    GstClockTime stream = gst_segment_to_stream_time (&self->segment,
        GST_FORMAT_TIME, pts);

    gst_pad_push_event (self->srcpad,
        gst_video_event_new_downstream_force_key_unit (pts, stream, running,
            fku_all_headers, fku_count));
  }
  GST_LOG_OBJECT (self, "frame %u type %d: %" G_GSIZE_FORMAT " bytes",
      info.frame_number, info.type, written);
  return gst_pad_push (self->srcpad, out);

not_negotiated:
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("a buffer arrived before the caps"));
  gst_buffer_unref (in);
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not map or allocate a buffer"));
  if (out)
    gst_buffer_unref (out);
  gst_buffer_unref (in);
  return GST_FLOW_ERROR;
wrong_size:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("A frame does not match the model in the caps."),
      ("frame of %" G_GSIZE_FORMAT " bytes, the model needs %" G_GSIZE_FORMAT,
          gst_buffer_get_size (in), self->frame_bytes));
  gst_buffer_unref (in);
  return GST_FLOW_ERROR;
bad_frame:
  /* a frame with non-finite coordinates: skip it, the stream goes on and a
   * pending key unit request waits for the next frame */
  if (fku)
    gst_wf_enc_request_key (self, fku_all_headers, fku_count);
  GST_ELEMENT_WARNING (self, STREAM, FORMAT,
      ("Dropped a frame with non-finite coordinates."),
      ("frame at %" GST_TIME_FORMAT, GST_TIME_ARGS (GST_BUFFER_PTS (in))));
  gst_buffer_unref (out);
  gst_buffer_unref (in);
  return GST_FLOW_OK;
encode_failed:
  GST_ELEMENT_ERROR (self, STREAM, ENCODE,
      ("Could not code a frame: %s.", wf_strerror (st)), (NULL));
  gst_buffer_unref (out);
  gst_buffer_unref (in);
  return GST_FLOW_ERROR;
}
