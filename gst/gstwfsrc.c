/**
 * SECTION:element-wfsrc
 * @title: wfsrc
 *
 * Reads an animated wireframe from files: the reference mesh from
 * #GstWfSrc:mesh-location (OBJ, OFF, PLY, STL, OM, glTF, FBX, Collada; OBJ
 * groups and glTF primitives become nodes) and its frames from
 * #GstWfSrc:animation-location: a point cache (.pc2, .mdd), a per-frame
 * pattern of mesh files such as `frames/%04d.obj` (numbered from any start,
 * as Blender writes them), or a glTF 2.0 / FBX / Collada file whose morph
 * targets, skins and node animation are baked to per-frame positions
 * (`walk.gltf#Run` or `walk.gltf#1` picks an animation by name or index).
 * Without mesh-location the mesh comes from the animation: the scene file
 * itself, or the first file of a frame pattern. Without an animation the
 * reference mesh is sent as a single frame. With #GstWfSrc:loop the
 * animation repeats, timestamps going on. The element is a `file://` URI
 * handler (the URI sets animation-location).
 *
 * Frame rates: the file's frames have the file's rate (PC2, MDD, glTF) or
 * #GstWfSrc:framerate (which overrides it, or gives one to a frame pattern;
 * 30/1 when neither says). Downstream may ask for another output rate
 * (`! application/x-wireframe,framerate=25/1`): the animation is then
 * *resampled*, keeping its speed and duration: output frame j shows the
 * file at time j / rate, linearly interpolated between the two file frames
 * around it (exact at the file's own frame times). Retiming instead (every
 * file frame played at the new rate) is what setting framerate does.
 * Negative rates play backwards from the segment's stop (or the end).
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 wfsrc mesh-location=horse-gallop/mesh.obj \
 *     animation-location=horse-gallop/anim.pc2 ! wfenc ! wfdec ! \
 *     wfsink location=decoded.pc2
 * gst-launch-1.0 wfsrc animation-location=walk.gltf#Run ! \
 *     application/x-wireframe,framerate=25/1 ! wfenc ! wfcmux ! \
 *     filesink location=walk.wfc
 * gst-launch-1.0 wfsrc animation-location='export/walk_%06d.obj' ! \
 *     wfrender ! videoconvert ! autovideosink
 * ]|
 */
#include "gstwfsrc.h"
#include "wfcaps.h"
#include "wfutil.h"

GST_DEBUG_CATEGORY_STATIC (gst_wf_src_debug);
#define GST_CAT_DEFAULT gst_wf_src_debug

#define DEFAULT_LOOP FALSE
#define DEFAULT_FPS_N 0
#define DEFAULT_FPS_D 1
/* when neither the property nor the file gives a rate */
#define FALLBACK_FPS 30

enum
{
  PROP_0,
  PROP_MESH_LOCATION,
  PROP_ANIMATION_LOCATION,
  PROP_LOOP,
  PROP_FRAMERATE
};

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

#define gst_wf_src_parent_class parent_class
static void gst_wf_src_uri_handler_init (gpointer g_iface, gpointer iface_data);

G_DEFINE_TYPE_WITH_CODE (GstWfSrc, gst_wf_src, GST_TYPE_PUSH_SRC,
                         GST_DEBUG_CATEGORY_INIT (gst_wf_src_debug, "wfsrc", 0,
                             "wireframe file source");
                         G_IMPLEMENT_INTERFACE (GST_TYPE_URI_HANDLER,
                             gst_wf_src_uri_handler_init));
GST_ELEMENT_REGISTER_DEFINE (wfsrc, "wfsrc", GST_RANK_NONE, GST_TYPE_WF_SRC);

static void gst_wf_src_finalize (GObject *object);
static void gst_wf_src_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_src_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_wf_src_start (GstBaseSrc *bsrc);
static gboolean gst_wf_src_stop (GstBaseSrc *bsrc);
static gboolean gst_wf_src_negotiate (GstBaseSrc *bsrc);
static gboolean gst_wf_src_query (GstBaseSrc *bsrc, GstQuery *query);
static gboolean gst_wf_src_is_seekable (GstBaseSrc *bsrc);
static gboolean gst_wf_src_do_seek (GstBaseSrc *bsrc, GstSegment *segment);
static GstFlowReturn gst_wf_src_create (GstPushSrc *psrc, GstBuffer **buf);

static void
gst_wf_src_class_init (GstWfSrcClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSrcClass *basesrc_class = GST_BASE_SRC_CLASS (klass);
  GstPushSrcClass *pushsrc_class = GST_PUSH_SRC_CLASS (klass);

  gobject_class->finalize = gst_wf_src_finalize;
  gobject_class->set_property = gst_wf_src_set_property;
  gobject_class->get_property = gst_wf_src_get_property;

  g_object_class_install_property (gobject_class, PROP_MESH_LOCATION,
      g_param_spec_string ("mesh-location", "Mesh location",
          "Reference mesh file (.obj, .off, .ply, .stl, .om, .gltf, .glb, "
          ".fbx, .dae); unset = from the animation (a scene file, or the "
          "first file of a frame pattern)",
          NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ANIMATION_LOCATION,
      g_param_spec_string ("animation-location", "Animation location",
          "Animation: a point cache (.pc2, .mdd), a per-frame mesh file "
          "pattern with one integer conversion (e.g. frames/%04d.obj), or a "
          "glTF/FBX/Collada file, optionally with #name or #index of its "
          "animation; unset = the reference mesh as one frame",
          NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LOOP,
      g_param_spec_boolean ("loop", "Loop", "Repeat the animation forever",
          DEFAULT_LOOP,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_FRAMERATE,
      gst_param_spec_fraction ("framerate", "Frame rate",
          "Rate of the file's frames (0/1 = the file's rate if it has one, "
          "else 30/1); a different rate asked for downstream resamples",
          0, 1, G_MAXINT, 1, DEFAULT_FPS_N, DEFAULT_FPS_D,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));

  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Wireframe file source",
      "Source/File/Wireframe",
      "Reads an animated wireframe mesh from a mesh file and a point cache "
      "or a per-frame mesh file sequence",
      "gst-wireframe developers");

  basesrc_class->start = GST_DEBUG_FUNCPTR (gst_wf_src_start);
  basesrc_class->stop = GST_DEBUG_FUNCPTR (gst_wf_src_stop);
  basesrc_class->negotiate = GST_DEBUG_FUNCPTR (gst_wf_src_negotiate);
  basesrc_class->query = GST_DEBUG_FUNCPTR (gst_wf_src_query);
  basesrc_class->is_seekable = GST_DEBUG_FUNCPTR (gst_wf_src_is_seekable);
  basesrc_class->do_seek = GST_DEBUG_FUNCPTR (gst_wf_src_do_seek);
  pushsrc_class->create = GST_DEBUG_FUNCPTR (gst_wf_src_create);
}

static void
gst_wf_src_init (GstWfSrc *src)
{
  src->loop = DEFAULT_LOOP;
  src->prop_fps_n = DEFAULT_FPS_N;
  src->prop_fps_d = DEFAULT_FPS_D;
  src->fps_n = FALLBACK_FPS;
  src->fps_d = 1;
  gst_base_src_set_format (GST_BASE_SRC (src), GST_FORMAT_TIME);
}

static void
gst_wf_src_finalize (GObject *object)
{
  GstWfSrc *src = GST_WF_SRC (object);

  g_free (src->mesh_location);
  g_free (src->anim_location);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_wf_src_set_property (GObject *object, guint prop_id, const GValue *value,
    GParamSpec *pspec)
{
  GstWfSrc *src = GST_WF_SRC (object);

  GST_OBJECT_LOCK (src);
  switch (prop_id) {
    case PROP_MESH_LOCATION:
      g_free (src->mesh_location);
      src->mesh_location = g_value_dup_string (value);
      break;
    case PROP_ANIMATION_LOCATION:
      g_free (src->anim_location);
      src->anim_location = g_value_dup_string (value);
      break;
    case PROP_LOOP:
      src->loop = g_value_get_boolean (value);
      break;
    case PROP_FRAMERATE:
      src->prop_fps_n = gst_value_get_fraction_numerator (value);
      src->prop_fps_d = gst_value_get_fraction_denominator (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (src);
}

static void
gst_wf_src_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfSrc *src = GST_WF_SRC (object);

  GST_OBJECT_LOCK (src);
  switch (prop_id) {
    case PROP_MESH_LOCATION:
      g_value_set_string (value, src->mesh_location);
      break;
    case PROP_ANIMATION_LOCATION:
      g_value_set_string (value, src->anim_location);
      break;
    case PROP_LOOP:
      g_value_set_boolean (value, src->loop);
      break;
    case PROP_FRAMERATE:
      gst_value_set_fraction (value, src->prop_fps_n, src->prop_fps_d);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (src);
}

/* Posts the error of a file that could not be read: missing, unreadable or
 * malformed, with the reader's sentence naming the file. */
static void
gst_wf_src_file_error (GstWfSrc *src, const gchar *what, const gchar *path,
    int st)
{
  const gchar *why = wf_meshio_last_error ();

  if (!why || !*why)
    why = wf_meshio_strerror (st);
  if (st == WF_MESHIO_ERR_IO && !g_file_test (path, G_FILE_TEST_EXISTS))
    GST_ELEMENT_ERROR (src, RESOURCE, NOT_FOUND,
        ("The %s file \"%s\" does not exist.", what, path), ("%s", why));
  else if (st == WF_MESHIO_ERR_IO)
    GST_ELEMENT_ERROR (src, RESOURCE, OPEN_READ,
        ("Could not read the %s file \"%s\": %s", what, path, why), (NULL));
  else
    GST_ELEMENT_ERROR (src, STREAM, FORMAT,
        ("The %s file \"%s\" is not usable: %s", what, path, why),
        ("%s", wf_meshio_strerror (st)));
}

static gboolean
gst_wf_src_start (GstBaseSrc *bsrc)
{
  GstWfSrc *src = GST_WF_SRC (bsrc);
  gchar *mesh, *anim;
  gint n, d;
  int st;

  GST_OBJECT_LOCK (src);
  mesh = g_strdup (src->mesh_location);
  anim = g_strdup (src->anim_location);
  n = src->prop_fps_n;
  d = src->prop_fps_d;
  GST_OBJECT_UNLOCK (src);

  if ((!mesh || !*mesh) && anim && *anim) {
    char *path = NULL;

    st = wf_anim_mesh_path (anim, &path);
    if (st != WF_OK)
      goto no_mesh_in_anim;
    g_free (mesh);
    mesh = g_strdup (path);
    free (path);
  }
  if (!mesh || !*mesh)
    goto no_mesh;
  st = wf_mesh_read (mesh, &src->scene);
  if (st != WF_OK)
    goto mesh_failed;
  if (anim && *anim) {
    st = wf_anim_open (anim, src->scene, &src->anim);
    if (st != WF_OK)
      goto anim_failed;
    src->num_frames = wf_anim_num_frames (src->anim);
    if (src->num_frames == 0)
      goto anim_empty;
    if (n <= 0 && wf_anim_fps (src->anim) > 0)
      gst_util_double_to_fraction (wf_anim_fps (src->anim), &n, &d);
  } else {
    src->num_frames = 1;
  }
  if (n <= 0 || d <= 0) {
    n = FALLBACK_FPS;
    d = 1;
  }
  src->file_n = src->fps_n = n;
  src->file_d = src->fps_d = d;
  src->out_frames = src->num_frames;
  src->frame = 0;
  src->frame_bytes = (gsize) src->scene->num_vertices * 3 * sizeof (float);
  src->scratch = g_try_malloc (src->frame_bytes);
  if (!src->scratch)
    goto no_memory;
  GST_INFO_OBJECT (src, "%s: %u nodes, %u vertices, %u frames at %d/%d", mesh,
      src->scene->num_nodes, src->scene->num_vertices, src->num_frames, n, d);
  g_free (mesh);
  g_free (anim);
  return TRUE;

no_mesh:
  GST_ELEMENT_ERROR (src, RESOURCE, NOT_FOUND,
      ("No mesh file name given (mesh-location)."), (NULL));
  goto fail;
no_mesh_in_anim:
  GST_ELEMENT_ERROR (src, RESOURCE, NOT_FOUND,
      ("No mesh file name given (mesh-location), and the animation gives "
       "none: %s",
          wf_meshio_last_error ()),
      (NULL));
  goto fail;
no_memory:
  GST_ELEMENT_ERROR (src, RESOURCE, FAILED, (NULL),
      ("could not allocate a frame of %" G_GSIZE_FORMAT " bytes",
          src->frame_bytes));
  goto fail;
mesh_failed:
  gst_wf_src_file_error (src, "mesh", mesh, st);
  goto fail;
anim_failed:
  gst_wf_src_file_error (src, "animation", anim, st);
  goto fail;
anim_empty:
  GST_ELEMENT_ERROR (src, RESOURCE, SETTINGS,
      ("The animation \"%s\" has no frames.", anim), (NULL));
  goto fail;
fail:
  g_free (mesh);
  g_free (anim);
  gst_wf_src_stop (bsrc);
  return FALSE;
}

static gboolean
gst_wf_src_stop (GstBaseSrc *bsrc)
{
  GstWfSrc *src = GST_WF_SRC (bsrc);

  wf_anim_close (src->anim);
  src->anim = NULL;
  wf_scene_free (src->scene);
  src->scene = NULL;
  g_free (src->scratch);
  src->scratch = NULL;
  return TRUE;
}

static gboolean
gst_wf_src_negotiate (GstBaseSrc *bsrc)
{
  GstWfSrc *src = GST_WF_SRC (bsrc);
  GstCaps *caps;
  gboolean ret;

  GstCaps *peer;
  GstStructure *s;
  gint n = 0, d = 0;

  if (!src->scene)
    return FALSE;
  /* our caps with any frame rate; downstream picks, nearest the file's */
  caps = wf_gst_caps_new_raw (src->scene, src->file_n, src->file_d);
  if (!caps)
    return FALSE;
  caps = gst_caps_make_writable (caps);
  gst_caps_set_simple (caps, "framerate", GST_TYPE_FRACTION_RANGE, 1, G_MAXINT,
      G_MAXINT, 1, NULL);
  peer = gst_pad_peer_query_caps (GST_BASE_SRC_PAD (bsrc), caps);
  if (peer && !gst_caps_is_any (peer)) {
    gst_caps_unref (caps);
    caps = peer;
  } else if (peer) {
    gst_caps_unref (peer);
  }
  if (gst_caps_is_empty (caps)) {
    gst_caps_unref (caps);
    GST_ELEMENT_ERROR (src, CORE, NEGOTIATION,
        ("Downstream accepts none of this mesh's frames (another model, or "
         "no frame rate)."),
        (NULL));
    return FALSE;
  }
  caps = gst_caps_truncate (caps);
  caps = gst_caps_make_writable (caps);
  s = gst_caps_get_structure (caps, 0);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", src->file_n,
      src->file_d);
  caps = gst_caps_fixate (caps);
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_get_fraction (s, "framerate", &n, &d) || n <= 0
      || d <= 0) {
    gst_caps_unref (caps);
    return FALSE;
  }
  src->fps_n = n;
  src->fps_d = d;
  /* output frames covering the animation's duration num_frames / file rate */
  src->out_frames = gst_util_uint64_scale_ceil (src->num_frames,
      (guint64) n * src->file_d, (guint64) d * src->file_n);
  if (src->out_frames == 0)
    src->out_frames = 1;
  GST_INFO_OBJECT (src,
      "output %d/%d (file %d/%d): %" G_GUINT64_FORMAT " frames", n, d,
      src->file_n, src->file_d, src->out_frames);
  ret = gst_base_src_set_caps (bsrc, caps);
  gst_caps_unref (caps);
  return ret;
}

static gboolean
gst_wf_src_query (GstBaseSrc *bsrc, GstQuery *query)
{
  GstWfSrc *src = GST_WF_SRC (bsrc);

  if (GST_QUERY_TYPE (query) == GST_QUERY_DURATION && src->scene) {
    GstFormat format;
    gboolean loop;

    gst_query_parse_duration (query, &format, NULL);
    GST_OBJECT_LOCK (src);
    loop = src->loop;
    GST_OBJECT_UNLOCK (src);
    if (format != GST_FORMAT_TIME)
      return FALSE;
    gst_query_set_duration (query, GST_FORMAT_TIME,
        loop ? GST_CLOCK_TIME_NONE
             : wf_gst_frame_time (src->fps_n, src->fps_d, src->out_frames));
    return TRUE;
  }
  return GST_BASE_SRC_CLASS (parent_class)->query (bsrc, query);
}

static gboolean
gst_wf_src_is_seekable (GstBaseSrc *bsrc)
{
  return TRUE;
}

static gboolean
gst_wf_src_do_seek (GstBaseSrc *bsrc, GstSegment *segment)
{
  GstWfSrc *src = GST_WF_SRC (bsrc);

  gboolean loop;

  GST_OBJECT_LOCK (src);
  loop = src->loop;
  GST_OBJECT_UNLOCK (src);
  return wf_gst_src_seek_segment (segment, src->fps_n, src->fps_d,
      loop ? WF_GST_NO_FRAME : src->out_frames, &src->frame);
}

/* File frame k (mod the animation when looping) into out. */
static int
gst_wf_src_read (GstWfSrc *src, guint64 k, gboolean loop, float *out)
{
  if (k >= src->num_frames)
    k = loop ? k % src->num_frames : src->num_frames - 1;
  if (!src->anim) {
    wf_scene_reference_frame (src->scene, out);
    return WF_OK;
  }
  return wf_anim_read (src->anim, (guint32) k, out);
}

/* Output frame j: the file at time j / output rate, interpolated between
 * the file frames around it. */
static int
gst_wf_src_frame (GstWfSrc *src, guint64 j, gboolean loop, float *out,
    guint64 *shown)
{
  guint64 num = (guint64) src->fps_d * src->file_n;
  guint64 den = (guint64) src->fps_n * src->file_d;
  guint64 k = gst_util_uint64_scale (j, num, den);
  double f = (double) j * (double) num / (double) den - (double) k;
  gsize i, n = 3 * (gsize) src->scene->num_vertices;
  int st;

  *shown = loop ? k % src->num_frames : MIN (k, src->num_frames - 1);
  st = gst_wf_src_read (src, k, loop, out);
  if (st != WF_OK || f < 1e-9 || (!loop && k + 1 >= src->num_frames))
    return st;
  if (f > 1.0)
    f = 1.0;
  st = gst_wf_src_read (src, k + 1, loop, src->scratch);
  for (i = 0; st == WF_OK && i < n; i++)
    out[i] = (float) ((1.0 - f) * out[i] + f * src->scratch[i]);
  return st;
}

static GstFlowReturn
gst_wf_src_create (GstPushSrc *psrc, GstBuffer **out)
{
  GstWfSrc *src = GST_WF_SRC (psrc);
  GstBuffer *buf;
  GstMapInfo map;
  gboolean loop;
  guint64 shown = 0;
  guint32 k;
  int st = WF_OK;

  if (!src->scene)
    return GST_FLOW_FLUSHING;
  GST_OBJECT_LOCK (src);
  loop = src->loop;
  GST_OBJECT_UNLOCK (src);
  if (src->frame == WF_GST_NO_FRAME || (src->frame >= src->out_frames && !loop))
    return GST_FLOW_EOS;

  buf = wf_gst_frame_buffer_new (src->frame_bytes, &map);
  if (!buf)
    goto no_buffer;
  st = gst_wf_src_frame (src, src->frame, loop, (float *) map.data, &shown);
  k = (guint32) shown;
  gst_buffer_unmap (buf, &map);
  if (st != WF_OK)
    goto read_failed;

  wf_gst_src_stamp (buf, src->frame, src->fps_n, src->fps_d);
  wf_gst_src_advance (&GST_BASE_SRC (psrc)->segment, &src->frame);
  *out = buf;
  return GST_FLOW_OK;

no_buffer:
  GST_ELEMENT_ERROR (src, RESOURCE, FAILED, (NULL),
      ("could not allocate a frame of %" G_GSIZE_FORMAT " bytes",
          src->frame_bytes));
  return GST_FLOW_ERROR;
read_failed:
  gst_buffer_unref (buf);
  GST_ELEMENT_ERROR (src, RESOURCE, READ,
      ("Could not read frame %u of the animation: %s", k,
          wf_meshio_last_error ()),
      ("%s", wf_meshio_strerror (st)));
  return GST_FLOW_ERROR;
}

/* ------------------------------------------------------------ URI handler */

static GstURIType
gst_wf_src_uri_get_type (GType type)
{
  return GST_URI_SRC;
}

static const gchar *const *
gst_wf_src_uri_get_protocols (GType type)
{
  static const gchar *protocols[] = { "file", NULL };

  return protocols;
}

static gchar *
gst_wf_src_uri_get_uri (GstURIHandler *handler)
{
  GstWfSrc *src = GST_WF_SRC (handler);
  gchar *uri = NULL;

  GST_OBJECT_LOCK (src);
  if (src->anim_location)
    uri = gst_filename_to_uri (src->anim_location, NULL);
  GST_OBJECT_UNLOCK (src);
  return uri;
}

static gboolean
gst_wf_src_uri_set_uri (GstURIHandler *handler, const gchar *uri,
    GError **error)
{
  GstWfSrc *src = GST_WF_SRC (handler);
  gchar *path;

  if (GST_STATE (src) >= GST_STATE_PAUSED) {
    g_set_error (error, GST_URI_ERROR, GST_URI_ERROR_BAD_STATE,
        "Changing the URI of wfsrc while it runs is not supported");
    return FALSE;
  }
  path = g_filename_from_uri (uri, NULL, error);
  if (!path)
    return FALSE;
  g_object_set (src, "animation-location", path, NULL);
  g_free (path);
  return TRUE;
}

static void
gst_wf_src_uri_handler_init (gpointer g_iface, gpointer iface_data)
{
  GstURIHandlerInterface *iface = (GstURIHandlerInterface *) g_iface;

  iface->get_type = gst_wf_src_uri_get_type;
  iface->get_protocols = gst_wf_src_uri_get_protocols;
  iface->get_uri = gst_wf_src_uri_get_uri;
  iface->set_uri = gst_wf_src_uri_set_uri;
}
