/**
 * SECTION:element-rtpwfpay
 * @title: rtpwfpay
 * @see_also: rtpwfdepay, wfenc
 *
 * Payloads application/x-wireframe-coded frames into RTP packets as
 * docs/rtp-payload.md specifies (encoding name X-WIREFRAME, 90 kHz clock,
 * dynamic payload type).
 *
 * A frame that fits the MTU goes in one packet, as in the paper. A larger
 * frame that wfenc coded in slices (wfenc max-slice-size, at most the MTU
 * minus 28 bytes) goes as SLICE packets, each with as many whole
 * consecutive slices as fit: a receiver decodes the slices that arrive and
 * conceals only the vertex ranges of a lost packet. Any other large frame
 * (unsliced, or with a slice too large for the MTU) is split into
 * byte-range fragments of nearly equal size; the receiver needs all of
 * them. Consecutive empty frames are grouped, up to
 * #GstRtpWfPay:max-empty-run per packet, and the marker bit is set on the
 * first packet of each run of empty frames; the element reports the
 * latency that grouping adds (max-empty-run - 1 frames) in the latency
 * query.
 *
 * A stream of profile=segment (wfenc profile=segment) goes the same way:
 * one access unit per frame and RTP timestamp, a segment's first one with
 * the segment's basis before the frame (docs/segment-mode.md "Carriage"),
 * marked as a key unit when its basis is a key basis.
 *
 * The scene model travels in-band in config packets (fragmented like
 * frames): before the first frame, after a key unit request (an upstream
 * force-key-unit event, which is also passed on upstream so that wfenc
 * codes an I-frame, or a downstream one from wfenc), as
 * #GstRtpWfPay:config-interval says, and when new caps change the record
 * (the model, profile or frame rate; not wfenc's levels or range, which
 * the frames carry). When the config record is at most
 * #GstRtpWfPay:caps-config-max bytes it is also put base64-encoded in the
 * string caps field `config`, which reaches SDP.
 *
 * The model is large next to the frames (the talking head's is 5.7 KB,
 * its frames a few hundred bytes), so by default it is sent only at the
 * start and on request: receivers get it from SDP or ask with a PLI. For
 * receivers that join without RTCP feedback, set config-interval (-1 sends
 * it before every I-frame, so pair it with wfenc key-int-max).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 wftestsrc is-live=true ! wfenc key-int-max=30 ! \
 *     rtpwfpay config-interval=10 ! udpsink host=127.0.0.1 port=5004
 * ]|
 * Large meshes, sliced to the MTU (1400 - 12 RTP - 16 SLICE header):
 * |[
 * gst-launch-1.0 wftestsrc pattern=cloth size=8431 is-live=true ! \
 *     wfenc max-slice-size=1372 ! rtpwfpay mtu=1400 ! udpsink port=5004
 * ]|
 */
#include "gstrtpwfpay.h"
#include "wfcaps.h"
#include <gst/wireframe/wfinfo.h>
#include <gst/video/video.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_rtp_wf_pay_debug);
#define GST_CAT_DEFAULT gst_rtp_wf_pay_debug

#define DEFAULT_CONFIG_INTERVAL 0
#define DEFAULT_MAX_EMPTY_RUN 5
#define DEFAULT_CAPS_CONFIG_MAX 32768
#define DEFAULT_CONFIG_MIN_INTERVAL 1000

enum
{
  PROP_0,
  PROP_CONFIG_INTERVAL,
  PROP_MAX_EMPTY_RUN,
  PROP_CAPS_CONFIG_MAX,
  PROP_CONFIG_MIN_INTERVAL,
  PROP_WF_STATS
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("application/x-rtp, media = (string) application, "
                     "payload = (int) [ 96, 127 ], clock-rate = (int) 90000, "
                     "encoding-name = (string) " WF_RTP_ENCODING_NAME));

#define gst_rtp_wf_pay_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstRtpWfPay, gst_rtp_wf_pay, GST_TYPE_RTP_BASE_PAYLOAD,
    GST_DEBUG_CATEGORY_INIT (gst_rtp_wf_pay_debug, "wfrtppay", 0,
        "wireframe RTP payloader"));
GST_ELEMENT_REGISTER_DEFINE (rtpwfpay, "rtpwfpay", GST_RANK_SECONDARY,
    GST_TYPE_RTP_WF_PAY);

static void gst_rtp_wf_pay_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_rtp_wf_pay_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static void gst_rtp_wf_pay_finalize (GObject *object);
static GstStateChangeReturn gst_rtp_wf_pay_change_state (GstElement *element,
    GstStateChange transition);
static gboolean gst_rtp_wf_pay_set_caps (GstRTPBasePayload *pay, GstCaps *caps);
static GstFlowReturn gst_rtp_wf_pay_handle_buffer (GstRTPBasePayload *pay,
    GstBuffer *buf);
static gboolean gst_rtp_wf_pay_sink_event (GstRTPBasePayload *pay,
    GstEvent *event);
static gboolean gst_rtp_wf_pay_src_event (GstRTPBasePayload *pay,
    GstEvent *event);
static gboolean gst_rtp_wf_pay_src_query (GstPad *pad, GstObject *parent,
    GstQuery *query);

static void
gst_rtp_wf_pay_class_init (GstRtpWfPayClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstRTPBasePayloadClass *pay_class = GST_RTP_BASE_PAYLOAD_CLASS (klass);

  gobject_class->set_property = gst_rtp_wf_pay_set_property;
  gobject_class->get_property = gst_rtp_wf_pay_get_property;
  gobject_class->finalize = gst_rtp_wf_pay_finalize;

  g_object_class_install_property (gobject_class, PROP_CONFIG_INTERVAL,
      g_param_spec_int ("config-interval", "Config interval",
          "Seconds between in-band config packets (0 = only at the start and "
          "on key unit requests, -1 = also before every I-frame)",
          -1, 3600, DEFAULT_CONFIG_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MAX_EMPTY_RUN,
      g_param_spec_uint ("max-empty-run", "Max empty run",
          "Most consecutive empty frames grouped into one packet (1 = one "
          "per packet); grouping delays them by up to this many frames",
          1, GST_RTP_WF_PAY_MAX_RUN, DEFAULT_MAX_EMPTY_RUN,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_CAPS_CONFIG_MAX,
      g_param_spec_uint ("caps-config-max", "Caps config max",
          "Largest config record (bytes) also put base64-encoded in the "
          "caps for SDP (0 = never)",
          0, WF_RTP_MAX_UNIT, DEFAULT_CAPS_CONFIG_MAX,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_CONFIG_MIN_INTERVAL,
      g_param_spec_uint ("config-min-interval", "Config min interval",
          "Least time (ms of stream time) between two configs sent for key "
          "unit requests: under sustained loss the requests would otherwise "
          "make config packets a large share of the stream (0 = a config for "
          "every request); the I-frame is never held back",
          0, 60000, DEFAULT_CONFIG_MIN_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_WF_STATS,
      g_param_spec_boxed ("wf-stats", "Wireframe statistics",
          "rtpwfpay-stats: frames, packets, fragmented-frames, sliced-frames, "
          "slice-packets, empty-frames, empty-runs, configs-sent, "
          "config-packets (guint64 counts; the base class keeps \"stats\")",
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "RTP wireframe payloader", "Codec/Payloader/Network/RTP",
      "Payloads coded wireframe animation frames into RTP packets "
      "(slices, fragments, empty-frame runs, in-band scene model)",
      "gst-wireframe developers");

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_change_state);
  pay_class->set_caps = GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_set_caps);
  pay_class->handle_buffer = GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_handle_buffer);
  pay_class->sink_event = GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_sink_event);
  pay_class->src_event = GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_src_event);
}

static void
gst_rtp_wf_pay_init (GstRtpWfPay *self)
{
  self->config_interval = DEFAULT_CONFIG_INTERVAL;
  self->max_empty_run = DEFAULT_MAX_EMPTY_RUN;
  self->caps_config_max = DEFAULT_CAPS_CONFIG_MAX;
  self->config_min_interval = DEFAULT_CONFIG_MIN_INTERVAL;
  /* the base class answers the latency query of the src pad without this
   * element: take it first */
  self->base_src_query = GST_PAD_QUERYFUNC (GST_RTP_BASE_PAYLOAD_SRCPAD (self));
  gst_pad_set_query_function (GST_RTP_BASE_PAYLOAD_SRCPAD (self),
      GST_DEBUG_FUNCPTR (gst_rtp_wf_pay_src_query));
  self->config_pending = TRUE;
  self->last_config_pts = GST_CLOCK_TIME_NONE;
}

static void
gst_rtp_wf_pay_clear_run (GstRtpWfPay *self)
{
  guint i;

  for (i = 0; i < self->run_len; i++)
    gst_buffer_unref (self->run[i]);
  self->run_len = 0;
  self->run_bytes = 0;
}

static void
gst_rtp_wf_pay_finalize (GObject *object)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (object);

  gst_rtp_wf_pay_clear_run (self);
  gst_clear_buffer (&self->config);
  g_free (self->slices);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static GstStructure *
gst_rtp_wf_pay_stats (GstRtpWfPay *self)
{
  GstStructure *s;

  GST_OBJECT_LOCK (self);
  s = gst_structure_new ("rtpwfpay-stats", "frames", G_TYPE_UINT64,
      self->frames, "packets", G_TYPE_UINT64, self->packets,
      "fragmented-frames", G_TYPE_UINT64, self->fragmented, "sliced-frames",
      G_TYPE_UINT64, self->sliced, "slice-packets", G_TYPE_UINT64,
      self->slice_packets, "empty-frames", G_TYPE_UINT64, self->empty_frames,
      "empty-runs", G_TYPE_UINT64, self->empty_runs, "configs-sent",
      G_TYPE_UINT64, self->configs_sent, "config-packets", G_TYPE_UINT64,
      self->config_packets, NULL);
  GST_OBJECT_UNLOCK (self);
  return s;
}

static void
gst_rtp_wf_pay_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_CONFIG_INTERVAL:
      self->config_interval = g_value_get_int (value);
      break;
    case PROP_MAX_EMPTY_RUN:
      self->max_empty_run = g_value_get_uint (value);
      break;
    case PROP_CAPS_CONFIG_MAX:
      self->caps_config_max = g_value_get_uint (value);
      break;
    case PROP_CONFIG_MIN_INTERVAL:
      self->config_min_interval = g_value_get_uint (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_rtp_wf_pay_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (object);

  switch (prop_id) {
    case PROP_CONFIG_INTERVAL:
      GST_OBJECT_LOCK (self);
      g_value_set_int (value, self->config_interval);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_MAX_EMPTY_RUN:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->max_empty_run);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_CAPS_CONFIG_MAX:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->caps_config_max);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_CONFIG_MIN_INTERVAL:
      GST_OBJECT_LOCK (self);
      g_value_set_uint (value, self->config_min_interval);
      GST_OBJECT_UNLOCK (self);
      break;
    case PROP_WF_STATS:
      g_value_take_boxed (value, gst_rtp_wf_pay_stats (self));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

static GstStateChangeReturn
gst_rtp_wf_pay_change_state (GstElement *element, GstStateChange transition)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    self->config_pending = TRUE;
    self->last_config_pts = GST_CLOCK_TIME_NONE;
    self->in_run = FALSE;
    GST_OBJECT_LOCK (self);
    self->config_requested = FALSE;
    self->frames = self->packets = self->fragmented = 0;
    self->sliced = self->slice_packets = 0;
    self->empty_frames = self->empty_runs = 0;
    self->configs_sent = self->config_packets = 0;
    GST_OBJECT_UNLOCK (self);
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    gst_rtp_wf_pay_clear_run (self);
    gst_clear_buffer (&self->config);
  }
  return ret;
}

static gboolean
gst_rtp_wf_pay_set_caps (GstRTPBasePayload *pay, GstCaps *caps)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (pay);
  GstStructure *out;
  WfRtpConfig cfg;
  WfGstInfo *info;
  const WfScene *scene;
  GstBuffer *record;
  GstMapInfo map;
  GError *error = NULL;
  gchar *err = NULL, *crc_str;
  guint caps_max;
  gsize size;
  int st;
  gboolean ret;

  /* the record holds what the caps tell a decoder: the model, the profile
   * and the frame rate (wfenc's levels and range are not read: the frames
   * carry them, and a change of them sends no config) */
  info = wf_gst_info_new_from_caps (caps, &error);
  if (!info || !info->coded) {
    err = info ? g_strdup ("not coded caps") : g_strdup (error->message);
    g_clear_error (&error);
    if (info)
      wf_gst_info_free (info);
    goto bad_caps;
  }
  scene = wf_gst_model_get_scene (info->model);
  cfg.profile = (WfProfile) info->profile;
  cfg.fps_n = (guint32) info->fps_n;
  cfg.fps_d = (guint32) info->fps_d;
  GST_OBJECT_LOCK (self);
  self->fps_n = info->fps_n;
  self->fps_d = info->fps_d;
  GST_OBJECT_UNLOCK (self);

  size = wf_rtp_config_size (scene);
  if (size == 0 || size > WF_RTP_MAX_UNIT) {
    wf_gst_info_free (info);
    goto too_large;
  }
  record = gst_buffer_new_allocate (NULL, size, NULL);
  if (!record || !gst_buffer_map (record, &map, GST_MAP_WRITE)) {
    gst_clear_buffer (&record);
    wf_gst_info_free (info);
    goto no_memory;
  }
  st = wf_rtp_config_write (scene, &cfg, map.data, map.size, NULL);
  gst_buffer_unmap (record, &map);
  if (st != WF_OK) {
    gst_buffer_unref (record);
    err = g_strdup (wf_strerror (st));
    wf_gst_info_free (info);
    goto bad_caps;
  }
  self->crc = info->checksum;
  self->profile = cfg.profile;
  wf_gst_info_free (info);

  /* only a changed record goes out again, before the next frame */
  if (!self->config || gst_buffer_get_size (self->config) != size
      || !gst_buffer_map (record, &map, GST_MAP_READ)) {
    self->config_pending = TRUE;
  } else {
    if (gst_buffer_memcmp (self->config, 0, map.data, size) != 0)
      self->config_pending = TRUE;
    gst_buffer_unmap (record, &map);
  }
  gst_clear_buffer (&self->config);
  self->config = record;

  gst_rtp_base_payload_set_options (pay, "application", TRUE,
      WF_RTP_ENCODING_NAME, WF_RTP_CLOCK_RATE);
  crc_str = g_strdup_printf ("%08x", self->crc);
  out = gst_structure_new ("application/x-rtp", "model-crc", G_TYPE_STRING,
      crc_str, NULL);
  g_free (crc_str);
  GST_OBJECT_LOCK (self);
  caps_max = self->caps_config_max;
  GST_OBJECT_UNLOCK (self);
  if (size <= caps_max && gst_buffer_map (record, &map, GST_MAP_READ)) {
    gchar *b64 = g_base64_encode (map.data, map.size);

    gst_buffer_unmap (record, &map);
    gst_structure_set (out, "config", G_TYPE_STRING, b64, NULL);
    g_free (b64);
  }
  ret = gst_rtp_base_payload_set_outcaps_structure (pay, out);
  gst_structure_free (out);
  return ret;

bad_caps:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Invalid input caps: %s.", err),
      ("caps %" GST_PTR_FORMAT, caps));
  g_free (err);
  return FALSE;
too_large:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("The scene model is too large to stream over RTP."),
      ("config record of %" G_GSIZE_FORMAT " bytes, at most %u", size,
          WF_RTP_MAX_UNIT));
  return FALSE;
no_memory:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not allocate the config record"));
  return FALSE;
}

/* Payload bytes one packet can carry at the current MTU. */
static guint
gst_rtp_wf_pay_max_payload (GstRtpWfPay *self)
{
  guint mtu = GST_RTP_BASE_PAYLOAD_MTU (self);

  return mtu > 12 ? gst_rtp_buffer_calc_payload_len (mtu, 0, 0) : 0;
}

/* A packet of header h carrying len bytes of src from offset (shared, not
 * copied). */
static GstBuffer *
gst_rtp_wf_pay_packet (GstRtpWfPay *self, const WfRtpHeader *h, GstBuffer *src,
    gsize offset, gsize len, gboolean marker, GstClockTime pts)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gsize hsize = wf_rtp_header_size (h->type);
  GstBuffer *out;

  out = gst_rtp_base_payload_allocate_output_buffer (GST_RTP_BASE_PAYLOAD (
                                                         self),
      hsize, 0, 0);
  if (!out)
    return NULL;
  if (!gst_rtp_buffer_map (out, GST_MAP_WRITE, &rtp)) {
    gst_buffer_unref (out);
    return NULL;
  }
  wf_rtp_header_write (h, gst_rtp_buffer_get_payload (&rtp), hsize, NULL);
  gst_rtp_buffer_set_marker (&rtp, marker);
  gst_rtp_buffer_unmap (&rtp);
  if (src)
    out = gst_buffer_append (out,
        gst_buffer_copy_region (src, GST_BUFFER_COPY_MEMORY, offset, len));
  GST_BUFFER_PTS (out) = pts;
  return out;
}

/* Splits a unit (frame or config) into packets appended to list. */
static gboolean
gst_rtp_wf_pay_pieces (GstRtpWfPay *self, WfRtpHeader *h, GstBuffer *src,
    GstClockTime pts, GstBufferList *list)
{
  guint max = gst_rtp_wf_pay_max_payload (self);
  gsize hsize = wf_rtp_header_size (h->type);
  gsize total = gst_buffer_get_size (src);
  guint32 count, i, offset, length;

  if (max <= hsize || wf_rtp_piece_count (total, max - hsize, &count) != WF_OK)
    return FALSE;
  h->count = (guint16) count;
  h->total = (guint32) total;
  for (i = 0; i < count; i++) {
    GstBuffer *p;

    wf_rtp_piece_range (h->total, count, i, &offset, &length);
    h->index = (guint16) i;
    p = gst_rtp_wf_pay_packet (self, h, src, offset, length, FALSE, pts);
    if (!p)
      return FALSE;
    gst_buffer_list_add (list, p);
  }
  return TRUE;
}

/* Sends a sliced frame as SLICE packets, each with as many whole
 * consecutive slices as fit. FALSE (nothing added) when the frame is not
 * sliced or a slice does not fit a packet: the caller fragments it. */
static gboolean
gst_rtp_wf_pay_slices (GstRtpWfPay *self, WfRtpHeader *h, GstBuffer *src,
    GstClockTime pts, GstBufferList *list)
{
  guint max = gst_rtp_wf_pay_max_payload (self);
  gsize size = gst_buffer_get_size (src), n = 0, i, most;
  guint before = gst_buffer_list_length (list);
  GstMapInfo map;
  int st;

  if (max <= WF_RTP_SLICE_HEADER)
    return FALSE;
  max -= WF_RTP_SLICE_HEADER;
  /* a slice is more than its header: this bounds the count */
  most = size / (WF_SLICE_HEADER_SIZE + 1) + 1;
  if (self->slices_cap < most) {
    self->slices = g_renew (WfSlice, self->slices, most);
    self->slices_cap = most;
  }
  if (!gst_buffer_map (src, &map, GST_MAP_READ))
    return FALSE;
  st = wf_frame_slices (map.data, map.size, self->slices, self->slices_cap, &n);
  gst_buffer_unmap (src, &map);
  if (st != WF_OK || n == 0 || !self->slices[0].sliced)
    return FALSE;
  for (i = 0; i < n; i++) {
    if (self->slices[i].size > max) {
      if (!self->warned_slices) {
        self->warned_slices = TRUE;
        GST_ELEMENT_WARNING (self, STREAM, ENCODE,
            ("Slices are larger than the MTU allows: sending byte-range "
             "fragments instead (set wfenc max-slice-size to at most %u).",
                max),
            ("slice of %" G_GSIZE_FORMAT " bytes at mtu %u",
                self->slices[i].size, GST_RTP_BASE_PAYLOAD_MTU (self)));
      }
      return FALSE;
    }
  }

  h->type = WF_RTP_SLICE;
  h->count = (guint16) self->slices[0].count;
  for (i = 0; i < n;) {
    const WfSlice *first = &self->slices[i];
    gsize j = i, bytes = 0;
    guint32 verts = 0;
    GstBuffer *p;

    while (j < n && bytes + self->slices[j].size <= max) {
      bytes += self->slices[j].size;
      verts += self->slices[j].num_vertices;
      j++;
    }
    h->index = (guint16) first->index;
    h->first_vertex = first->first_vertex;
    h->num_vertices = verts;
    p = gst_rtp_wf_pay_packet (self, h, src, first->offset, bytes, FALSE, pts);
    if (!p)
      goto failed;
    gst_buffer_list_add (list, p);
    i = j;
  }
  GST_OBJECT_LOCK (self);
  self->sliced++;
  self->slice_packets += gst_buffer_list_length (list) - before;
  GST_OBJECT_UNLOCK (self);
  return TRUE;

failed:
  /* take back what was added, the caller fragments the frame */
  gst_buffer_list_remove (list, before, gst_buffer_list_length (list) - before);
  return FALSE;
}

/* Adds config packets to list when they are due before a unit at pts. */
static gboolean
gst_rtp_wf_pay_maybe_config (GstRtpWfPay *self, GstClockTime pts, gboolean key,
    GstBufferList *list)
{
  WfRtpHeader h;
  gboolean send, requested;
  gint interval;
  guint before = gst_buffer_list_length (list);
  GstClockTime min_gap;

  GST_OBJECT_LOCK (self);
  interval = self->config_interval;
  requested = self->config_requested;
  self->config_requested = FALSE;
  min_gap = (GstClockTime) self->config_min_interval * GST_MSECOND;
  GST_OBJECT_UNLOCK (self);

  /* a request soon after the last config does not repeat it */
  if (requested && GST_CLOCK_TIME_IS_VALID (pts)
      && GST_CLOCK_TIME_IS_VALID (self->last_config_pts)
      && pts >= self->last_config_pts
      && pts - self->last_config_pts < min_gap) {
    GST_DEBUG_OBJECT (self,
        "config requested %" GST_TIME_FORMAT " after the "
        "last one: not repeated",
        GST_TIME_ARGS (pts - self->last_config_pts));
    requested = FALSE;
  }

  send = self->config_pending || requested || (interval < 0 && key);
  if (!send && interval > 0 && GST_CLOCK_TIME_IS_VALID (pts)) {
    send = !GST_CLOCK_TIME_IS_VALID (self->last_config_pts)
        || pts < self->last_config_pts
        || pts - self->last_config_pts >= (GstClockTime) interval * GST_SECOND;
  }
  if (!send || !self->config)
    return TRUE;

  memset (&h, 0, sizeof (h));
  h.type = WF_RTP_CONFIG;
  h.crc = self->crc;
  h.config_tag = (guint8) (self->crc & 0xff);
  if (!gst_rtp_wf_pay_pieces (self, &h, self->config, pts, list))
    return FALSE;
  self->config_pending = FALSE;
  self->last_config_pts = pts;
  GST_OBJECT_LOCK (self);
  self->configs_sent++;
  self->config_packets += gst_buffer_list_length (list) - before;
  GST_OBJECT_UNLOCK (self);
  GST_DEBUG_OBJECT (self, "config (%u packets) before %" GST_TIME_FORMAT,
      gst_buffer_list_length (list) - before, GST_TIME_ARGS (pts));
  return TRUE;
}

static GstFlowReturn
gst_rtp_wf_pay_push (GstRtpWfPay *self, GstBufferList *list)
{
  guint n = gst_buffer_list_length (list);

  if (n == 0) {
    gst_buffer_list_unref (list);
    return GST_FLOW_OK;
  }
  GST_OBJECT_LOCK (self);
  self->packets += n;
  GST_OBJECT_UNLOCK (self);
  return gst_rtp_base_payload_push_list (GST_RTP_BASE_PAYLOAD (self), list);
}

/* Sends the held empty frames as one EMPTY_RUN packet. */
static GstFlowReturn
gst_rtp_wf_pay_flush_run (GstRtpWfPay *self)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  GstClockTime pts0;
  GstBufferList *list;
  GstBuffer *out;
  WfRtpHeader h;
  WfFrameType type;
  guint32 number = 0;
  guint8 *p;
  gsize pos, cap;
  guint i;

  if (self->run_len == 0)
    return GST_FLOW_OK;
  pts0 = GST_BUFFER_PTS (self->run[0]);
  list = gst_buffer_list_new ();
  if (!gst_rtp_wf_pay_maybe_config (self, pts0, FALSE, list))
    goto failed;

  memset (&h, 0, sizeof (h));
  h.type = WF_RTP_EMPTY_RUN;
  h.config_tag = (guint8) (self->crc & 0xff);
  h.count = (guint16) self->run_len;
  {
    GstMapInfo m;

    if (gst_buffer_map (self->run[0], &m, GST_MAP_READ)) {
      wf_frame_peek (m.data, m.size, &type, &number);
      gst_buffer_unmap (self->run[0], &m);
    }
  }
  h.number = (guint16) number;
  cap = WF_RTP_RUN_HEADER + self->run_bytes;
  out = gst_rtp_base_payload_allocate_output_buffer (GST_RTP_BASE_PAYLOAD (
                                                         self),
      cap, 0, 0);
  if (!out || !gst_rtp_buffer_map (out, GST_MAP_WRITE, &rtp)) {
    gst_clear_buffer (&out);
    goto failed;
  }
  p = gst_rtp_buffer_get_payload (&rtp);
  wf_rtp_header_write (&h, p, cap, &pos);
  for (i = 0; i < self->run_len; i++) {
    GstClockTime pts = GST_BUFFER_PTS (self->run[i]);
    guint32 offset = 0;
    gsize w = 0;
    GstMapInfo m;

    if (i > 0 && GST_CLOCK_TIME_IS_VALID (pts) && GST_CLOCK_TIME_IS_VALID (pts0)
        && pts > pts0)
      offset = (guint32) gst_util_uint64_scale_round (pts - pts0,
          WF_RTP_CLOCK_RATE, GST_SECOND);
    /* offsets must increase even for frames without timestamps */
    if (i > 0 && offset < i)
      offset = i;
    if (gst_buffer_map (self->run[i], &m, GST_MAP_READ)) {
      wf_rtp_run_entry_write (offset, m.data, m.size, p + pos, cap - pos, &w);
      gst_buffer_unmap (self->run[i], &m);
    }
    pos += w;
  }
  gst_rtp_buffer_set_marker (&rtp, !self->in_run);
  gst_rtp_buffer_unmap (&rtp);
  GST_BUFFER_PTS (out) = pts0;
  gst_buffer_list_add (list, out);

  GST_OBJECT_LOCK (self);
  self->empty_runs++;
  GST_OBJECT_UNLOCK (self);
  self->in_run = TRUE;
  gst_rtp_wf_pay_clear_run (self);
  return gst_rtp_wf_pay_push (self, list);

failed:
  gst_buffer_list_unref (list);
  gst_rtp_wf_pay_clear_run (self);
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not build an empty-run packet"));
  return GST_FLOW_ERROR;
}

static GstFlowReturn
gst_rtp_wf_pay_handle_buffer (GstRTPBasePayload *pay, GstBuffer *buf)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (pay);
  GstClockTime pts = GST_BUFFER_PTS (buf);
  GstBufferList *list;
  GstFlowReturn ret;
  WfRtpHeader h;
  WfAccessInfo info = { 0 };
  WfFrameType type;
  GstMapInfo map;
  guint32 number;
  gsize size;
  guint max, max_run;
  int st;

  if (!self->config)
    goto not_negotiated;
  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    goto map_failed;
  size = map.size;
  /* a coded frame, or a segment-mode access unit (an I-frame when a key
   * basis leads: a large unit, fragmented like a large I-frame), of the
   * kind the config names */
  st = wf_access_peek (map.data, map.size, &info);
  if (st == WF_OK
      && (info.profile == WF_PROFILE_SEGMENT)
          != (self->profile == WF_PROFILE_SEGMENT))
    st = WF_ERR_VERSION;
  type = info.type;
  number = info.number;
  gst_buffer_unmap (buf, &map);
  if (st != WF_OK)
    goto not_a_frame;
  if (size > WF_RTP_MAX_UNIT)
    goto too_large;
  max = gst_rtp_wf_pay_max_payload (self);
  GST_OBJECT_LOCK (self);
  max_run = self->max_empty_run;
  self->frames++;
  if (type == WF_FRAME_EMPTY)
    self->empty_frames++;
  GST_OBJECT_UNLOCK (self);

  if (type == WF_FRAME_EMPTY
      && WF_RTP_RUN_HEADER + WF_RTP_RUN_ENTRY_HEADER + size <= max
      && size <= 0xffff) {
    /* held until the run is full, would overflow the packet or ends */
    if (self->run_len > 0
        && (self->run_len >= max_run
            || WF_RTP_RUN_HEADER + self->run_bytes + WF_RTP_RUN_ENTRY_HEADER
                    + size
                > max)) {
      ret = gst_rtp_wf_pay_flush_run (self);
      if (ret != GST_FLOW_OK) {
        gst_buffer_unref (buf);
        return ret;
      }
    }
    self->run[self->run_len++] = buf;
    self->run_bytes += WF_RTP_RUN_ENTRY_HEADER + size;
    if (self->run_len >= max_run)
      return gst_rtp_wf_pay_flush_run (self);
    return GST_FLOW_OK;
  }

  ret = gst_rtp_wf_pay_flush_run (self);
  if (ret != GST_FLOW_OK) {
    gst_buffer_unref (buf);
    return ret;
  }
  self->in_run = FALSE;
  list = gst_buffer_list_new ();
  if (!gst_rtp_wf_pay_maybe_config (self, pts, type == WF_FRAME_I, list))
    goto mtu_too_small;
  memset (&h, 0, sizeof (h));
  h.key = type == WF_FRAME_I;
  h.config_tag = (guint8) (self->crc & 0xff);
  h.number = (guint16) number;
  if (WF_RTP_FRAME_HEADER + size <= max) {
    GstBuffer *p;

    h.type = WF_RTP_FRAME;
    p = gst_rtp_wf_pay_packet (self, &h, buf, 0, size, FALSE, pts);
    if (!p)
      goto mtu_too_small;
    gst_buffer_list_add (list, p);
  } else if (!gst_rtp_wf_pay_slices (self, &h, buf, pts, list)) {
    h.type = WF_RTP_FRAGMENT;
    if (!gst_rtp_wf_pay_pieces (self, &h, buf, pts, list))
      goto mtu_too_small;
    GST_OBJECT_LOCK (self);
    self->fragmented++;
    GST_OBJECT_UNLOCK (self);
  }
  gst_buffer_unref (buf);
  return gst_rtp_wf_pay_push (self, list);

not_negotiated:
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("a buffer arrived before the caps"));
  gst_buffer_unref (buf);
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not map a buffer"));
  gst_buffer_unref (buf);
  return GST_FLOW_ERROR;
not_a_frame:
  GST_ELEMENT_WARNING (self, STREAM, FORMAT,
      ("Dropped a buffer that is not a coded wireframe frame."),
      ("buffer at %" GST_TIME_FORMAT ": %s", GST_TIME_ARGS (pts),
          wf_strerror (st)));
  gst_buffer_unref (buf);
  return GST_FLOW_OK;
too_large:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("A coded frame is too large to stream over RTP."),
      ("frame of %" G_GSIZE_FORMAT " bytes, at most %u", size,
          WF_RTP_MAX_UNIT));
  gst_buffer_unref (buf);
  return GST_FLOW_ERROR;
mtu_too_small:
  gst_buffer_list_unref (list);
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
      ("The MTU is too small to carry this stream."),
      ("mtu %u: a unit would need more than %u packets",
          GST_RTP_BASE_PAYLOAD_MTU (self), WF_RTP_MAX_PIECES));
  gst_buffer_unref (buf);
  return GST_FLOW_ERROR;
}

static gboolean
gst_rtp_wf_pay_sink_event (GstRTPBasePayload *pay, GstEvent *event)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (pay);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_EOS:
      /* the empty frames held back go out before EOS */
      gst_rtp_wf_pay_flush_run (self);
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_rtp_wf_pay_clear_run (self);
      self->in_run = FALSE;
      break;
    case GST_EVENT_CUSTOM_DOWNSTREAM:
      /* wfenc announces the I-frame it codes for a key unit request */
      if (gst_video_event_is_force_key_unit (event)) {
        GST_OBJECT_LOCK (self);
        self->config_requested = TRUE;
        GST_OBJECT_UNLOCK (self);
      }
      break;
    default:
      break;
  }
  return GST_RTP_BASE_PAYLOAD_CLASS (parent_class)->sink_event (pay, event);
}

static gboolean
gst_rtp_wf_pay_src_event (GstRTPBasePayload *pay, GstEvent *event)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (pay);

  /* a receiver (or rtpbin on a PLI) asks for a key unit: send the config
   * with the next frame and let the event go on to the encoder */
  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_UPSTREAM
      && gst_video_event_is_force_key_unit (event)) {
    GST_DEBUG_OBJECT (self, "key unit requested: config with the next frame");
    GST_OBJECT_LOCK (self);
    self->config_requested = TRUE;
    GST_OBJECT_UNLOCK (self);
  }
  return GST_RTP_BASE_PAYLOAD_CLASS (parent_class)->src_event (pay, event);
}

/* The latency it adds: an empty frame waits for up to max-empty-run - 1
 * more before its run goes out. */
static gboolean
gst_rtp_wf_pay_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstRtpWfPay *self = GST_RTP_WF_PAY (parent);
  GstRTPBasePayload *pay = GST_RTP_BASE_PAYLOAD (parent);
  GstClockTime min, max, hold;
  gboolean live;
  guint run;
  gint n, d;

  if (GST_QUERY_TYPE (query) != GST_QUERY_LATENCY)
    return self->base_src_query ? self->base_src_query (pad, parent, query)
                                : gst_pad_query_default (pad, parent, query);
  if (!gst_pad_peer_query (GST_RTP_BASE_PAYLOAD_SINKPAD (pay), query))
    return FALSE;
  gst_query_parse_latency (query, &live, &min, &max);
  GST_OBJECT_LOCK (self);
  run = self->max_empty_run;
  n = self->fps_n;
  d = self->fps_d;
  GST_OBJECT_UNLOCK (self);
  hold = run > 1 && n > 0 && d > 0
      ? gst_util_uint64_scale_ceil ((guint64) (run - 1) * GST_SECOND, d, n)
      : 0;
  min += hold;
  if (GST_CLOCK_TIME_IS_VALID (max))
    max += hold;
  GST_DEBUG_OBJECT (self, "adding %" GST_TIME_FORMAT " of latency",
      GST_TIME_ARGS (hold));
  gst_query_set_latency (query, live, min, max);
  return TRUE;
}
