/**
 * SECTION:element-wfcmux
 * @title: wfcmux
 *
 * Records coded wireframe frames (application/x-wireframe-coded) as a `.wfc`
 * file, the container `wfcodec encode` writes (codec/FORMAT.md
 * "Container"): the model of the caps and the frame rate, then one
 * length-prefixed record per coded frame. `wfcdemux` (and `decodebin`,
 * `gst-play-1.0`) read it back, `wfcodec decode` too.
 *
 * A file holds one model: caps with another model or frame rate mid-stream
 * are an error (a new `levels` is fine: every I-frame carries its table).
 * Recording starts at the first I-frame: P-frames before it are dropped and
 * a key unit is requested upstream. Frame k of the file is shown at k / fps
 * seconds: a stream with holes in its timeline is recorded without them
 * (a warning says so).
 *
 * A stream of profile=segment is recorded as `wfcodec encode --profile
 * segment` writes it, one unit per record: an access unit that brings its
 * segment's basis becomes two records, the basis unit and the frame unit
 * (`wfcodec decode` reads the file; wfcdemux puts the two back together).
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=190 ! wfenc ! wfcmux ! \
 *     filesink location=head.wfc
 * gst-launch-1.0 wfsrc mesh-location=horse.obj location=gallop.pc2 ! \
 *     wfenc levels=1024 ! wfcmux ! filesink location=gallop.wfc
 * ]|
 */
#include "gstwfcmux.h"
#include "wfcaps.h"
#include "wfutil.h"

#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_wfc_mux_debug);
#define GST_CAT_DEFAULT gst_wfc_mux_debug

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_WFC_NAME));

#define gst_wfc_mux_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfcMux, gst_wfc_mux, GST_TYPE_ELEMENT,
    GST_DEBUG_CATEGORY_INIT (gst_wfc_mux_debug, "wfcmux", 0,
        "wireframe .wfc muxer"));
GST_ELEMENT_REGISTER_DEFINE (wfcmux, "wfcmux", GST_RANK_PRIMARY,
    GST_TYPE_WFC_MUX);

static GstFlowReturn gst_wfc_mux_chain (GstPad *pad, GstObject *parent,
    GstBuffer *buf);
static gboolean gst_wfc_mux_sink_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static GstStateChangeReturn gst_wfc_mux_change_state (GstElement *element,
    GstStateChange transition);

static void
gst_wfc_mux_finalize (GObject *object)
{
  wf_scene_free (GST_WFC_MUX (object)->scene);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_wfc_mux_class_init (GstWfcMuxClass *klass)
{
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  G_OBJECT_CLASS (klass)->finalize = gst_wfc_mux_finalize;

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Wireframe file muxer",
      "Codec/Muxer",
      "Writes coded wireframe animation frames to a .wfc file "
      "(the container of wfcodec)",
      "gst-wireframe team <gst-wireframe@example.org>");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_wfc_mux_change_state);
}

static void
gst_wfc_mux_reset (GstWfcMux *self)
{
  wf_scene_free (self->scene);
  self->scene = NULL;
  self->fps_n = self->fps_d = 0;
  self->header_written = FALSE;
  self->segment_sent = FALSE;
  self->records = 0;
  self->bytes = 0;
  self->first_pts = GST_CLOCK_TIME_NONE;
  self->gap_warned = FALSE;
  self->dropped = 0;
}

static void
gst_wfc_mux_init (GstWfcMux *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_mux_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_mux_sink_event));
  GST_PAD_SET_ACCEPT_TEMPLATE (self->sinkpad);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);
}

static gboolean
gst_wfc_mux_set_caps (GstWfcMux *self, GstCaps *caps)
{
  gchar *error = NULL;
  gint fps_n = 0, fps_d = 0;
  WfScene *scene = wf_gst_caps_parse (caps, WF_CAPS_CODED_NAME, &fps_n, &fps_d,
      &error);

  if (!scene) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("%s", error), (NULL));
    g_free (error);
    return FALSE;
  }
  if (self->scene) {
    gboolean same = wf_scene_checksum (scene) == wf_scene_checksum (self->scene)
        && (gint64) fps_n * self->fps_d == (gint64) self->fps_n * fps_d;

    wf_scene_free (scene);
    if (!same) {
      GST_ELEMENT_ERROR (self, STREAM, FORMAT,
          ("A .wfc file holds one model at one frame rate, and the stream "
           "changed its model or frame rate while recording."),
          (NULL));
      return FALSE;
    }
    return TRUE;
  }
  self->scene = scene;
  self->fps_n = fps_n;
  self->fps_d = fps_d;
  return gst_pad_push_event (self->srcpad,
      gst_event_new_caps (gst_static_pad_template_get_caps (&src_template)));
}

static gboolean
gst_wfc_mux_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfcMux *self = GST_WFC_MUX (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps;
      gboolean ret;

      gst_event_parse_caps (event, &caps);
      ret = gst_wfc_mux_set_caps (self, caps);
      gst_event_unref (event);
      return ret;
    }
    case GST_EVENT_SEGMENT: {
      /* the file is a byte stream written from its start */
      GstSegment segment;

      gst_event_unref (event);
      if (self->segment_sent)
        return TRUE;
      self->segment_sent = TRUE;
      gst_segment_init (&segment, GST_FORMAT_BYTES);
      return gst_pad_push_event (self->srcpad,
          gst_event_new_segment (&segment));
    }
    case GST_EVENT_GAP:
      /* the file's timeline has no holes */
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_EOS:
      if (self->scene && !self->header_written)
        GST_ELEMENT_WARNING (self, STREAM, MUX,
            ("The stream ended before its first I-frame: nothing recorded."),
            ("%u P-frames dropped", self->dropped));
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

static GstFlowReturn
gst_wfc_mux_push (GstWfcMux *self, GstBuffer *buf)
{
  gsize size = gst_buffer_get_size (buf);

  GST_BUFFER_OFFSET (buf) = self->bytes;
  GST_BUFFER_OFFSET_END (buf) = self->bytes + size;
  self->bytes += size;
  return gst_pad_push (self->srcpad, buf);
}

static GstFlowReturn
gst_wfc_mux_write_header (GstWfcMux *self)
{
  size_t size = wf_container_header_size (self->scene), written = 0;
  GstMapInfo map;
  GstBuffer *buf = wf_gst_frame_buffer_new (size, &map);
  int st;

  if (!buf)
    return GST_FLOW_ERROR;
  st = wf_container_write_header (self->scene,
      (double) self->fps_n / self->fps_d, map.data, size, &written);
  gst_buffer_unmap (buf, &map);
  if (st != WF_OK) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, STREAM, MUX,
        ("Cannot write the file header: %s.", wf_strerror (st)), (NULL));
    return GST_FLOW_ERROR;
  }
  GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_HEADER);
  self->header_written = TRUE;
  return gst_wfc_mux_push (self, buf);
}

/* One length-prefixed record of buf (taken). */
static GstFlowReturn
gst_wfc_mux_record (GstWfcMux *self, GstBuffer *buf)
{
  gsize size = gst_buffer_get_size (buf);
  GstBuffer *len;
  guint8 prefix[4];

  prefix[0] = (guint8) size;
  prefix[1] = (guint8) (size >> 8);
  prefix[2] = (guint8) (size >> 16);
  prefix[3] = (guint8) (size >> 24);
  len = gst_buffer_new_memdup (prefix, 4);
  gst_buffer_copy_into (len, buf,
      GST_BUFFER_COPY_TIMESTAMPS | GST_BUFFER_COPY_FLAGS, 0, -1);
  return gst_wfc_mux_push (self, gst_buffer_append (len, buf));
}

/* Bytes of the basis unit leading a segment-mode access unit (0: none, or
 * not one). */
static gsize
gst_wfc_mux_basis_size (GstBuffer *buf)
{
  WfSegmentAccess au;
  GstMapInfo map;
  gsize n = 0;

  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return 0;
  if (map.size > 0 && ((map.data[0] >> 2) & 3u) == (guint) WF_PROFILE_SEGMENT
      && wf_segment_access_peek (map.data, map.size, &au) == WF_OK)
    n = au.basis_size;
  gst_buffer_unmap (buf, &map);
  return n;
}

static GstFlowReturn
gst_wfc_mux_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstWfcMux *self = GST_WFC_MUX (parent);
  GstClockTime pts = GST_BUFFER_PTS (buf);
  gsize size = gst_buffer_get_size (buf);
  GstFlowReturn ret;
  gsize basis;

  if (!self->scene) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("wfcmux received a frame before its caps."), (NULL));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  if (!self->header_written) {
    if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT)) {
      if (self->dropped++ == 0)
        wf_gst_push_key_request (self->sinkpad, &self->request_count);
      GST_DEBUG_OBJECT (self, "dropping a P-frame before the first I-frame");
      gst_buffer_unref (buf);
      return GST_FLOW_OK;
    }
    ret = gst_wfc_mux_write_header (self);
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (buf);
      return ret;
    }
    self->first_pts = pts;
  }
  if (size == 0 || size > G_MAXUINT32) {
    GST_WARNING_OBJECT (self, "dropping a frame of %" G_GSIZE_FORMAT " bytes",
        size);
    gst_buffer_unref (buf);
    return GST_FLOW_OK;
  }
  if (!self->gap_warned && GST_CLOCK_TIME_IS_VALID (pts)
      && GST_CLOCK_TIME_IS_VALID (self->first_pts)) {
    GstClockTime expect = self->first_pts
        + wf_gst_frame_time (self->fps_n, self->fps_d, self->records);
    GstClockTime half = wf_gst_frame_time (self->fps_n, self->fps_d, 1) / 2;

    if (pts > expect + half || pts + half < expect) {
      self->gap_warned = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, MUX,
          ("The stream is not a regular sequence of frames: the file "
           "shows frame %" G_GUINT64_FORMAT " at %" GST_TIME_FORMAT
           " instead of %" GST_TIME_FORMAT ".",
              self->records, GST_TIME_ARGS (expect - self->first_pts),
              GST_TIME_ARGS (pts - self->first_pts)),
          (NULL));
    }
  }
  self->records++;
  /* the segment mode's files hold one unit per record */
  basis = gst_wfc_mux_basis_size (buf);
  if (basis > 0) {
    GstBuffer *rest = gst_buffer_copy_region (buf, GST_BUFFER_COPY_ALL, basis,
        size - basis);

    gst_buffer_resize (buf, 0, basis);
    ret = gst_wfc_mux_record (self, buf);
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (rest);
      return ret;
    }
    buf = rest;
  }
  return gst_wfc_mux_record (self, buf);
}

static GstStateChangeReturn
gst_wfc_mux_change_state (GstElement *element, GstStateChange transition)
{
  GstWfcMux *self = GST_WFC_MUX (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    gst_wfc_mux_reset (self);
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_wfc_mux_reset (self);
  return ret;
}
