/**
 * SECTION:element-wfrender
 * @title: wfrender
 *
 * Draws raw animated wireframe frames (application/x-wireframe, the model in
 * the caps) as video: every unique edge of the model's faces becomes an
 * anti-aliased line, nearer lines brighter than farther ones (depth cueing).
 * The camera orbits the model's bounding box, which it fits automatically;
 * #GstWfRender:azimuth, #GstWfRender:elevation, #GstWfRender:distance and
 * #GstWfRender:fov move it and may be changed while playing, and
 * #GstWfRender:auto-rotate turns it with the stream time. The output size
 * comes from downstream (640x480 when free), the frame rate is the stream's.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 wftestsrc ! wfrender ! videoconvert ! autovideosink
 * gst-launch-1.0 wftestsrc num-buffers=1 ! wfrender elevation=10 ! pngenc ! \
 *     filesink location=head.png
 * gst-launch-1.0 wftestsrc ! wfenc ! wfdec ! wfrender auto-rotate=30 \
 *     line-color=0xff80ff80 ! video/x-raw,width=1280,height=720 ! \
 *     videoconvert ! autovideosink
 * ]|
 */
#include "gstwfrender.h"
#include "wfcaps.h"

#include <math.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_wf_render_debug);
#define GST_CAT_DEFAULT gst_wf_render_debug

#define DEFAULT_AZIMUTH WF_RASTER_DEFAULT_AZIMUTH
#define DEFAULT_ELEVATION WF_RASTER_DEFAULT_ELEVATION
#define DEFAULT_DISTANCE WF_RASTER_DEFAULT_DISTANCE
#define DEFAULT_FOV WF_RASTER_DEFAULT_FOV
#define DEFAULT_AUTO_ROTATE 0.0
#define DEFAULT_DEPTH_CUE WF_RASTER_DEFAULT_DEPTH_CUE
#define DEFAULT_HIDDEN_LINES FALSE
#define DEFAULT_LINE_COLOR 0xffffffff
#define DEFAULT_BACKGROUND_COLOR 0xff000000
#define DEFAULT_WIDTH 640
#define DEFAULT_HEIGHT 480

enum
{
  PROP_0,
  PROP_AZIMUTH,
  PROP_ELEVATION,
  PROP_DISTANCE,
  PROP_FOV,
  PROP_AUTO_ROTATE,
  PROP_DEPTH_CUE,
  PROP_HIDDEN_LINES,
  PROP_LINE_COLOR,
  PROP_BACKGROUND_COLOR
};

#define VIDEO_CAPS                                            \
  "video/x-raw, format = (string) { RGBA, BGRx }, "           \
  "width = (int) [ 1, 16384 ], height = (int) [ 1, 16384 ], " \
  "framerate = (fraction) [ 1/2147483647, 2147483647/1 ], "   \
  "pixel-aspect-ratio = (fraction) 1/1"

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VIDEO_CAPS));

#define gst_wf_render_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfRender, gst_wf_render, GST_TYPE_BASE_TRANSFORM,
    GST_DEBUG_CATEGORY_INIT (gst_wf_render_debug, "wfrender", 0,
        "wireframe renderer"));
/* Classed and ranked as a video decoder (like rsvgdec for SVG) so that
 * decodebin and playbin can turn a wireframe stream into pictures. */
GST_ELEMENT_REGISTER_DEFINE (wfrender, "wfrender", GST_RANK_MARGINAL,
    GST_TYPE_WF_RENDER);

static void gst_wf_render_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_render_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_wf_render_start (GstBaseTransform *trans);
static gboolean gst_wf_render_stop (GstBaseTransform *trans);
static GstCaps *gst_wf_render_transform_caps (GstBaseTransform *trans,
    GstPadDirection direction, GstCaps *caps, GstCaps *filter);
static GstCaps *gst_wf_render_fixate_caps (GstBaseTransform *trans,
    GstPadDirection direction, GstCaps *caps, GstCaps *othercaps);
static gboolean gst_wf_render_set_caps (GstBaseTransform *trans,
    GstCaps *incaps, GstCaps *outcaps);
static gboolean gst_wf_render_transform_size (GstBaseTransform *trans,
    GstPadDirection direction, GstCaps *caps, gsize size, GstCaps *othercaps,
    gsize *othersize);
static GstFlowReturn gst_wf_render_transform (GstBaseTransform *trans,
    GstBuffer *inbuf, GstBuffer *outbuf);

static void
gst_wf_render_class_init (GstWfRenderClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags flags = G_PARAM_READWRITE | GST_PARAM_CONTROLLABLE
      | GST_PARAM_MUTABLE_PLAYING | G_PARAM_STATIC_STRINGS;

  gobject_class->set_property = gst_wf_render_set_property;
  gobject_class->get_property = gst_wf_render_get_property;

  g_object_class_install_property (gobject_class, PROP_AZIMUTH,
      g_param_spec_double ("azimuth", "Azimuth",
          "Camera angle around the model's vertical (+y) axis in degrees; "
          "0 looks at the model's front (from +z)",
          -360.0, 360.0, DEFAULT_AZIMUTH, flags));
  g_object_class_install_property (gobject_class, PROP_ELEVATION,
      g_param_spec_double ("elevation", "Elevation",
          "Camera angle above the model's horizontal plane in degrees", -89.9,
          89.9, DEFAULT_ELEVATION, flags));
  g_object_class_install_property (gobject_class, PROP_DISTANCE,
      g_param_spec_double ("distance", "Distance",
          "Camera distance as a multiple of the distance at which the "
          "model's bounding sphere just fills the view",
          0.01, 100.0, DEFAULT_DISTANCE, flags));
  g_object_class_install_property (gobject_class, PROP_FOV,
      g_param_spec_double ("fov", "Field of view",
          "Vertical field of view in degrees (horizontal when the picture "
          "is taller than wide)",
          1.0, 170.0, DEFAULT_FOV, flags));
  g_object_class_install_property (gobject_class, PROP_AUTO_ROTATE,
      g_param_spec_double ("auto-rotate", "Auto-rotate",
          "Turns the camera around the model by this many degrees per "
          "second of stream time (added to azimuth; 0 = still)",
          -3600.0, 3600.0, DEFAULT_AUTO_ROTATE, flags));
  g_object_class_install_property (gobject_class, PROP_DEPTH_CUE,
      g_param_spec_double ("depth-cue", "Depth cue",
          "How much dimmer the farthest lines are than the nearest "
          "(0 = all equal, 1 = the farthest vanish)",
          0.0, 1.0, DEFAULT_DEPTH_CUE, flags));
  g_object_class_install_property (gobject_class, PROP_HIDDEN_LINES,
      g_param_spec_boolean ("hidden-lines", "Hidden lines",
          "Hide the lines behind the model's faces, as if it were solid",
          DEFAULT_HIDDEN_LINES, flags));
  g_object_class_install_property (gobject_class, PROP_LINE_COLOR,
      g_param_spec_uint ("line-color", "Line color",
          "Colour of the lines as 0xAARRGGBB (alpha scales their opacity)", 0,
          G_MAXUINT32, DEFAULT_LINE_COLOR, flags));
  g_object_class_install_property (gobject_class, PROP_BACKGROUND_COLOR,
      g_param_spec_uint ("background-color", "Background color",
          "Background colour as 0xAARRGGBB (alpha goes to RGBA output)", 0,
          G_MAXUINT32, DEFAULT_BACKGROUND_COLOR, flags));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Wireframe renderer",
      "Codec/Decoder/Video/Wireframe",
      "Draws animated wireframe meshes as anti-aliased, depth-cued video",
      "gst-wireframe developers");

  trans_class->start = GST_DEBUG_FUNCPTR (gst_wf_render_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_wf_render_stop);
  trans_class->transform_caps = GST_DEBUG_FUNCPTR (
      gst_wf_render_transform_caps);
  trans_class->fixate_caps = GST_DEBUG_FUNCPTR (gst_wf_render_fixate_caps);
  trans_class->set_caps = GST_DEBUG_FUNCPTR (gst_wf_render_set_caps);
  trans_class->transform_size = GST_DEBUG_FUNCPTR (
      gst_wf_render_transform_size);
  trans_class->transform = GST_DEBUG_FUNCPTR (gst_wf_render_transform);
  trans_class->passthrough_on_same_caps = FALSE;
}

static void
gst_wf_render_init (GstWfRender *self)
{
  self->azimuth = DEFAULT_AZIMUTH;
  self->elevation = DEFAULT_ELEVATION;
  self->distance = DEFAULT_DISTANCE;
  self->fov = DEFAULT_FOV;
  self->auto_rotate = DEFAULT_AUTO_ROTATE;
  self->depth_cue = DEFAULT_DEPTH_CUE;
  self->hidden_lines = DEFAULT_HIDDEN_LINES;
  self->line_color = DEFAULT_LINE_COLOR;
  self->background_color = DEFAULT_BACKGROUND_COLOR;
  gst_video_info_init (&self->out_info);
  /* Late frames are not worth drawing for a live sink. */
  gst_base_transform_set_qos_enabled (GST_BASE_TRANSFORM (self), TRUE);
}

static void
gst_wf_render_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstWfRender *self = GST_WF_RENDER (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_AZIMUTH:
      self->azimuth = g_value_get_double (value);
      break;
    case PROP_ELEVATION:
      self->elevation = g_value_get_double (value);
      break;
    case PROP_DISTANCE:
      self->distance = g_value_get_double (value);
      break;
    case PROP_FOV:
      self->fov = g_value_get_double (value);
      break;
    case PROP_AUTO_ROTATE:
      self->auto_rotate = g_value_get_double (value);
      break;
    case PROP_DEPTH_CUE:
      self->depth_cue = g_value_get_double (value);
      break;
    case PROP_HIDDEN_LINES:
      self->hidden_lines = g_value_get_boolean (value);
      break;
    case PROP_LINE_COLOR:
      self->line_color = g_value_get_uint (value);
      break;
    case PROP_BACKGROUND_COLOR:
      self->background_color = g_value_get_uint (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_render_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfRender *self = GST_WF_RENDER (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_AZIMUTH:
      g_value_set_double (value, self->azimuth);
      break;
    case PROP_ELEVATION:
      g_value_set_double (value, self->elevation);
      break;
    case PROP_DISTANCE:
      g_value_set_double (value, self->distance);
      break;
    case PROP_FOV:
      g_value_set_double (value, self->fov);
      break;
    case PROP_AUTO_ROTATE:
      g_value_set_double (value, self->auto_rotate);
      break;
    case PROP_DEPTH_CUE:
      g_value_set_double (value, self->depth_cue);
      break;
    case PROP_HIDDEN_LINES:
      g_value_set_boolean (value, self->hidden_lines);
      break;
    case PROP_LINE_COLOR:
      g_value_set_uint (value, self->line_color);
      break;
    case PROP_BACKGROUND_COLOR:
      g_value_set_uint (value, self->background_color);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static gboolean
gst_wf_render_start (GstBaseTransform *trans)
{
  GstWfRender *self = GST_WF_RENDER (trans);

  self->frames = 0;
  self->dropped = 0;
  self->applied = FALSE;
  return TRUE;
}

static gboolean
gst_wf_render_stop (GstBaseTransform *trans)
{
  GstWfRender *self = GST_WF_RENDER (trans);

  if (self->dropped)
    GST_INFO_OBJECT (self, "dropped %" G_GUINT64_FORMAT " bad frames",
        self->dropped);
  wf_raster_free (self->raster);
  self->raster = NULL;
  wf_scene_free (self->scene);
  self->scene = NULL;
  return TRUE;
}

/* Wireframe caps become video caps of any size in our formats and the
 * other way round; the frame rate carries over. */
static GstCaps *
gst_wf_render_transform_caps (GstBaseTransform *trans,
    GstPadDirection direction, GstCaps *caps, GstCaps *filter)
{
  GstCaps *res = gst_caps_new_empty ();
  guint i;

  for (i = 0; i < gst_caps_get_size (caps); i++) {
    const GstStructure *s = gst_caps_get_structure (caps, i);
    const GValue *fr = gst_structure_get_value (s, "framerate");
    GstStructure *o;

    if (direction == GST_PAD_SINK) {
      GValue formats = G_VALUE_INIT, f = G_VALUE_INIT;

      o = gst_structure_new ("video/x-raw", "width", GST_TYPE_INT_RANGE, 1,
          WF_RASTER_MAX_SIZE, "height", GST_TYPE_INT_RANGE, 1,
          WF_RASTER_MAX_SIZE, "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1,
          NULL);
      g_value_init (&formats, GST_TYPE_LIST);
      g_value_init (&f, G_TYPE_STRING);
      g_value_set_static_string (&f, "RGBA");
      gst_value_list_append_value (&formats, &f);
      g_value_set_static_string (&f, "BGRx");
      gst_value_list_append_value (&formats, &f);
      gst_structure_take_value (o, "format", &formats);
      g_value_unset (&f);
    } else {
      o = gst_structure_new_empty (WF_CAPS_RAW_NAME);
    }
    if (fr)
      gst_structure_set_value (o, "framerate", fr);
    else
      gst_structure_set (o, "framerate", GST_TYPE_FRACTION_RANGE, 1, G_MAXINT,
          G_MAXINT, 1, NULL);
    res = gst_caps_merge_structure (res, o);
  }

  if (filter) {
    GstCaps *tmp = gst_caps_intersect_full (filter, res,
        GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (res);
    res = tmp;
  }
  GST_DEBUG_OBJECT (trans, "%s %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
      direction == GST_PAD_SINK ? "sink" : "src", caps, res);
  return res;
}

static GstCaps *
gst_wf_render_fixate_caps (GstBaseTransform *trans, GstPadDirection direction,
    GstCaps *caps, GstCaps *othercaps)
{
  if (direction == GST_PAD_SINK) {
    const GstStructure *in = gst_caps_get_structure (caps, 0);
    GstStructure *s;
    gint n = 30, d = 1;

    othercaps = gst_caps_truncate (othercaps);
    othercaps = gst_caps_make_writable (othercaps);
    s = gst_caps_get_structure (othercaps, 0);
    gst_structure_fixate_field_nearest_int (s, "width", DEFAULT_WIDTH);
    gst_structure_fixate_field_nearest_int (s, "height", DEFAULT_HEIGHT);
    if (gst_structure_get_fraction (in, "framerate", &n, &d))
      gst_structure_fixate_field_nearest_fraction (s, "framerate", n, d);
    if (gst_structure_has_field (s, "pixel-aspect-ratio"))
      gst_structure_fixate_field_nearest_fraction (s, "pixel-aspect-ratio", 1,
          1);
  }
  return gst_caps_fixate (othercaps);
}

static gboolean
gst_wf_render_set_caps (GstBaseTransform *trans, GstCaps *incaps,
    GstCaps *outcaps)
{
  GstWfRender *self = GST_WF_RENDER (trans);
  GstVideoInfo info;
  WfScene *scene;
  WfRaster *raster;
  gchar *error = NULL;
  gint fps_n, fps_d;
  int st = WF_OK;

  scene = wf_gst_caps_parse (incaps, WF_CAPS_RAW_NAME, &fps_n, &fps_d, &error);
  if (!scene)
    goto bad_model;
  if (!gst_video_info_from_caps (&info, outcaps))
    goto bad_video;
  if (GST_VIDEO_INFO_FORMAT (&info) != GST_VIDEO_FORMAT_RGBA
      && GST_VIDEO_INFO_FORMAT (&info) != GST_VIDEO_FORMAT_BGRx)
    goto bad_video;

  /* Created here, once per model and size: drawing allocates nothing. */
  raster = wf_raster_new (scene, GST_VIDEO_INFO_WIDTH (&info),
      GST_VIDEO_INFO_HEIGHT (&info), &st);
  if (!raster)
    goto no_raster;

  wf_raster_free (self->raster);
  wf_scene_free (self->scene);
  self->raster = raster;
  self->scene = scene;
  self->out_info = info;
  self->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  self->fps_n = fps_n;
  self->fps_d = fps_d;
  self->applied = FALSE;
  GST_INFO_OBJECT (self,
      "%u vertices in %u nodes, %" G_GSIZE_FORMAT " edges, %dx%d %s",
      scene->num_vertices, scene->num_nodes, wf_raster_num_edges (raster),
      GST_VIDEO_INFO_WIDTH (&info), GST_VIDEO_INFO_HEIGHT (&info),
      gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (&info)));
  return TRUE;

bad_model:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("The input does not carry a usable wireframe model."),
      ("%s", error ? error : "unknown error"));
  g_free (error);
  return FALSE;
bad_video:
  wf_scene_free (scene);
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
      ("Cannot render to %" GST_PTR_FORMAT ".", outcaps), (NULL));
  return FALSE;
no_raster:
  wf_scene_free (scene);
  GST_ELEMENT_ERROR (self, LIBRARY, INIT,
      ("Could not set up the renderer for this model."),
      ("%s", wf_strerror (st)));
  return FALSE;
}

static gboolean
gst_wf_render_transform_size (GstBaseTransform *trans,
    GstPadDirection direction, GstCaps *caps, gsize size, GstCaps *othercaps,
    gsize *othersize)
{
  GstVideoInfo info;

  /* Only the output size is ever needed: one picture per frame. */
  if (direction != GST_PAD_SINK || !gst_video_info_from_caps (&info, othercaps))
    return FALSE;
  *othersize = GST_VIDEO_INFO_SIZE (&info);
  return TRUE;
}

static void
argb_to_rgba (guint argb, uint8_t rgba[4])
{
  rgba[0] = (argb >> 16) & 0xff;
  rgba[1] = (argb >> 8) & 0xff;
  rgba[2] = argb & 0xff;
  rgba[3] = (argb >> 24) & 0xff;
}

/* Takes the properties under the object lock and hands what changed to the
 * raster. */
static void
gst_wf_render_update (GstWfRender *self, GstBuffer *inbuf)
{
  GstBaseTransform *trans = GST_BASE_TRANSFORM (self);
  gdouble azimuth, elevation, distance, fov, auto_rotate, depth_cue;
  guint line, background;
  gboolean hidden;
  GstClockTime pts = GST_BUFFER_PTS (inbuf);
  gdouble t;

  GST_OBJECT_LOCK (self);
  azimuth = self->azimuth;
  elevation = self->elevation;
  distance = self->distance;
  fov = self->fov;
  auto_rotate = self->auto_rotate;
  depth_cue = self->depth_cue;
  hidden = self->hidden_lines;
  line = self->line_color;
  background = self->background_color;
  GST_OBJECT_UNLOCK (self);

  if (auto_rotate != 0.0) {
    GstClockTime st = GST_CLOCK_TIME_NONE;

    if (GST_CLOCK_TIME_IS_VALID (pts))
      st = gst_segment_to_stream_time (&trans->segment, GST_FORMAT_TIME, pts);
    if (GST_CLOCK_TIME_IS_VALID (st))
      t = (gdouble) st / GST_SECOND;
    else
      t = (gdouble) self->frames * self->fps_d / self->fps_n;
    azimuth = fmod (azimuth + auto_rotate * t, 360.0);
  }

  if (!self->applied || azimuth != self->cur_azimuth
      || elevation != self->cur_elevation || distance != self->cur_distance
      || fov != self->cur_fov) {
    /* The property ranges are the raster's, so this cannot fail. */
    if (wf_raster_set_camera (self->raster, azimuth, elevation, distance, fov)
        != WF_OK)
      GST_WARNING_OBJECT (self, "camera rejected");
    self->cur_azimuth = azimuth;
    self->cur_elevation = elevation;
    self->cur_distance = distance;
    self->cur_fov = fov;
  }
  if (!self->applied || depth_cue != self->cur_depth_cue) {
    wf_raster_set_depth_cue (self->raster, depth_cue);
    self->cur_depth_cue = depth_cue;
  }
  if (!self->applied || line != self->cur_line
      || background != self->cur_background) {
    uint8_t l[4], b[4];

    argb_to_rgba (line, l);
    argb_to_rgba (background, b);
    wf_raster_set_colors (self->raster, l, b);
    self->cur_line = line;
    self->cur_background = background;
  }
  wf_raster_set_hidden_lines (self->raster, hidden);
  self->applied = TRUE;
}

static GstFlowReturn
gst_wf_render_transform (GstBaseTransform *trans, GstBuffer *inbuf,
    GstBuffer *outbuf)
{
  GstWfRender *self = GST_WF_RENDER (trans);
  GstMapInfo in;
  GstVideoFrame frame;
  WfRasterFormat format;
  int st;

  if (!self->raster)
    goto not_negotiated;
  if (!gst_buffer_map (inbuf, &in, GST_MAP_READ))
    goto map_failed;
  /* Floats straight from the buffer: GStreamer memory is aligned, a
   * misaligned sub-buffer is refused like a wrong size. */
  if (in.size != self->frame_bytes
      || ((guintptr) in.data % G_ALIGNOF (float)) != 0)
    goto bad_frame;
  if (!gst_video_frame_map (&frame, &self->out_info, outbuf, GST_MAP_WRITE)) {
    gst_buffer_unmap (inbuf, &in);
    goto map_failed;
  }

  gst_wf_render_update (self, inbuf);
  format = GST_VIDEO_FRAME_FORMAT (&frame) == GST_VIDEO_FORMAT_RGBA
      ? WF_RASTER_RGBA
      : WF_RASTER_BGRX;
  st = wf_raster_draw (self->raster, (const float *) in.data,
      GST_VIDEO_FRAME_PLANE_DATA (&frame, 0),
      GST_VIDEO_FRAME_PLANE_STRIDE (&frame, 0), format);
  gst_video_frame_unmap (&frame);
  gst_buffer_unmap (inbuf, &in);
  if (st != WF_OK)
    goto draw_failed;
  self->frames++;
  return GST_FLOW_OK;

not_negotiated:
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("a frame arrived before the caps"));
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not map a buffer"));
  return GST_FLOW_ERROR;
bad_frame:
  self->dropped++;
  GST_ELEMENT_WARNING (self, STREAM, DECODE,
      ("Dropped a wireframe frame that does not fit the model."),
      ("frame of %" G_GSIZE_FORMAT " bytes, the model needs %" G_GSIZE_FORMAT
       " (%" G_GUINT64_FORMAT " dropped so far)",
          in.size, self->frame_bytes, self->dropped));
  gst_buffer_unmap (inbuf, &in);
  return GST_BASE_TRANSFORM_FLOW_DROPPED;
draw_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, FAILED, (NULL),
      ("drawing failed: %s", wf_strerror (st)));
  return GST_FLOW_ERROR;
}
