/* Caps <-> scene model helpers shared by the wireframe elements. */
#include "wfcaps.h"
#include <string.h>

GstBuffer *
wf_gst_model_buffer_new (const WfScene *scene)
{
  size_t size = wf_scene_serialized_size (scene);
  size_t written = 0;
  GstBuffer *buf;
  GstMapInfo map;

  if (size == 0)
    return NULL;
  buf = gst_buffer_new_allocate (NULL, size, NULL);
  if (!buf || !gst_buffer_map (buf, &map, GST_MAP_WRITE)) {
    if (buf)
      gst_buffer_unref (buf);
    return NULL;
  }
  if (wf_scene_serialize (scene, map.data, map.size, &written) != WF_OK
      || written != size) {
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    return NULL;
  }
  gst_buffer_unmap (buf, &map);
  GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_HEADER);
  return buf;
}

static GstCaps *
caps_new (const gchar *name, const WfScene *scene, gint fps_n, gint fps_d)
{
  GstBuffer *model = wf_gst_model_buffer_new (scene);
  GstCaps *caps;

  if (!model)
    return NULL;
  caps = gst_caps_new_simple (name, "framerate", GST_TYPE_FRACTION, fps_n,
      fps_d, "vertices", G_TYPE_INT, (gint) scene->num_vertices, "nodes",
      G_TYPE_INT, (gint) scene->num_nodes, "model-crc", G_TYPE_UINT,
      (guint) wf_scene_checksum (scene), "codec_data", GST_TYPE_BUFFER, model,
      NULL);
  gst_buffer_unref (model);
  return caps;
}

GstCaps *
wf_gst_caps_new_raw (const WfScene *scene, gint fps_n, gint fps_d)
{
  return caps_new (WF_CAPS_RAW_NAME, scene, fps_n, fps_d);
}

GstCaps *
wf_gst_caps_new_coded_stream (const WfScene *scene, gint fps_n, gint fps_d,
    WfProfile profile)
{
  GstCaps *caps = caps_new (WF_CAPS_CODED_NAME, scene, fps_n, fps_d);

  if (caps)
    gst_caps_set_simple (caps, "profile", G_TYPE_STRING,
        wf_gst_profile_name (profile), NULL);
  return caps;
}

GstCaps *
wf_gst_caps_new_coded (const WfScene *scene, gint fps_n, gint fps_d,
    WfProfile profile, guint levels, WfRangeMode range)
{
  GstCaps *caps = wf_gst_caps_new_coded_stream (scene, fps_n, fps_d, profile);

  if (caps)
    gst_caps_set_simple (caps, "levels", G_TYPE_INT, (gint) levels, "range",
        G_TYPE_STRING, wf_gst_range_name (range), NULL);
  return caps;
}

/* A derived field may be absent; when present it must be an int (uint for
 * model-crc) equal to what the model gives. */
static gboolean
check_derived (const GstStructure *s, const gchar *field, guint expected,
    const gchar *what, gchar **error)
{
  const GValue *v = gst_structure_get_value (s, field);
  guint got;

  if (!v)
    return TRUE;
  if (G_VALUE_HOLDS_INT (v) && g_value_get_int (v) >= 0)
    got = (guint) g_value_get_int (v);
  else if (G_VALUE_HOLDS_UINT (v))
    got = g_value_get_uint (v);
  else {
    *error = g_strdup_printf ("the caps field '%s' must be a non-negative "
                              "integer (it can be left out: the model gives "
                              "it)",
        field);
    return FALSE;
  }
  if (got != expected) {
    *error = g_strdup_printf ("the caps field '%s' is %u but the model has "
                              "%s %u (leave the field out or fix it)",
        field, got, what, expected);
    return FALSE;
  }
  return TRUE;
}

WfScene *
wf_gst_caps_parse (const GstCaps *caps, const gchar *expected_name, gint *fps_n,
    gint *fps_d, gchar **error)
{
  return wf_gst_caps_parse_limited (caps, expected_name, NULL, fps_n, fps_d,
      NULL, error);
}

WfScene *
wf_gst_caps_parse_limited (const GstCaps *caps, const gchar *expected_name,
    const WfLimits *limits, gint *fps_n, gint *fps_d, gint *status,
    gchar **error)
{
  const GstStructure *s;
  const GValue *v;
  GstBuffer *model;
  GstMapInfo map;
  WfScene *scene = NULL;
  gint n = 0, d = 0, vertices = 0;
  int st, dummy;

  if (!status)
    status = &dummy;
  *status = WF_ERR_CORRUPT;
  *error = NULL;
  if (!caps || gst_caps_get_size (caps) != 1 || !gst_caps_is_fixed (caps)) {
    *error = g_strdup ("caps are not fixed");
    return NULL;
  }
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_has_name (s, expected_name)) {
    *error = g_strdup_printf ("expected %s, got %s", expected_name,
        gst_structure_get_name (s));
    return NULL;
  }
  if (!gst_structure_get_fraction (s, "framerate", &n, &d) || n <= 0
      || d <= 0) {
    *error = g_strdup ("the caps field 'framerate' is missing or not a "
                       "positive fraction");
    return NULL;
  }
  if (wf_limits_check_rate (limits, (guint32) n, (guint32) d) == WF_ERR_LIMIT) {
    *status = WF_ERR_LIMIT;
    *error = g_strdup_printf ("the frame rate %d/%d is above the limit of %u "
                              "frames per second",
        n, d, limits->max_fps);
    return NULL;
  }
  /* what the caps say first (checked against the model below) */
  if (gst_structure_get_int (s, "vertices", &vertices) && vertices > 0
      && wf_limits_check_load (limits, (guint32) vertices, (guint32) n,
             (guint32) d)
          == WF_ERR_LIMIT)
    goto too_fast;
  v = gst_structure_get_value (s, "codec_data");
  if (!v || !GST_VALUE_HOLDS_BUFFER (v)
      || !(model = gst_value_get_buffer (v))) {
    *error = g_strdup ("the caps field 'codec_data' (the model, a buffer) "
                       "is missing");
    return NULL;
  }
  if (!gst_buffer_map (model, &map, GST_MAP_READ)) {
    *error = g_strdup ("cannot map the model buffer");
    return NULL;
  }
  st = wf_scene_parse_limited (map.data, map.size, limits, &scene);
  gst_buffer_unmap (model, &map);
  if (st == WF_ERR_LIMIT) {
    *status = st;
    *error = g_strdup_printf ("the model (%" G_GSIZE_FORMAT " bytes) is "
                              "larger than the limits of %u vertices, %u face "
                              "indices and %u bytes",
        gst_buffer_get_size (model), limits->max_vertices,
        limits->max_face_indices, limits->max_model_bytes);
    return NULL;
  }
  if (st != WF_OK) {
    *error = g_strdup_printf ("the model in the caps field 'codec_data' is "
                              "invalid: %s",
        wf_strerror (st));
    return NULL;
  }
  if (scene->num_vertices == 0) {
    *error = g_strdup ("the model in the caps field 'codec_data' has no "
                       "vertices");
    wf_scene_free (scene);
    return NULL;
  }
  if (!check_derived (s, "vertices", scene->num_vertices, "vertices", error)
      || !check_derived (s, "nodes", scene->num_nodes, "nodes", error)
      || !check_derived (s, "model-crc", wf_scene_checksum (scene), "the CRC",
          error)) {
    wf_scene_free (scene);
    return NULL;
  }
  if (wf_limits_check_load (limits, scene->num_vertices, (guint32) n,
          (guint32) d)
      == WF_ERR_LIMIT) {
    vertices = (gint) scene->num_vertices;
    wf_scene_free (scene);
    goto too_fast;
  }
  if (fps_n)
    *fps_n = n;
  if (fps_d)
    *fps_d = d;
  *status = WF_OK;
  return scene;

too_fast:
  *status = WF_ERR_LIMIT;
  *error = g_strdup_printf ("%d vertices at %d/%d frames per second are more "
                            "than the limit of %u vertices per second",
      vertices, n, d, limits->max_vertex_rate);
  return NULL;
}

/* The one table of each enum: the GEnum types of the element properties
 * are registered from it and the caps names are its nicks. */
static const GEnumValue profile_values[] = {
  { WF_PROFILE_PAPER, "The paper's DPCM + adaptive arithmetic coding scheme",
      "paper" },
  { WF_PROFILE_PREDICTIVE,
      "The paper's DPCM and quantiser, symbols coded "
      "with the mesh neighbours (smaller at the same quality)",
      "predictive" },
  { WF_PROFILE_LOWDELAY,
      "Quality-driven: one step from max-error, space-time prediction",
      "lowdelay" },
  { WF_PROFILE_SEGMENT,
      "Segment mode: a basis per segment of frames (delay of one segment), "
      "the low-delay coder to max-error for the rest",
      "segment" },
  { 0, NULL, NULL }
};

/* Every range mode has a caps name; the property (wfenc range) offers them
 * from range_values + 1 on: the two-pass sequence mode needs the whole
 * sequence before the first frame. */
static const GEnumValue range_values[] = {
  { WF_RANGE_SEQUENCE, "Two-pass ranges measured over the whole sequence",
      "sequence" },
  { WF_RANGE_FIXED, "Fixed quantiser range set up front", "fixed" },
  { WF_RANGE_ADAPTIVE, "Range widened (with an I-frame) when samples clip",
      "adaptive" },
  { 0, NULL, NULL }
};

static const gchar *
enum_nick (const GEnumValue *values, gint value)
{
  for (; values->value_nick; values++)
    if (values->value == value)
      return values->value_nick;
  return "unknown";
}

static gboolean
enum_from_nick (const GEnumValue *values, const gchar *nick, gint *value)
{
  for (; nick && values->value_nick; values++) {
    if (strcmp (values->value_nick, nick) == 0) {
      *value = values->value;
      return TRUE;
    }
  }
  return FALSE;
}

static GType
enum_register (gsize *type, const gchar *name, const GEnumValue *values)
{
  if (g_once_init_enter (type)) {
    GType t = g_enum_register_static (name, values);
    g_once_init_leave (type, t);
  }
  return (GType) *type;
}

const gchar *
wf_gst_profile_name (WfProfile profile)
{
  return enum_nick (profile_values, (gint) profile);
}

gboolean
wf_gst_profile_from_name (const gchar *name, WfProfile *profile)
{
  gint v;

  if (!enum_from_nick (profile_values, name, &v))
    return FALSE;
  *profile = (WfProfile) v;
  return TRUE;
}

const gchar *
wf_gst_range_name (WfRangeMode range)
{
  return enum_nick (range_values, (gint) range);
}

gboolean
wf_gst_range_from_name (const gchar *name, WfRangeMode *range)
{
  gint v;

  if (!enum_from_nick (range_values, name, &v))
    return FALSE;
  *range = (WfRangeMode) v;
  return TRUE;
}

GType
wf_gst_profile_get_type (void)
{
  static gsize type = 0;

  return enum_register (&type, "WfProfile", profile_values);
}

GType
wf_gst_range_mode_get_type (void)
{
  static gsize type = 0;

  return enum_register (&type, "WfRangeMode", range_values + 1);
}

GType
wf_gst_concealment_get_type (void)
{
  static gsize type = 0;
  static const GEnumValue values[] = { { WF_CONCEAL_REPEAT,
                                           "Repeat the last frame", "repeat" },
    { WF_CONCEAL_EXTRAPOLATE, "Continue the last frame-to-frame motion",
        "extrapolate" },
    { 0, NULL, NULL } };

  return enum_register (&type, "WfConcealment", values);
}

GType
wf_gst_pattern_get_type (void)
{
  static gsize type = 0;
  static const GEnumValue values[] = {
    { WF_PATTERN_TALKING_HEAD, "Talking head (8 nodes, ~800 vertices)",
        "talking-head" },
    { WF_PATTERN_CLOTH, "Waving cloth grid", "cloth" },
    { WF_PATTERN_SPHERE, "Pulsing sphere", "sphere" }, { 0, NULL, NULL }
  };

  return enum_register (&type, "WfPattern", values);
}
