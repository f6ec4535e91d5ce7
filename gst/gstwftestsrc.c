/**
 * SECTION:element-wftestsrc
 * @title: wftestsrc
 *
 * Produces a synthetic animated wireframe: the paper's talking head (8
 * nodes, about 800 vertices, 764 frames when mirrored as in the paper, then
 * repeating), a waving cloth or a pulsing sphere whose vertex count is set
 * by #GstWfTestSrc:size. The motion is a pure function of the pattern, size,
 * seed, frame rate and frame number, so two runs give the same frames.
 *
 * Live (#GstWfTestSrc:is-live), frame k is at running time k / fps exactly,
 * also when started late or after a pause, so the talking head's mouth
 * openings fall on multiples of 0.3 s of running time. A tick source on the
 * same grid is a non-live `audiotestsrc wave=ticks tick-interval=300000000
 * samplesperbuffer=480 timestamp-offset=10000000` paced by the clock (a live
 * audiotestsrc starts its ticks wherever its first buffer falls; see
 * docs/talking-head.md).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=764 ! wfenc ! wfdec ! fakesink
 * gst-launch-1.0 wftestsrc pattern=cloth size=100000 is-live=true ! \
 *     application/x-wireframe,framerate=25/1 ! wfenc ! fakesink
 * ]|
 */
#include "gstwftestsrc.h"
#include "wfcaps.h"
#include "wfutil.h"

GST_DEBUG_CATEGORY_STATIC (gst_wf_test_src_debug);
#define GST_CAT_DEFAULT gst_wf_test_src_debug

#define DEFAULT_PATTERN WF_PATTERN_TALKING_HEAD
#define DEFAULT_SIZE 0
#define DEFAULT_SEED 0
#define DEFAULT_IS_LIVE FALSE

enum
{
  PROP_0,
  PROP_PATTERN,
  PROP_SIZE,
  PROP_SEED,
  PROP_IS_LIVE
};

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

#define gst_wf_test_src_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfTestSrc, gst_wf_test_src, GST_TYPE_PUSH_SRC,
    GST_DEBUG_CATEGORY_INIT (gst_wf_test_src_debug, "wftestsrc", 0,
        "wireframe test source"));
GST_ELEMENT_REGISTER_DEFINE (wftestsrc, "wftestsrc", GST_RANK_NONE,
    GST_TYPE_WF_TEST_SRC);

static void gst_wf_test_src_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_test_src_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_wf_test_src_negotiate (GstBaseSrc *bsrc);
static gboolean gst_wf_test_src_start (GstBaseSrc *bsrc);
static gboolean gst_wf_test_src_stop (GstBaseSrc *bsrc);
static gboolean gst_wf_test_src_query (GstBaseSrc *bsrc, GstQuery *query);
static gboolean gst_wf_test_src_is_seekable (GstBaseSrc *bsrc);
static gboolean gst_wf_test_src_do_seek (GstBaseSrc *bsrc, GstSegment *segment);
static gboolean gst_wf_test_src_unlock (GstBaseSrc *bsrc);
static gboolean gst_wf_test_src_unlock_stop (GstBaseSrc *bsrc);
static GstFlowReturn gst_wf_test_src_create (GstPushSrc *psrc, GstBuffer **buf);

static void
gst_wf_test_src_class_init (GstWfTestSrcClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSrcClass *basesrc_class = GST_BASE_SRC_CLASS (klass);
  GstPushSrcClass *pushsrc_class = GST_PUSH_SRC_CLASS (klass);

  gobject_class->set_property = gst_wf_test_src_set_property;
  gobject_class->get_property = gst_wf_test_src_get_property;

  g_object_class_install_property (gobject_class, PROP_PATTERN,
      g_param_spec_enum ("pattern", "Pattern", "Which animation to generate",
          WF_GST_TYPE_PATTERN, DEFAULT_PATTERN,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_SIZE,
      g_param_spec_uint ("size", "Size",
          "Approximate vertex count of the cloth and sphere patterns "
          "(0 = a few thousand; ignored by the talking head)",
          0, WF_MAX_VERTICES, DEFAULT_SIZE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_SEED,
      g_param_spec_uint ("seed", "Seed",
          "Seed of the motion; the same seed gives the same frames", 0,
          G_MAXUINT, DEFAULT_SEED, G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_IS_LIVE,
      g_param_spec_boolean ("is-live", "Is live",
          "Act as a live source: produce frames at the frame rate against "
          "the clock, frame k at running time k / fps (started late, it "
          "starts at the frame of the running time)",
          DEFAULT_IS_LIVE, G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Wireframe test source",
      "Source/Wireframe",
      "Generates animated wireframe meshes: a talking head, a waving cloth "
      "or a pulsing sphere of any size",
      "gst-wireframe developers");

  basesrc_class->negotiate = GST_DEBUG_FUNCPTR (gst_wf_test_src_negotiate);
  basesrc_class->start = GST_DEBUG_FUNCPTR (gst_wf_test_src_start);
  basesrc_class->stop = GST_DEBUG_FUNCPTR (gst_wf_test_src_stop);
  basesrc_class->query = GST_DEBUG_FUNCPTR (gst_wf_test_src_query);
  basesrc_class->is_seekable = GST_DEBUG_FUNCPTR (gst_wf_test_src_is_seekable);
  basesrc_class->do_seek = GST_DEBUG_FUNCPTR (gst_wf_test_src_do_seek);
  basesrc_class->unlock = GST_DEBUG_FUNCPTR (gst_wf_test_src_unlock);
  basesrc_class->unlock_stop = GST_DEBUG_FUNCPTR (gst_wf_test_src_unlock_stop);
  pushsrc_class->create = GST_DEBUG_FUNCPTR (gst_wf_test_src_create);

  gst_type_mark_as_plugin_api (WF_GST_TYPE_PATTERN, 0);
}

static void
gst_wf_test_src_init (GstWfTestSrc *src)
{
  src->pattern = DEFAULT_PATTERN;
  src->size = DEFAULT_SIZE;
  src->seed = DEFAULT_SEED;
  src->fps_n = 30;
  src->fps_d = 1;
  gst_base_src_set_format (GST_BASE_SRC (src), GST_FORMAT_TIME);
  gst_base_src_set_live (GST_BASE_SRC (src), DEFAULT_IS_LIVE);
}

static void
gst_wf_test_src_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (object);

  switch (prop_id) {
    case PROP_PATTERN:
      GST_OBJECT_LOCK (src);
      src->pattern = g_value_get_enum (value);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_SIZE:
      GST_OBJECT_LOCK (src);
      src->size = g_value_get_uint (value);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_SEED:
      GST_OBJECT_LOCK (src);
      src->seed = g_value_get_uint (value);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_IS_LIVE:
      gst_base_src_set_live (GST_BASE_SRC (src), g_value_get_boolean (value));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

static void
gst_wf_test_src_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (object);

  switch (prop_id) {
    case PROP_PATTERN:
      GST_OBJECT_LOCK (src);
      g_value_set_enum (value, src->pattern);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_SIZE:
      GST_OBJECT_LOCK (src);
      g_value_set_uint (value, src->size);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_SEED:
      GST_OBJECT_LOCK (src);
      g_value_set_uint (value, src->seed);
      GST_OBJECT_UNLOCK (src);
      break;
    case PROP_IS_LIVE:
      g_value_set_boolean (value, gst_base_src_is_live (GST_BASE_SRC (src)));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
}

/* The frame rate comes from downstream (nearest to 30/1); the model in the
 * caps from the pattern, so the caps are built here rather than fixated. */
static gboolean
gst_wf_test_src_negotiate (GstBaseSrc *bsrc)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);
  GstCaps *tmpl, *peer, *caps;
  GstStructure *s;
  WfPattern pattern;
  guint size, seed;
  gint n, d;
  int st = WF_OK;
  gboolean ret;

  tmpl = gst_pad_get_pad_template_caps (GST_BASE_SRC_PAD (bsrc));
  peer = gst_pad_peer_query_caps (GST_BASE_SRC_PAD (bsrc), tmpl);
  if (!peer || gst_caps_is_any (peer)) {
    if (peer)
      gst_caps_unref (peer);
    peer = gst_caps_ref (tmpl);
  }
  gst_caps_unref (tmpl);
  if (gst_caps_is_empty (peer)) {
    gst_caps_unref (peer);
    goto no_caps;
  }
  peer = gst_caps_truncate (peer);
  peer = gst_caps_make_writable (peer);
  s = gst_caps_get_structure (peer, 0);
  if (!gst_structure_has_field (s, "framerate"))
    gst_structure_set (s, "framerate", GST_TYPE_FRACTION, 30, 1, NULL);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", 30, 1);
  if (!gst_structure_get_fraction (s, "framerate", &n, &d) || n <= 0
      || d <= 0) {
    gst_caps_unref (peer);
    goto no_caps;
  }
  gst_caps_unref (peer);

  GST_OBJECT_LOCK (src);
  pattern = src->pattern;
  size = src->size;
  seed = src->seed;
  GST_OBJECT_UNLOCK (src);

  wf_synth_free (src->synth);
  src->synth = wf_synth_new (pattern, size, seed, (double) n / d, &st);
  if (!src->synth)
    goto synth_failed;
  src->fps_n = n;
  src->fps_d = d;
  src->frame_bytes = (gsize) wf_synth_scene (src->synth)->num_vertices * 3
      * sizeof (float);

  caps = wf_gst_caps_new_raw (wf_synth_scene (src->synth), n, d);
  if (!caps)
    goto synth_failed;
  GST_DEBUG_OBJECT (src, "caps %" GST_PTR_FORMAT, caps);
  ret = gst_base_src_set_caps (bsrc, caps);
  gst_caps_unref (caps);
  return ret;

no_caps:
  GST_ELEMENT_ERROR (src, CORE, NEGOTIATION, (NULL),
      ("downstream accepts no application/x-wireframe with a frame rate"));
  return FALSE;
synth_failed:
  GST_ELEMENT_ERROR (src, LIBRARY, INIT,
      ("Could not create the %s pattern of size %u.",
          g_enum_get_value (g_type_class_peek (WF_GST_TYPE_PATTERN), pattern)
              ->value_nick,
          size),
      ("%s", wf_strerror (st)));
  return FALSE;
}

static gboolean
gst_wf_test_src_start (GstBaseSrc *bsrc)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  src->frame = 0;
  return TRUE;
}

static gboolean
gst_wf_test_src_stop (GstBaseSrc *bsrc)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  wf_synth_free (src->synth);
  src->synth = NULL;
  return TRUE;
}

static gboolean
gst_wf_test_src_query (GstBaseSrc *bsrc, GstQuery *query)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  if (GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    GstClockTime latency;

    if (!src->synth)
      return FALSE;
    /* a live frame exists only once its interval is over; frames are
     * computed, not captured, so any amount can wait downstream (max
     * unlimited: a sink's processing deadline finds room) */
    latency = gst_base_src_is_live (bsrc)
        ? wf_gst_frame_time (src->fps_n, src->fps_d, 1)
        : 0;
    gst_query_set_latency (query, gst_base_src_is_live (bsrc), latency,
        GST_CLOCK_TIME_NONE);
    return TRUE;
  }
  return GST_BASE_SRC_CLASS (parent_class)->query (bsrc, query);
}

static gboolean
gst_wf_test_src_is_seekable (GstBaseSrc *bsrc)
{
  return !gst_base_src_is_live (bsrc);
}

static gboolean
gst_wf_test_src_do_seek (GstBaseSrc *bsrc, GstSegment *segment)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  /* endless: reverse playback needs a stop */
  return wf_gst_src_seek_segment (segment, src->fps_n, src->fps_d,
      WF_GST_NO_FRAME, &src->frame);
}

static gboolean
gst_wf_test_src_unlock (GstBaseSrc *bsrc)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  GST_OBJECT_LOCK (src);
  src->unlocked = TRUE;
  if (src->clock_id)
    gst_clock_id_unschedule (src->clock_id);
  GST_OBJECT_UNLOCK (src);
  return TRUE;
}

static gboolean
gst_wf_test_src_unlock_stop (GstBaseSrc *bsrc)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (bsrc);

  GST_OBJECT_LOCK (src);
  src->unlocked = FALSE;
  GST_OBJECT_UNLOCK (src);
  return TRUE;
}

/* A live source waits for its frames' running time itself: basesrc, when it
 * syncs a live source (get_times), shifts every timestamp by the running
 * time of the first buffer minus its PTS (recomputed after each pause), so
 * frame k would no longer be at k / fps. FLUSHING when basesrc unlocks us. */
static GstFlowReturn
gst_wf_test_src_wait (GstWfTestSrc *src, GstClockTime running_time)
{
  GstClockID id;
  GstClockReturn ret;

  GST_OBJECT_LOCK (src);
  if (src->unlocked) {
    GST_OBJECT_UNLOCK (src);
    return GST_FLOW_FLUSHING;
  }
  if (!GST_ELEMENT_CLOCK (src)) {
    GST_OBJECT_UNLOCK (src);
    return GST_FLOW_OK;
  }
  id = src->clock_id = gst_clock_new_single_shot_id (GST_ELEMENT_CLOCK (src),
      GST_ELEMENT_CAST (src)->base_time + running_time);
  GST_OBJECT_UNLOCK (src);

  ret = gst_clock_id_wait (id, NULL);

  GST_OBJECT_LOCK (src);
  src->clock_id = NULL;
  GST_OBJECT_UNLOCK (src);
  gst_clock_id_unref (id);
  return ret == GST_CLOCK_UNSCHEDULED ? GST_FLOW_FLUSHING : GST_FLOW_OK;
}

static GstFlowReturn
gst_wf_test_src_create (GstPushSrc *psrc, GstBuffer **out)
{
  GstWfTestSrc *src = GST_WF_TEST_SRC (psrc);
  GstBuffer *buf;
  GstMapInfo map;

  if (!src->synth)
    goto not_negotiated;
  if (src->frame == WF_GST_NO_FRAME)
    return GST_FLOW_EOS;
  if (src->frame == 0 && gst_base_src_is_live (GST_BASE_SRC (src))) {
    /* a live source that starts after running time 0 starts at the frame
     * of the running time, so that frame k (and its mouth openings) is
     * always at running time k / fps, as a tick source on the same clock */
    GstClock *clock = gst_element_get_clock (GST_ELEMENT (src));

    if (clock) {
      GstClockTime now = gst_clock_get_time (clock);
      GstClockTime base = gst_element_get_base_time (GST_ELEMENT (src));

      if (now > base)
        src->frame = gst_util_uint64_scale_ceil (now - base,
            (guint64) src->fps_n, (guint64) src->fps_d * GST_SECOND);
      gst_object_unref (clock);
    }
  }

  buf = wf_gst_frame_buffer_new (src->frame_bytes, &map);
  if (!buf)
    goto no_buffer;
  wf_synth_frame (src->synth, src->frame, (float *) map.data);
  gst_buffer_unmap (buf, &map);

  wf_gst_src_stamp (buf, src->frame, src->fps_n, src->fps_d);
  if (gst_base_src_is_live (GST_BASE_SRC (src))) {
    GstFlowReturn ret = gst_wf_test_src_wait (src, GST_BUFFER_PTS (buf));

    if (ret != GST_FLOW_OK) {
      /* the same frame again after a pause */
      gst_buffer_unref (buf);
      return ret;
    }
  }
  wf_gst_src_advance (&GST_BASE_SRC (psrc)->segment, &src->frame);
  *out = buf;
  return GST_FLOW_OK;

not_negotiated:
  GST_ELEMENT_ERROR (src, CORE, NEGOTIATION, (NULL),
      ("no caps were negotiated"));
  return GST_FLOW_NOT_NEGOTIATED;
no_buffer:
  GST_ELEMENT_ERROR (src, RESOURCE, FAILED, (NULL),
      ("could not allocate a frame of %" G_GSIZE_FORMAT " bytes",
          src->frame_bytes));
  return GST_FLOW_ERROR;
}
