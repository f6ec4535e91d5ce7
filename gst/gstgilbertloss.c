/**
 * SECTION:element-gilbertloss
 * @title: gilbertloss
 *
 * Drops buffers (RTP packets, coded frames, anything) by the 2-state Gilbert
 * loss model the paper uses, with Linux netem "loss gemodel p r 1-h 1-k"
 * semantics: at every buffer the model first makes its state transition, then
 * loses the buffer with the loss probability of the state it was in before.
 *
 * Give either #GstGilbertLoss:loss-rate (percent) and
 * #GstGilbertLoss:burst-length (mean burst b), which set p = L r / (1 - L),
 * r = 1 / b, 1-h = 1, 1-k = 0, or the four netem parameters #GstGilbertLoss:p,
 * #GstGilbertLoss:r, #GstGilbertLoss:loss-in-bad (1-h) and
 * #GstGilbertLoss:loss-in-good (1-k); each way updates the other's read-back
 * values (the stationary loss rate and mean burst length of the model). All of
 * them, #GstGilbertLoss:seed and #GstGilbertLoss:mark-discont can be changed
 * while playing.
 *
 * The same seed gives the same losses. With the same seed and burst length, a
 * higher loss rate loses every buffer a lower one lost (as long as p + r <= 1),
 * which gives the paper's "cumulative" loss patterns directly. A pattern file
 * can also be recorded (#GstGilbertLoss:pattern-mode=record: the model's
 * decisions, one character `0` (passed) or `1` (dropped) per buffer, 64 to a
 * line) and replayed (pattern-mode=replay: drops exactly where the file says;
 * `#` starts a comment; buffers past its end pass). On replay a
 * #GstGilbertLoss:loss-rate above the file's own adds drops, in bursts of
 * #GstGilbertLoss:burst-length, to reach exactly that rate over the file
 * (wf_gilbert_cumulative), keeping all the file's drops.
 *
 * Dropped buffers are not pushed. RTP depayloaders see the gap in the
 * sequence numbers; for other streams (coded frames) the next buffer that
 * passes gets the DISCONT flag when #GstGilbertLoss:mark-discont is set (the
 * default; GstBaseTransform does this for every buffer returned as
 * GST_BASE_TRANSFORM_FLOW_DROPPED). With mark-discont=false the buffers are
 * dropped before the base class sees them and nothing is marked. Buffers
 * pass untouched (passthrough) otherwise.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 wftestsrc num-buffers=764 ! wfenc ! \
 *     gilbertloss loss-rate=10 burst-length=3 seed=1 ! wfdec ! fakesink
 * gst-launch-1.0 udpsrc port=5004 ! gilbertloss p=0.05 r=0.3 loss-in-bad=0.7 \
 *     loss-in-good=0.01 pattern-mode=record pattern-location=loss.txt ! ...
 * ]|
 */
#include "gstgilbertloss.h"

#include <errno.h>
#include <math.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_gilbert_loss_debug);
#define GST_CAT_DEFAULT gst_gilbert_loss_debug

#define DEFAULT_LOSS_RATE 0.0
#define DEFAULT_BURST_LENGTH 2.0
#define DEFAULT_P 0.0
#define DEFAULT_R 0.5
#define DEFAULT_LOSS_IN_BAD 1.0
#define DEFAULT_LOSS_IN_GOOD 0.0
#define DEFAULT_SEED 0
#define DEFAULT_MARK_DISCONT TRUE
#define DEFAULT_PATTERN_MODE GST_GILBERT_LOSS_PATTERN_NONE
#define MAX_BURST_LENGTH 1e9
#define RECORD_LINE 64

enum
{
  PROP_0,
  PROP_LOSS_RATE,
  PROP_BURST_LENGTH,
  PROP_P,
  PROP_R,
  PROP_LOSS_IN_BAD,
  PROP_LOSS_IN_GOOD,
  PROP_SEED,
  PROP_MARK_DISCONT,
  PROP_PATTERN_LOCATION,
  PROP_PATTERN_MODE,
  PROP_SEEN,
  PROP_DROPPED,
  PROP_BURSTS,
  PROP_MEAN_BURST_LENGTH,
  PROP_STATS
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);

GType
gst_gilbert_loss_pattern_mode_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = { { GST_GILBERT_LOSS_PATTERN_NONE,
                                           "Use the model only", "none" },
    { GST_GILBERT_LOSS_PATTERN_RECORD,
        "Use the model and write its decisions to pattern-location", "record" },
    { GST_GILBERT_LOSS_PATTERN_REPLAY,
        "Drop as the file at pattern-location says", "replay" },
    { 0, NULL, NULL } };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstGilbertLossPatternMode", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define gst_gilbert_loss_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstGilbertLoss, gst_gilbert_loss,
    GST_TYPE_BASE_TRANSFORM,
    GST_DEBUG_CATEGORY_INIT (gst_gilbert_loss_debug, "wfgilbertloss", 0,
        "Gilbert model packet loss"));
GST_ELEMENT_REGISTER_DEFINE (gilbertloss, "gilbertloss", GST_RANK_NONE,
    GST_TYPE_GILBERT_LOSS);

static void gst_gilbert_loss_finalize (GObject *object);
static void gst_gilbert_loss_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec);
static void gst_gilbert_loss_get_property (GObject *object, guint prop_id,
    GValue *value, GParamSpec *pspec);
static gboolean gst_gilbert_loss_start (GstBaseTransform *trans);
static gboolean gst_gilbert_loss_stop (GstBaseTransform *trans);
static GstFlowReturn
gst_gilbert_loss_submit_input_buffer (GstBaseTransform *trans,
    gboolean is_discont, GstBuffer *input);
static GstFlowReturn gst_gilbert_loss_transform_ip (GstBaseTransform *trans,
    GstBuffer *buf);

static void
gst_gilbert_loss_class_init (GstGilbertLossClass *klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags live = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
      | GST_PARAM_MUTABLE_PLAYING;
  const GParamFlags ready = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
      | GST_PARAM_MUTABLE_READY;
  const GParamFlags ro = G_PARAM_READABLE | G_PARAM_STATIC_STRINGS;

  gobject_class->finalize = gst_gilbert_loss_finalize;
  gobject_class->set_property = gst_gilbert_loss_set_property;
  gobject_class->get_property = gst_gilbert_loss_get_property;

  g_object_class_install_property (gobject_class, PROP_LOSS_RATE,
      g_param_spec_double ("loss-rate", "Loss rate",
          "Stationary loss rate in percent; sets p and r from it and "
          "burst-length (with loss-in-bad=1, loss-in-good=0). At most "
          "100*b/(1+b) for burst length b (the value set is kept, so the "
          "order of loss-rate and burst-length does not matter). Reads back "
          "the model's rate",
          0.0, 100.0, DEFAULT_LOSS_RATE, live));
  g_object_class_install_property (gobject_class, PROP_BURST_LENGTH,
      g_param_spec_double ("burst-length", "Burst length",
          "Mean length of a loss burst in buffers (r = 1/burst-length); "
          "reads back the model's mean burst length",
          1.0, MAX_BURST_LENGTH, DEFAULT_BURST_LENGTH, live));
  g_object_class_install_property (gobject_class, PROP_P,
      g_param_spec_double ("p", "p",
          "netem gemodel p: probability of going from the good to the bad "
          "state",
          0.0, 1.0, DEFAULT_P, live));
  g_object_class_install_property (gobject_class, PROP_R,
      g_param_spec_double ("r", "r",
          "netem gemodel r: probability of going from the bad to the good "
          "state",
          0.0, 1.0, DEFAULT_R, live));
  g_object_class_install_property (gobject_class, PROP_LOSS_IN_BAD,
      g_param_spec_double ("loss-in-bad", "Loss in bad state",
          "netem gemodel 1-h: loss probability in the bad state", 0.0, 1.0,
          DEFAULT_LOSS_IN_BAD, live));
  g_object_class_install_property (gobject_class, PROP_LOSS_IN_GOOD,
      g_param_spec_double ("loss-in-good", "Loss in good state",
          "netem gemodel 1-k: loss probability in the good state", 0.0, 1.0,
          DEFAULT_LOSS_IN_GOOD, live));
  g_object_class_install_property (gobject_class, PROP_SEED,
      g_param_spec_uint64 ("seed", "Seed",
          "Seed of the random generator; the same seed gives the same "
          "losses. Setting it restarts the generator in the good state",
          0, G_MAXUINT64, DEFAULT_SEED, live));
  g_object_class_install_property (gobject_class, PROP_MARK_DISCONT,
      g_param_spec_boolean ("mark-discont", "Mark discont",
          "Set the DISCONT flag on the first buffer that passes after a drop "
          "(for streams without sequence numbers, e.g. coded frames)",
          DEFAULT_MARK_DISCONT, live));
  g_object_class_install_property (gobject_class, PROP_PATTERN_LOCATION,
      g_param_spec_string ("pattern-location", "Pattern location",
          "Loss pattern file for pattern-mode record or replay: one 0 "
          "(passed) or 1 (dropped) per buffer, whitespace ignored, # starts "
          "a comment",
          NULL, ready));
  g_object_class_install_property (gobject_class, PROP_PATTERN_MODE,
      g_param_spec_enum ("pattern-mode", "Pattern mode",
          "none: the model decides; record: the model decides and the "
          "decisions go to pattern-location; replay: the file decides (plus "
          "drops up to loss-rate when that is higher than the file's rate)",
          GST_TYPE_GILBERT_LOSS_PATTERN_MODE, DEFAULT_PATTERN_MODE, ready));
  g_object_class_install_property (gobject_class, PROP_SEEN,
      g_param_spec_uint64 ("seen", "Seen", "Buffers received", 0, G_MAXUINT64,
          0, ro));
  g_object_class_install_property (gobject_class, PROP_DROPPED,
      g_param_spec_uint64 ("dropped", "Dropped", "Buffers dropped", 0,
          G_MAXUINT64, 0, ro));
  g_object_class_install_property (gobject_class, PROP_BURSTS,
      g_param_spec_uint64 ("bursts", "Bursts",
          "Runs of consecutive dropped buffers", 0, G_MAXUINT64, 0, ro));
  g_object_class_install_property (gobject_class, PROP_MEAN_BURST_LENGTH,
      g_param_spec_double ("mean-burst-length", "Mean burst length",
          "Measured: dropped / bursts (0 before the first drop)", 0.0,
          G_MAXDOUBLE, 0.0, ro));
  g_object_class_install_property (gobject_class, PROP_STATS,
      g_param_spec_boxed ("stats", "Statistics",
          "application/x-gilbertloss-stats: seen, dropped, bursts (guint64), "
          "loss-rate (measured, percent), mean-burst-length (gdouble)",
          GST_TYPE_STRUCTURE, ro));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Gilbert loss model",
      "Filter/Network",
      "Drops buffers by a 2-state Gilbert(-Elliott) model with netem "
      "gemodel semantics, or by a recorded loss pattern",
      "gst-wireframe developers");

  trans_class->start = GST_DEBUG_FUNCPTR (gst_gilbert_loss_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_gilbert_loss_stop);
  trans_class->submit_input_buffer = GST_DEBUG_FUNCPTR (
      gst_gilbert_loss_submit_input_buffer);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_gilbert_loss_transform_ip);
  trans_class->transform_ip_on_passthrough = TRUE;

  gst_type_mark_as_plugin_api (GST_TYPE_GILBERT_LOSS_PATTERN_MODE, 0);
}

/* p and r from the rate and burst targets; the rate is capped at
 * b / (1 + b), where p reaches 1. The target itself is kept, so that the
 * result does not depend on the order loss-rate and burst-length are set
 * in. Call with the object lock. */
static void
gilbert_loss_model_from_targets (GstGilbertLoss *self)
{
  const gdouble max_rate = self->burst / (1.0 + self->burst);
  gdouble rate = self->target_rate, p, r;

  if (rate > max_rate) {
    GST_DEBUG_OBJECT (self,
        "loss rate %.4f%% needs bursts longer than %g; "
        "using %.4f%%",
        100.0 * rate, self->burst, 100.0 * max_rate);
    rate = max_rate;
  }
  self->rate = rate;
  if (wf_gilbert_from_rate (rate, self->burst, &p, &r) != WF_OK) {
    /* rounding at the cap: p is 1 there */
    p = 1.0;
    r = 1.0 / self->burst;
  }
  self->p = MIN (p, 1.0);
  self->r = r;
  self->loss_bad = 1.0;
  self->loss_good = 0.0;
  self->model_changed = TRUE;
}

/* The stationary loss rate and mean burst length of the four parameters,
 * as read-back values of loss-rate and burst-length. Call with the lock. */
static void
gilbert_loss_targets_from_model (GstGilbertLoss *self)
{
  const gdouble p = self->p, r = self->r;
  const gdouble lb = self->loss_bad, lg = self->loss_good;
  /* with p = r = 0 the model never leaves the good state it starts in */
  const gdouble pi = (p + r > 0.0) ? p / (p + r) : 0.0;
  const gdouble rate = pi * lb + (1.0 - pi) * lg;
  /* P(two consecutive losses): consecutive buffers see consecutive states */
  const gdouble p11 = pi * lb * ((1.0 - r) * lb + r * lg)
      + (1.0 - pi) * lg * (p * lb + (1.0 - p) * lg);

  self->rate = self->target_rate = rate;
  if (rate > 0.0 && rate - p11 > 0.0)
    self->burst = CLAMP (rate / (rate - p11), 1.0, MAX_BURST_LENGTH);
  self->model_changed = TRUE;
}

static void
gst_gilbert_loss_init (GstGilbertLoss *self)
{
  self->rate = self->target_rate = DEFAULT_LOSS_RATE / 100.0;
  self->burst = DEFAULT_BURST_LENGTH;
  self->p = DEFAULT_P;
  self->r = DEFAULT_R;
  self->loss_bad = DEFAULT_LOSS_IN_BAD;
  self->loss_good = DEFAULT_LOSS_IN_GOOD;
  self->seed = DEFAULT_SEED;
  self->mark_discont = DEFAULT_MARK_DISCONT;
  self->pattern_mode = DEFAULT_PATTERN_MODE;
  wf_gilbert_init (&self->model, self->p, self->r, self->loss_bad,
      self->loss_good, self->seed);
  gst_base_transform_set_passthrough (GST_BASE_TRANSFORM (self), TRUE);
}

static void
gst_gilbert_loss_finalize (GObject *object)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (object);

  g_free (self->pattern_location);
  g_free (self->pattern);
  if (self->record)
    fclose (self->record);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_gilbert_loss_set_property (GObject *object, guint prop_id,
    const GValue *value, GParamSpec *pspec)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOSS_RATE:
      self->target_rate = g_value_get_double (value) / 100.0;
      gilbert_loss_model_from_targets (self);
      break;
    case PROP_BURST_LENGTH:
      self->burst = g_value_get_double (value);
      gilbert_loss_model_from_targets (self);
      break;
    case PROP_P:
      self->p = g_value_get_double (value);
      gilbert_loss_targets_from_model (self);
      break;
    case PROP_R:
      self->r = g_value_get_double (value);
      gilbert_loss_targets_from_model (self);
      break;
    case PROP_LOSS_IN_BAD:
      self->loss_bad = g_value_get_double (value);
      gilbert_loss_targets_from_model (self);
      break;
    case PROP_LOSS_IN_GOOD:
      self->loss_good = g_value_get_double (value);
      gilbert_loss_targets_from_model (self);
      break;
    case PROP_SEED:
      self->seed = g_value_get_uint64 (value);
      self->reseed = TRUE;
      break;
    case PROP_MARK_DISCONT:
      self->mark_discont = g_value_get_boolean (value);
      break;
    case PROP_PATTERN_LOCATION:
      g_free (self->pattern_location);
      self->pattern_location = g_value_dup_string (value);
      break;
    case PROP_PATTERN_MODE:
      self->pattern_mode = g_value_get_enum (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static GstStructure *
gilbert_loss_stats (GstGilbertLoss *self)
{
  return gst_structure_new ("application/x-gilbertloss-stats", "seen",
      G_TYPE_UINT64, self->seen, "dropped", G_TYPE_UINT64, self->dropped,
      "bursts", G_TYPE_UINT64, self->bursts, "loss-rate", G_TYPE_DOUBLE,
      self->seen ? 100.0 * self->dropped / self->seen : 0.0,
      "mean-burst-length", G_TYPE_DOUBLE,
      self->bursts ? (gdouble) self->dropped / self->bursts : 0.0, NULL);
}

static void
gst_gilbert_loss_get_property (GObject *object, guint prop_id, GValue *value,
    GParamSpec *pspec)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOSS_RATE:
      g_value_set_double (value, 100.0 * self->rate);
      break;
    case PROP_BURST_LENGTH:
      g_value_set_double (value, self->burst);
      break;
    case PROP_P:
      g_value_set_double (value, self->p);
      break;
    case PROP_R:
      g_value_set_double (value, self->r);
      break;
    case PROP_LOSS_IN_BAD:
      g_value_set_double (value, self->loss_bad);
      break;
    case PROP_LOSS_IN_GOOD:
      g_value_set_double (value, self->loss_good);
      break;
    case PROP_SEED:
      g_value_set_uint64 (value, self->seed);
      break;
    case PROP_MARK_DISCONT:
      g_value_set_boolean (value, self->mark_discont);
      break;
    case PROP_PATTERN_LOCATION:
      g_value_set_string (value, self->pattern_location);
      break;
    case PROP_PATTERN_MODE:
      g_value_set_enum (value, self->pattern_mode);
      break;
    case PROP_SEEN:
      g_value_set_uint64 (value, self->seen);
      break;
    case PROP_DROPPED:
      g_value_set_uint64 (value, self->dropped);
      break;
    case PROP_BURSTS:
      g_value_set_uint64 (value, self->bursts);
      break;
    case PROP_MEAN_BURST_LENGTH:
      g_value_set_double (value,
          self->bursts ? (gdouble) self->dropped / self->bursts : 0.0);
      break;
    case PROP_STATS:
      g_value_take_boxed (value, gilbert_loss_stats (self));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* Parses a pattern file: '0' and '1', whitespace, '#' comments. */
static gboolean
gilbert_loss_parse_pattern (const gchar *text, gsize size, guint8 **out,
    gsize *out_len, gsize *bad_offset)
{
  guint8 *pat = g_malloc (size ? size : 1);
  gsize n = 0, i;

  for (i = 0; i < size; i++) {
    const gchar c = text[i];
    if (c == '0' || c == '1') {
      pat[n++] = (guint8) (c - '0');
    } else if (c == '#') {
      while (i < size && text[i] != '\n')
        i++;
    } else if (!g_ascii_isspace (c)) {
      g_free (pat);
      *bad_offset = i;
      return FALSE;
    }
  }
  *out = pat;
  *out_len = n;
  return TRUE;
}

static gboolean
gst_gilbert_loss_start (GstBaseTransform *trans)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (trans);
  GstGilbertLossPatternMode mode;
  gchar *location, *text = NULL;
  gdouble rate, burst;
  guint64 seed;
  gsize size = 0, bad = 0;
  GError *err = NULL;

  GST_OBJECT_LOCK (self);
  mode = self->pattern_mode;
  location = g_strdup (self->pattern_location);
  rate = self->target_rate;
  burst = self->burst;
  seed = self->seed;
  if (mode != GST_GILBERT_LOSS_PATTERN_REPLAY && self->rate < rate)
    GST_WARNING_OBJECT (self,
        "loss rate %.4f%% needs bursts longer than %g; "
        "using %.4f%%",
        100.0 * rate, burst, 100.0 * self->rate);
  wf_gilbert_init (&self->model, self->p, self->r, self->loss_bad,
      self->loss_good, self->seed);
  self->model_changed = self->reseed = FALSE;
  self->seen = self->dropped = self->bursts = 0;
  GST_OBJECT_UNLOCK (self);

  self->in_burst = FALSE;
  self->drop_queued = FALSE;
  self->pattern_pos = 0;
  self->pattern_end_warned = FALSE;
  gst_base_transform_set_passthrough (trans, TRUE);

  if (mode != GST_GILBERT_LOSS_PATTERN_NONE && (!location || !*location))
    goto no_location;

  if (mode == GST_GILBERT_LOSS_PATTERN_RECORD) {
    self->record = fopen (location, "w");
    if (!self->record)
      goto open_failed;
  } else if (mode == GST_GILBERT_LOSS_PATTERN_REPLAY) {
    gsize lost = 0, i;

    if (!g_file_get_contents (location, &text, &size, &err))
      goto read_failed;
    if (!gilbert_loss_parse_pattern (text, size, &self->pattern,
            &self->pattern_len, &bad))
      goto bad_pattern;
    for (i = 0; i < self->pattern_len; i++)
      lost += self->pattern[i];
    if (self->pattern_len && rate * self->pattern_len > lost + 0.5) {
      int rc = wf_gilbert_cumulative (self->pattern, self->pattern_len, rate,
          burst, seed, &lost);
      if (rc != WF_OK)
        goto cumulative_failed;
      GST_INFO_OBJECT (self,
          "added drops up to %" G_GSIZE_FORMAT " of %" G_GSIZE_FORMAT, lost,
          self->pattern_len);
    }
    GST_INFO_OBJECT (self, "replaying %" G_GSIZE_FORMAT " decisions from %s",
        self->pattern_len, location);
  }
  g_free (text);
  g_free (location);
  return TRUE;

no_location:
  GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
      ("pattern-mode record or replay needs a pattern-location"), (NULL));
  g_free (location);
  return FALSE;
open_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
      ("Could not open loss pattern file \"%s\" for writing.", location),
      ("%s", g_strerror (errno)));
  g_free (location);
  return FALSE;
read_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, READ,
      ("Could not read loss pattern file \"%s\".", location),
      ("%s", err->message));
  g_clear_error (&err);
  g_free (location);
  return FALSE;
bad_pattern:
  GST_ELEMENT_ERROR (self, STREAM, FORMAT,
      ("Loss pattern file \"%s\" is not a pattern of 0 and 1.", location),
      ("unexpected byte 0x%02x at offset %" G_GSIZE_FORMAT,
          (guint) (guint8) text[bad], bad));
  g_free (text);
  g_free (location);
  return FALSE;
cumulative_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS,
      ("Could not extend the loss pattern to %.3f%%.", 100.0 * rate), (NULL));
  g_clear_pointer (&self->pattern, g_free);
  g_free (text);
  g_free (location);
  return FALSE;
}

static gboolean
gst_gilbert_loss_stop (GstBaseTransform *trans)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (trans);
  gboolean ok = TRUE;

  if (self->record) {
    if (fputc ('\n', self->record) == EOF)
      ok = FALSE;
    if (fclose (self->record) != 0)
      ok = FALSE;
    self->record = NULL;
    if (!ok)
      GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
          ("Could not write the loss pattern file."),
          ("%s", g_strerror (errno)));
  }
  g_clear_pointer (&self->pattern, g_free);
  self->pattern_len = 0;
  return ok;
}

/* The model's (or the pattern's) decision for the next buffer, with the
 * statistics and the recording. Returns GST_FLOW_ERROR when the pattern file
 * cannot be written. */
static GstFlowReturn
gilbert_loss_decide (GstGilbertLoss *self, gboolean *lost_out,
    gboolean *mark_out)
{
  gboolean lost;
  guint64 seen;

  GST_OBJECT_LOCK (self);
  if (self->reseed) {
    wf_gilbert_init (&self->model, self->p, self->r, self->loss_bad,
        self->loss_good, self->seed);
    self->reseed = self->model_changed = FALSE;
  } else if (self->model_changed) {
    /* new parameters (in [0, 1] by their specs), same generator and state */
    self->model.p = self->p;
    self->model.r = self->r;
    self->model.loss_bad = self->loss_bad;
    self->model.loss_good = self->loss_good;
    self->model_changed = FALSE;
  }
  *mark_out = self->mark_discont;

  if (self->pattern) {
    if (self->pattern_pos < self->pattern_len) {
      lost = self->pattern[self->pattern_pos++];
    } else {
      lost = FALSE;
      if (!self->pattern_end_warned) {
        self->pattern_end_warned = TRUE;
        GST_OBJECT_UNLOCK (self);
        GST_ELEMENT_WARNING (self, STREAM, FAILED,
            ("The loss pattern ended after %" G_GSIZE_FORMAT " buffers; "
             "the rest pass.",
                self->pattern_len),
            (NULL));
        GST_OBJECT_LOCK (self);
      }
    }
  } else {
    lost = wf_gilbert_next (&self->model);
  }

  seen = self->seen++;
  if (lost) {
    self->dropped++;
    if (!self->in_burst)
      self->bursts++;
  }
  GST_OBJECT_UNLOCK (self);
  self->in_burst = lost;
  *lost_out = lost;

  if (self->record) {
    if (fputc (lost ? '1' : '0', self->record) == EOF
        || ((seen + 1) % RECORD_LINE == 0 && fputc ('\n', self->record) == EOF))
      goto write_failed;
  }
  if (lost)
    GST_LOG_OBJECT (self, "dropping buffer %" G_GUINT64_FORMAT, seen);
  return GST_FLOW_OK;

write_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
      ("Could not write the loss pattern file."), ("%s", g_strerror (errno)));
  return GST_FLOW_ERROR;
}

/* GstBaseTransform marks the buffer after a GST_BASE_TRANSFORM_FLOW_DROPPED
 * DISCONT by itself (making it writable). So with mark-discont a lost buffer
 * goes on to transform_ip, which returns FLOW_DROPPED; without it, the
 * buffer is dropped here, before the base class sees it. */
static GstFlowReturn
gst_gilbert_loss_submit_input_buffer (GstBaseTransform *trans,
    gboolean is_discont, GstBuffer *input)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (trans);
  gboolean lost = FALSE, mark = TRUE;
  GstFlowReturn ret = gilbert_loss_decide (self, &lost, &mark);

  if (ret != GST_FLOW_OK) {
    gst_buffer_unref (input);
    return ret;
  }
  if (lost && !mark) {
    gst_buffer_unref (input);
    return GST_FLOW_OK;
  }
  self->drop_queued = lost;
  ret = GST_BASE_TRANSFORM_CLASS (parent_class)
            ->submit_input_buffer (trans, is_discont, input);
  if (ret != GST_FLOW_OK)
    self->drop_queued = FALSE; /* e.g. QoS dropped it already */
  return ret;
}

static GstFlowReturn
gst_gilbert_loss_transform_ip (GstBaseTransform *trans, GstBuffer *buf)
{
  GstGilbertLoss *self = GST_GILBERT_LOSS (trans);

  if (self->drop_queued) {
    self->drop_queued = FALSE;
    return GST_BASE_TRANSFORM_FLOW_DROPPED;
  }
  return GST_FLOW_OK;
}
