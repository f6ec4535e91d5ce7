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
  PROP_BITRATE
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
          "Code an I-frame every this many frames (0 = only the first frame)",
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
          "control chooses (0 = none), a change then forces no I-frame",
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
          "after it at the new target. 0 = off (max-error fixed). The other "
          "profiles ignore it with a warning",
          0, 10000000, DEFAULT_BITRATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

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
  if (self->rate && !bitrate)
    wf_encoder_set_frame_max_error (self->enc, max_error);
  wf_rate_free (self->rate);
  self->rate = NULL;
  self->cur_bitrate = bitrate;
  if (!bitrate)
    return;
  self->cur_max_error = max_error;
  if (self->cur_profile != WF_PROFILE_LOWDELAY) {
    if (!self->rate_warned) {
      self->rate_warned = TRUE;
      GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
          ("The bitrate property needs profile=lowdelay; it is ignored."),
          ("bitrate %u kbit/s", bitrate));
    }
    return;
  }
  wf_rate_params_default (&rp);
  rp.bitrate = bitrate * 1000.0;
  if (self->fps_n > 0 && self->fps_d > 0)
    rp.fps = (double) self->fps_n / self->fps_d;
  rp.max_error = max_error;
  self->rate = wf_rate_new (self->enc, &rp, &st);
  if (!self->rate)
    GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
        ("Could not start the rate control: %s.", wf_strerror (st)),
        ("bitrate %u kbit/s", bitrate));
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
    case GST_EVENT_FLUSH_STOP:
      /* after a flush the decoder may have lost its state */
      if (self->enc)
        wf_encoder_reset (self->enc);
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

    if (!gst_pad_peer_query (self->sinkpad, query))
      return FALSE;
    /* one frame in, one frame out: the encoder adds no latency */
    gst_query_parse_latency (query, &live, &min, &max);
    gst_query_set_latency (query, live, min, max);
    return TRUE;
  }
  return gst_pad_query_default (pad, parent, query);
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

  if (!self->enc)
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

  if (!gst_buffer_map (in, &imap, GST_MAP_READ))
    goto map_failed;
  if (imap.size != self->frame_bytes) {
    gst_buffer_unmap (in, &imap);
    goto wrong_size;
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
