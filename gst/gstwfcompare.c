/**
 * SECTION:element-wfcompare
 * @title: wfcompare
 *
 * Compares a decoded animation (pad `sink`) with its original (pad
 * `sink_ref`), frames being paired by timestamp (within half a frame), and
 * passes the decoded stream through. The figures are the core's WfMetrics:
 * the paper's frame PSNR over the nodes and vertices that moved, the
 * Karni-Gotsman error and the maximum absolute error.
 *
 * Per paired frame it posts an element message `wfcompare`:
 *  - `timestamp` (guint64), `frame` (guint64, 0-based pair index),
 *  - `has-psnr` (gboolean: FALSE when nothing moved in the original),
 *  - `psnr` (gdouble, dB, with the peak seen so far), `pmse-raw` (gdouble,
 *    the PMSE times R^2), `max-error` (gdouble).
 *
 * When the decoded stream ends it posts `wfcompare-summary`:
 *  - `frames`, `psnr-frames` (guint), `unmatched` (guint64: decoded frames
 *    without a reference),
 *  - `mean-psnr` (gdouble, dB, the paper's PSNR averaged over the frames
 *    that had one, with the peak R of the whole sequence), `peak` (R),
 *  - `kg-error` (gdouble, percent), `max-error`, `rms-error` (gdouble),
 *  - `node-names` and `node-psnr` (GstValueArray of gchararray and gdouble:
 *    the mean PSNR of each node alone, NaN when it never moved; a negative
 *    value is a genuine mean below 0 dB).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -m wftestsrc num-buffers=764 ! tee name=t \
 *     t. ! queue ! c.sink_ref \
 *     t. ! queue ! wfenc ! wfdec ! c.sink \
 *     wfcompare name=c ! fakesink
 * ]|
 */
#include "gstwfcompare.h"
#include "wfcaps.h"
#include <math.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_wf_compare_debug);
#define GST_CAT_DEFAULT gst_wf_compare_debug

#define DEFAULT_MAX_FRAMES 36000
#define DEFAULT_POST_MESSAGES TRUE

enum
{
  PROP_0,
  PROP_MAX_FRAMES,
  PROP_POST_MESSAGES
};

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));
static GstStaticPadTemplate ref_template = GST_STATIC_PAD_TEMPLATE ("sink_ref",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));
static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_RAW_TEMPLATE));

#define gst_wf_compare_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfCompare, gst_wf_compare, GST_TYPE_AGGREGATOR,
    GST_DEBUG_CATEGORY_INIT (gst_wf_compare_debug, "wfcompare", 0,
        "wireframe comparison"));
GST_ELEMENT_REGISTER_DEFINE (wfcompare, "wfcompare", GST_RANK_NONE,
    GST_TYPE_WF_COMPARE);

static void gst_wf_compare_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_wf_compare_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_wf_compare_start (GstAggregator *agg);
static gboolean gst_wf_compare_stop (GstAggregator *agg);
static gboolean gst_wf_compare_sink_event (GstAggregator *agg,
    GstAggregatorPad *pad, GstEvent *event);
static GstFlowReturn gst_wf_compare_update_src_caps (GstAggregator *agg,
    GstCaps *caps, GstCaps **ret);
static GstFlowReturn gst_wf_compare_aggregate (GstAggregator *agg,
    gboolean timeout);

static void
gst_wf_compare_class_init (GstWfCompareClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstAggregatorClass *agg_class = GST_AGGREGATOR_CLASS (klass);

  gobject_class->set_property = gst_wf_compare_set_property;
  gobject_class->get_property = gst_wf_compare_get_property;

  g_object_class_install_property (gobject_class, PROP_MAX_FRAMES,
      g_param_spec_uint ("max-frames", "Max frames",
          "Frames the metrics can hold; later frames pass through unmeasured",
          1, G_MAXINT, DEFAULT_MAX_FRAMES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_POST_MESSAGES,
      g_param_spec_boolean ("post-messages", "Post messages",
          "Post a wfcompare element message per frame (the summary is "
          "always posted)",
          DEFAULT_POST_MESSAGES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
              | GST_PARAM_MUTABLE_PLAYING));

  gst_element_class_add_static_pad_template_with_gtype (element_class,
      &src_template, GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template_with_gtype (element_class,
      &ref_template, GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template_with_gtype (element_class,
      &sink_template, GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_set_static_metadata (element_class, "Wireframe comparison",
      "Filter/Analyzer/Wireframe",
      "Measures a decoded wireframe animation against its original (paper "
      "PSNR, Karni-Gotsman error, max error) and passes it through",
      "gst-wireframe developers");

  agg_class->start = GST_DEBUG_FUNCPTR (gst_wf_compare_start);
  agg_class->stop = GST_DEBUG_FUNCPTR (gst_wf_compare_stop);
  agg_class->sink_event = GST_DEBUG_FUNCPTR (gst_wf_compare_sink_event);
  agg_class->update_src_caps = GST_DEBUG_FUNCPTR (
      gst_wf_compare_update_src_caps);
  agg_class->aggregate = GST_DEBUG_FUNCPTR (gst_wf_compare_aggregate);
}

static GstAggregatorPad *
gst_wf_compare_add_pad (GstWfCompare *self, const gchar *name)
{
  GstElementClass *klass = GST_ELEMENT_GET_CLASS (self);
  GstPad *pad = g_object_new (GST_TYPE_AGGREGATOR_PAD, "name", name,
      "direction", GST_PAD_SINK, "template",
      gst_element_class_get_pad_template (klass, name), NULL);

  gst_element_add_pad (GST_ELEMENT (self), pad);
  return GST_AGGREGATOR_PAD (pad);
}

static void
gst_wf_compare_init (GstWfCompare *self)
{
  self->ref_pad = gst_wf_compare_add_pad (self, "sink_ref");
  self->dec_pad = gst_wf_compare_add_pad (self, "sink");
  self->max_frames = DEFAULT_MAX_FRAMES;
  self->post_messages = DEFAULT_POST_MESSAGES;
}

static void
gst_wf_compare_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec)
{
  GstWfCompare *self = GST_WF_COMPARE (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MAX_FRAMES:
      self->max_frames = g_value_get_uint (value);
      break;
    case PROP_POST_MESSAGES:
      self->post_messages = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_compare_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstWfCompare *self = GST_WF_COMPARE (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MAX_FRAMES:
      g_value_set_uint (value, self->max_frames);
      break;
    case PROP_POST_MESSAGES:
      g_value_set_boolean (value, self->post_messages);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_wf_compare_clear (GstWfCompare *self)
{
  wf_metrics_free (self->metrics);
  self->metrics = NULL;
  wf_scene_free (self->ref_scene);
  self->ref_scene = NULL;
  wf_scene_free (self->dec_scene);
  self->dec_scene = NULL;
  gst_clear_caps (&self->dec_caps);
  self->matched = self->unmatched = 0;
  self->full_warned = FALSE;
  self->summary_posted = FALSE;
}

static gboolean
gst_wf_compare_start (GstAggregator *agg)
{
  gst_wf_compare_clear (GST_WF_COMPARE (agg));
  return TRUE;
}

static gboolean
gst_wf_compare_stop (GstAggregator *agg)
{
  gst_wf_compare_clear (GST_WF_COMPARE (agg));
  return TRUE;
}

static gboolean
gst_wf_compare_set_caps (GstWfCompare *self, GstAggregatorPad *pad,
    GstCaps *caps)
{
  gboolean is_ref = pad == self->ref_pad;
  WfScene *scene, **slot = is_ref ? &self->ref_scene : &self->dec_scene;
  gchar *err = NULL;
  gint n, d;

  scene = wf_gst_caps_parse (caps, WF_CAPS_RAW_NAME, &n, &d, &err);
  if (!scene)
    goto bad_caps;
  if (*slot && wf_scene_checksum (*slot) != wf_scene_checksum (scene)) {
    wf_scene_free (scene);
    goto model_changed;
  }
  wf_scene_free (*slot);
  *slot = scene;
  if (!is_ref) {
    gst_caps_replace (&self->dec_caps, caps);
    self->fps_n = n;
    self->fps_d = d;
    self->frame_bytes = (gsize) scene->num_vertices * 3 * sizeof (float);
    gst_pad_mark_reconfigure (GST_AGGREGATOR_SRC_PAD (self));
  }
  return TRUE;

bad_caps:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("Unusable caps on %s: %s.", GST_PAD_NAME (pad), err),
      ("caps %" GST_PTR_FORMAT, caps));
  g_free (err);
  return FALSE;
model_changed:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("The model on %s changed in the middle of the stream.",
          GST_PAD_NAME (pad)),
      (NULL));
  return FALSE;
}

static gboolean
gst_wf_compare_sink_event (GstAggregator *agg, GstAggregatorPad *pad,
    GstEvent *event)
{
  GstWfCompare *self = GST_WF_COMPARE (agg);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps;
      gboolean ret;

      gst_event_parse_caps (event, &caps);
      ret = gst_wf_compare_set_caps (self, pad, caps);
      gst_event_unref (event);
      return ret;
    }
    case GST_EVENT_SEGMENT:
      if (pad == self->dec_pad) {
        const GstSegment *segment;

        gst_event_parse_segment (event, &segment);
        gst_aggregator_update_segment (agg, segment);
      }
      break;
    default:
      break;
  }
  return GST_AGGREGATOR_CLASS (parent_class)->sink_event (agg, pad, event);
}

static GstFlowReturn
gst_wf_compare_update_src_caps (GstAggregator *agg, GstCaps *caps,
    GstCaps **ret)
{
  GstWfCompare *self = GST_WF_COMPARE (agg);

  if (!self->dec_caps)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  *ret = gst_caps_ref (self->dec_caps);
  return GST_FLOW_OK;
}

/* Creates the metrics once both models are known and agree. */
static gboolean
gst_wf_compare_ensure_metrics (GstWfCompare *self)
{
  guint max_frames;

  if (self->metrics)
    return TRUE;
  if (wf_scene_checksum (self->ref_scene)
      != wf_scene_checksum (self->dec_scene))
    goto mismatch;
  GST_OBJECT_LOCK (self);
  max_frames = self->max_frames;
  GST_OBJECT_UNLOCK (self);
  self->metrics = wf_metrics_new (self->dec_scene, max_frames);
  if (!self->metrics)
    goto no_metrics;
  return TRUE;

mismatch:
  GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
      ("The decoded stream and the reference have different models."),
      ("model CRC %08x on sink, %08x on sink_ref",
          wf_scene_checksum (self->dec_scene),
          wf_scene_checksum (self->ref_scene)));
  return FALSE;
no_metrics:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED,
      ("Out of memory for the metrics of %u frames.", max_frames), (NULL));
  return FALSE;
}

static void
gst_wf_compare_post_summary (GstWfCompare *self)
{
  WfMetricsSummary sum;
  GValue names = G_VALUE_INIT, psnrs = G_VALUE_INIT, v = G_VALUE_INIT;
  GstStructure *s;
  const WfScene *scene = self->dec_scene;
  guint32 i;

  if (self->summary_posted)
    return;
  self->summary_posted = TRUE;
  memset (&sum, 0, sizeof (sum));
  if (self->metrics)
    wf_metrics_summary (self->metrics, &sum);

  gst_value_array_init (&names, scene ? scene->num_nodes : 0);
  gst_value_array_init (&psnrs, scene ? scene->num_nodes : 0);
  for (i = 0; scene && i < scene->num_nodes; i++) {
    g_value_init (&v, G_TYPE_STRING);
    g_value_set_string (&v, scene->nodes[i].name);
    gst_value_array_append_and_take_value (&names, &v);
    memset (&v, 0, sizeof (v));
    g_value_init (&v, G_TYPE_DOUBLE);
    g_value_set_double (&v,
        self->metrics ? wf_metrics_node_psnr (self->metrics, i) : NAN);
    gst_value_array_append_and_take_value (&psnrs, &v);
    memset (&v, 0, sizeof (v));
  }
  s = gst_structure_new ("wfcompare-summary", "frames", G_TYPE_UINT, sum.frames,
      "psnr-frames", G_TYPE_UINT, sum.psnr_frames, "unmatched", G_TYPE_UINT64,
      self->unmatched, "mean-psnr", G_TYPE_DOUBLE, sum.mean_psnr_db, "peak",
      G_TYPE_DOUBLE, sum.peak, "kg-error", G_TYPE_DOUBLE, sum.kg_error,
      "max-error", G_TYPE_DOUBLE, sum.max_abs_error, "rms-error", G_TYPE_DOUBLE,
      sum.rms_error, NULL);
  gst_structure_take_value (s, "node-names", &names);
  gst_structure_take_value (s, "node-psnr", &psnrs);
  GST_INFO_OBJECT (self, "summary %" GST_PTR_FORMAT, s);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self), s));
}

/* Measures one pair of frames and posts its message. */
static GstFlowReturn
gst_wf_compare_measure (GstWfCompare *self, GstBuffer *ref, GstBuffer *dec)
{
  GstMapInfo rmap, dmap;
  WfMetricsFrame fm;
  gboolean post;
  int st;

  if (!gst_wf_compare_ensure_metrics (self))
    return GST_FLOW_ERROR;
  if (!gst_buffer_map (ref, &rmap, GST_MAP_READ))
    goto map_failed;
  if (!gst_buffer_map (dec, &dmap, GST_MAP_READ)) {
    gst_buffer_unmap (ref, &rmap);
    goto map_failed;
  }
  if (rmap.size != self->frame_bytes || dmap.size != self->frame_bytes) {
    gst_buffer_unmap (ref, &rmap);
    gst_buffer_unmap (dec, &dmap);
    goto wrong_size;
  }
  st = wf_metrics_add (self->metrics, (const float *) rmap.data,
      (const float *) dmap.data, &fm);
  gst_buffer_unmap (ref, &rmap);
  gst_buffer_unmap (dec, &dmap);
  if (st != WF_OK) {
    if (!self->full_warned) {
      self->full_warned = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, FAILED,
          ("Only the first %" G_GUINT64_FORMAT " frames are measured "
           "(max-frames).",
              self->matched),
          (NULL));
    }
    return GST_FLOW_OK;
  }

  GST_OBJECT_LOCK (self);
  post = self->post_messages;
  GST_OBJECT_UNLOCK (self);
  if (post)
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self),
            gst_structure_new ("wfcompare", "timestamp", G_TYPE_UINT64,
                GST_BUFFER_PTS (dec), "frame", G_TYPE_UINT64, self->matched,
                "has-psnr", G_TYPE_BOOLEAN, fm.has_psnr != 0, "psnr",
                G_TYPE_DOUBLE, fm.psnr_db, "pmse-raw", G_TYPE_DOUBLE,
                fm.pmse_raw, "max-error", G_TYPE_DOUBLE, fm.max_abs_error,
                NULL)));
  self->matched++;
  return GST_FLOW_OK;

map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
      ("could not map a buffer"));
  return GST_FLOW_ERROR;
wrong_size:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("A frame does not match the model in the caps."), (NULL));
  return GST_FLOW_ERROR;
}

static GstFlowReturn
gst_wf_compare_aggregate (GstAggregator *agg, gboolean timeout)
{
  GstWfCompare *self = GST_WF_COMPARE (agg);
  GstBuffer *ref, *dec;
  GstClockTime tol, rts, dts;
  GstFlowReturn ret = GST_FLOW_OK;

  dec = gst_aggregator_pad_peek_buffer (self->dec_pad);
  if (!dec) {
    if (gst_aggregator_pad_is_eos (self->dec_pad)) {
      gst_wf_compare_post_summary (self);
      return GST_FLOW_EOS;
    }
    /* live timeout without a decoded frame: let old references go */
    if (timeout)
      gst_aggregator_pad_drop_buffer (self->ref_pad);
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  }
  if (!self->dec_scene)
    goto not_negotiated;

  ref = gst_aggregator_pad_peek_buffer (self->ref_pad);
  if (!ref) {
    if (!gst_aggregator_pad_is_eos (self->ref_pad) && !timeout) {
      gst_buffer_unref (dec);
      return GST_AGGREGATOR_FLOW_NEED_DATA;
    }
    /* no reference (ended, or late in a live pipeline): pass it on */
    goto pass;
  }
  if (!self->ref_scene) {
    gst_buffer_unref (ref);
    goto not_negotiated;
  }

  tol = gst_util_uint64_scale (GST_SECOND / 2, (guint64) self->fps_d,
      (guint64) self->fps_n);
  rts = GST_BUFFER_PTS (ref);
  dts = GST_BUFFER_PTS (dec);
  if (GST_CLOCK_TIME_IS_VALID (rts) && GST_CLOCK_TIME_IS_VALID (dts)) {
    if (rts + tol <= dts) {
      /* a reference frame without a decoded one: skip it */
      gst_buffer_unref (ref);
      gst_buffer_unref (dec);
      gst_aggregator_pad_drop_buffer (self->ref_pad);
      return GST_FLOW_OK;
    }
    if (dts + tol <= rts) {
      gst_buffer_unref (ref);
      goto pass;
    }
  }
  ret = gst_wf_compare_measure (self, ref, dec);
  gst_buffer_unref (ref);
  gst_aggregator_pad_drop_buffer (self->ref_pad);
  if (ret != GST_FLOW_OK) {
    gst_buffer_unref (dec);
    return ret;
  }
  gst_aggregator_pad_drop_buffer (self->dec_pad);
  return gst_aggregator_finish_buffer (agg, dec);

pass:
  self->unmatched++;
  gst_aggregator_pad_drop_buffer (self->dec_pad);
  return gst_aggregator_finish_buffer (agg, dec);

not_negotiated:
  gst_buffer_unref (dec);
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("a buffer arrived before the caps"));
  return GST_FLOW_NOT_NEGOTIATED;
}
