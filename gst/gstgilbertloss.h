/* gilbertloss: drops buffers by the 2-state Gilbert loss model. */
#ifndef GST_GILBERT_LOSS_H
#define GST_GILBERT_LOSS_H

#include <stdio.h>
#include <gst/gst.h>
#include <gst/base/gstbasetransform.h>
#include "wireframe.h"

G_BEGIN_DECLS

typedef enum
{
  GST_GILBERT_LOSS_PATTERN_NONE = 0,
  GST_GILBERT_LOSS_PATTERN_RECORD = 1,
  GST_GILBERT_LOSS_PATTERN_REPLAY = 2
} GstGilbertLossPatternMode;

#define GST_TYPE_GILBERT_LOSS_PATTERN_MODE \
  (gst_gilbert_loss_pattern_mode_get_type ())
GType gst_gilbert_loss_pattern_mode_get_type (void);

#define GST_TYPE_GILBERT_LOSS (gst_gilbert_loss_get_type ())
G_DECLARE_FINAL_TYPE (GstGilbertLoss, gst_gilbert_loss, GST, GILBERT_LOSS,
    GstBaseTransform)

struct _GstGilbertLoss
{
  GstBaseTransform parent;

  /* properties, under the object lock */
  gdouble target_rate; /* loss-rate as set, 0..1 (kept whatever the order) */
  gdouble rate;        /* the model's rate: target_rate capped by burst, 0..1 */
  gdouble burst;       /* burst-length target, >= 1 */
  gdouble p, r, loss_bad, loss_good;
  guint64 seed;
  gboolean mark_discont;
  gchar *pattern_location;
  GstGilbertLossPatternMode pattern_mode;
  gboolean model_changed; /* p, r, 1-h, 1-k changed: apply at next buffer */
  gboolean reseed;        /* seed changed: restart the generator */

  /* statistics, under the object lock */
  guint64 seen, dropped, bursts;

  /* streaming state */
  WfGilbert model;
  gboolean in_burst;
  gboolean drop_queued; /* transform_ip drops the queued buffer */
  guint8 *pattern;      /* replay: one entry per buffer */
  gsize pattern_len, pattern_pos;
  gboolean pattern_end_warned;
  FILE *record;
};

GST_ELEMENT_REGISTER_DECLARE (gilbertloss);

G_END_DECLS

#endif
