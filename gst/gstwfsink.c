/**
 * SECTION:element-wfsink
 * @title: wfsink
 *
 * Writes raw animation frames to files through the meshio writers, the
 * format chosen by #GstWfSink:location: a `%` conversion (e.g.
 * `out/%04d.obj`) writes one OBJ per frame, numbered from 0, with the
 * model's nodes as `o` groups; `.pc2` a Point Cache 2 file and `.mdd` an MDD
 * point cache (time stamps from the frame rate), whose frame counts are
 * written when the stream ends; `.gltf` (with a `.bin` beside it) or `.glb`
 * a glTF 2.0 file holding the model and the frames as morph targets played
 * by a weights animation at the stream's frame rate (docs/files.md), written
 * when the stream ends. Any other location is refused with an
 * error before anything is written. The element is a `file://` URI handler.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=190 ! wfenc ! wfdec ! \
 *     wfsink location=decoded.pc2
 * gst-launch-1.0 wftestsrc num-buffers=190 ! wfsink location=head.mdd
 * gst-launch-1.0 wftestsrc num-buffers=10 ! wfsink location=frame%03d.obj
 * gst-launch-1.0 wftestsrc num-buffers=50 ! wfsink location=head.glb
 * ]|
 */
#include "gstwfsink.h"
#include "wfcaps.h"
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_wf_sink_debug);
#define GST_CAT_DEFAULT gst_wf_sink_debug

enum
{
  PROP_0,
  PROP_LOCATION
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

#define gst_wf_sink_parent_class parent_class
static void gst_wf_sink_uri_handler_init (gpointer g_iface,
    gpointer iface_data);

G_DEFINE_TYPE_WITH_CODE (GstWfSink, gst_wf_sink, GST_TYPE_BASE_SINK,
                         GST_DEBUG_CATEGORY_INIT (gst_wf_sink_debug, "wfsink",
                             0, "wireframe file sink");
                         G_IMPLEMENT_INTERFACE (GST_TYPE_URI_HANDLER,
                             gst_wf_sink_uri_handler_init));
GST_ELEMENT_REGISTER_DEFINE (wfsink, "wfsink", GST_RANK_NONE, GST_TYPE_WF_SINK);

static void gst_wf_sink_finalize (GObject *object);
static void gst_wf_sink_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_sink_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_wf_sink_set_caps (GstBaseSink *bsink, GstCaps *caps);
static gboolean gst_wf_sink_stop (GstBaseSink *bsink);
static GstFlowReturn gst_wf_sink_render (GstBaseSink *bsink, GstBuffer *buf);

static void
gst_wf_sink_class_init (GstWfSinkClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSinkClass *basesink_class = GST_BASE_SINK_CLASS (klass);

  gobject_class->finalize = gst_wf_sink_finalize;
  gobject_class->set_property = gst_wf_sink_set_property;
  gobject_class->get_property = gst_wf_sink_get_property;

  g_object_class_install_property (gobject_class, PROP_LOCATION,
      g_param_spec_string ("location", "Location",
          "Output: a .pc2 or .mdd point cache, a .gltf or .glb glTF 2.0 file "
          "(morph targets), or an OBJ file pattern with one integer "
          "conversion (e.g. out/%04d.obj) for one file per frame",
          NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_set_static_metadata (element_class, "Wireframe file sink",
      "Sink/File/Wireframe",
      "Writes animated wireframe frames to a PC2 or MDD point cache, a glTF "
      "2.0 file or a sequence of OBJ files",
      "gst-wireframe developers");

  basesink_class->set_caps = GST_DEBUG_FUNCPTR (gst_wf_sink_set_caps);
  basesink_class->stop = GST_DEBUG_FUNCPTR (gst_wf_sink_stop);
  basesink_class->render = GST_DEBUG_FUNCPTR (gst_wf_sink_render);
}

static void
gst_wf_sink_init (GstWfSink *sink)
{
  gst_base_sink_set_sync (GST_BASE_SINK (sink), FALSE);
}

static void
gst_wf_sink_finalize (GObject *object)
{
  GstWfSink *sink = GST_WF_SINK (object);

  g_free (sink->location);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_wf_sink_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstWfSink *sink = GST_WF_SINK (object);

  switch (prop_id) {
    case PROP_LOCATION:
      GST_OBJECT_LOCK (sink);
      g_free (sink->location);
      sink->location = g_value_dup_string (value);
      GST_OBJECT_UNLOCK (sink);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

static void
gst_wf_sink_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfSink *sink = GST_WF_SINK (object);

  switch (prop_id) {
    case PROP_LOCATION:
      GST_OBJECT_LOCK (sink);
      g_value_set_string (value, sink->location);
      GST_OBJECT_UNLOCK (sink);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

/* Closes the writers; FALSE (with an element error) if the file is bad. */
static gboolean
gst_wf_sink_close (GstWfSink *sink)
{
  int st = wf_pc2_writer_close (sink->pc2);
  int st2 = wf_mdd_writer_close (sink->mdd);
  int st3 = wf_gltf_writer_close (sink->gltf);

  if (st == WF_OK)
    st = st2;
  if (st == WF_OK)
    st = st3;
  sink->pc2 = NULL;
  sink->mdd = NULL;
  sink->gltf = NULL;
  wf_objseq_writer_close (sink->objseq);
  sink->objseq = NULL;
  wf_scene_free (sink->scene);
  sink->scene = NULL;
  if (st != WF_OK) {
    GST_ELEMENT_ERROR (sink, RESOURCE, CLOSE,
        ("Could not finish the file \"%s\": %s", sink->location,
            wf_meshio_last_error ()),
        ("%s", wf_meshio_strerror (st)));
    return FALSE;
  }
  return TRUE;
}

/* Case-insensitive test of a file name's extension. */
static gboolean
gst_wf_sink_has_ext (const gchar *path, const gchar *ext)
{
  gsize n = strlen (path), e = strlen (ext);

  return n > e && g_ascii_strcasecmp (path + n - e, ext) == 0;
}

static gboolean
gst_wf_sink_set_caps (GstBaseSink *bsink, GstCaps *caps)
{
  GstWfSink *sink = GST_WF_SINK (bsink);
  WfScene *scene;
  gchar *err = NULL, *location;
  gint fps_n = 0, fps_d = 1;
  int st;

  scene = wf_gst_caps_parse (caps, WF_CAPS_RAW_NAME, &fps_n, &fps_d, &err);
  if (!scene)
    goto bad_caps;
  if (sink->scene) {
    /* the same model again (e.g. a new frame rate): keep writing */
    if (wf_scene_checksum (scene) == wf_scene_checksum (sink->scene)) {
      wf_scene_free (scene);
      return TRUE;
    }
    wf_scene_free (scene);
    goto model_changed;
  }

  GST_OBJECT_LOCK (sink);
  location = g_strdup (sink->location);
  GST_OBJECT_UNLOCK (sink);
  if (!location || !*location) {
    g_free (location);
    wf_scene_free (scene);
    goto no_location;
  }
  sink->scene = scene;
  sink->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
  sink->frames = 0;
  if (strchr (location, '%'))
    st = wf_objseq_writer_open (location, sink->scene, 0, &sink->objseq);
  else if (gst_wf_sink_has_ext (location, ".pc2"))
    st = wf_pc2_writer_open (location, scene->num_vertices, &sink->pc2);
  else if (gst_wf_sink_has_ext (location, ".mdd"))
    st = wf_mdd_writer_open (location, scene->num_vertices,
        (double) fps_n / fps_d, &sink->mdd);
  else if (gst_wf_sink_has_ext (location, ".gltf")
      || gst_wf_sink_has_ext (location, ".glb"))
    st = wf_gltf_writer_open (location, scene,
        fps_n > 0 ? (double) fps_n / fps_d : 30.0, &sink->gltf);
  else {
    GST_ELEMENT_ERROR (sink, RESOURCE, SETTINGS,
        ("wfsink writes .pc2 and .mdd point caches, .gltf and .glb files "
         "and OBJ sequences (a location like out/%%04d.obj); \"%s\" is "
         "none of these.",
            location),
        (NULL));
    g_free (location);
    wf_scene_free (sink->scene);
    sink->scene = NULL;
    return FALSE;
  }
  if (st != WF_OK) {
    GST_ELEMENT_ERROR (sink, RESOURCE, OPEN_WRITE,
        ("Could not open \"%s\" for writing: %s", location,
            wf_meshio_last_error ()),
        ("%s", wf_meshio_strerror (st)));
    g_free (location);
    wf_scene_free (sink->scene);
    sink->scene = NULL;
    return FALSE;
  }
  g_free (location);
  return TRUE;

bad_caps:
  GST_ELEMENT_ERROR (sink, STREAM, FORMAT, ("Unusable input caps: %s.", err),
      ("caps %" GST_PTR_FORMAT, caps));
  g_free (err);
  return FALSE;
no_location:
  GST_ELEMENT_ERROR (sink, RESOURCE, NOT_FOUND,
      ("No file name given (location)."), (NULL));
  return FALSE;
model_changed:
  GST_ELEMENT_ERROR (sink, STREAM, FORMAT,
      ("The model changed in the middle of the stream; one file holds one "
       "model."),
      (NULL));
  return FALSE;
}

static gboolean
gst_wf_sink_stop (GstBaseSink *bsink)
{
  return gst_wf_sink_close (GST_WF_SINK (bsink));
}

static GstFlowReturn
gst_wf_sink_render (GstBaseSink *bsink, GstBuffer *buf)
{
  GstWfSink *sink = GST_WF_SINK (bsink);
  GstMapInfo map;
  int st;

  if (!sink->scene)
    goto not_negotiated;
  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    goto map_failed;
  if (map.size != sink->frame_bytes) {
    gst_buffer_unmap (buf, &map);
    goto wrong_size;
  }
  if (sink->pc2)
    st = wf_pc2_writer_write (sink->pc2, (const float *) map.data);
  else if (sink->mdd)
    st = wf_mdd_writer_write (sink->mdd, (const float *) map.data);
  else if (sink->gltf)
    st = wf_gltf_writer_write (sink->gltf, (const float *) map.data);
  else
    st = wf_objseq_writer_write (sink->objseq, (const float *) map.data);
  gst_buffer_unmap (buf, &map);
  if (st != WF_OK)
    goto write_failed;
  sink->frames++;
  return GST_FLOW_OK;

not_negotiated:
  GST_ELEMENT_ERROR (sink, CORE, NEGOTIATION, (NULL),
      ("a buffer arrived before the caps"));
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (sink, RESOURCE, FAILED, (NULL),
      ("could not map a buffer"));
  return GST_FLOW_ERROR;
wrong_size:
  GST_ELEMENT_ERROR (sink, STREAM, FORMAT,
      ("A frame does not match the model in the caps."),
      ("frame of %" G_GSIZE_FORMAT " bytes, the model needs %" G_GSIZE_FORMAT,
          gst_buffer_get_size (buf), sink->frame_bytes));
  return GST_FLOW_ERROR;
write_failed:
  GST_ELEMENT_ERROR (sink, RESOURCE, WRITE,
      ("Could not write frame %" G_GUINT64_FORMAT ": %s", sink->frames,
          wf_meshio_last_error ()),
      ("%s", wf_meshio_strerror (st)));
  return GST_FLOW_ERROR;
}

/* ------------------------------------------------------------ URI handler */

static GstURIType
gst_wf_sink_uri_get_type (GType type)
{
  return GST_URI_SINK;
}

static const gchar *const *
gst_wf_sink_uri_get_protocols (GType type)
{
  static const gchar *protocols[] = { "file", NULL };

  return protocols;
}

static gchar *
gst_wf_sink_uri_get_uri (GstURIHandler *handler)
{
  GstWfSink *sink = GST_WF_SINK (handler);
  gchar *uri = NULL;

  GST_OBJECT_LOCK (sink);
  if (sink->location)
    uri = gst_filename_to_uri (sink->location, NULL);
  GST_OBJECT_UNLOCK (sink);
  return uri;
}

static gboolean
gst_wf_sink_uri_set_uri (GstURIHandler *handler, const gchar *uri,
    GError **error)
{
  GstWfSink *sink = GST_WF_SINK (handler);
  gchar *path;

  if (GST_STATE (sink) >= GST_STATE_PAUSED) {
    g_set_error (error, GST_URI_ERROR, GST_URI_ERROR_BAD_STATE,
        "Changing the URI of wfsink while it runs is not supported");
    return FALSE;
  }
  path = g_filename_from_uri (uri, NULL, error);
  if (!path)
    return FALSE;
  g_object_set (sink, "location", path, NULL);
  g_free (path);
  return TRUE;
}

static void
gst_wf_sink_uri_handler_init (gpointer g_iface, gpointer iface_data)
{
  GstURIHandlerInterface *iface = (GstURIHandlerInterface *) g_iface;

  iface->get_type = gst_wf_sink_uri_get_type;
  iface->get_protocols = gst_wf_sink_uri_get_protocols;
  iface->get_uri = gst_wf_sink_uri_get_uri;
  iface->set_uri = gst_wf_sink_uri_set_uri;
}
