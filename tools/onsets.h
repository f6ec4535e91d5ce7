/*
 * Onsets for lip-sync measurements (wfnetlab): audio tick onsets in decoded
 * samples, mouth-opening onsets in a track of the talking head's lip gap.
 * One detector each, used on the sender's and the receiver's streams alike.
 */
#ifndef WF_TOOLS_ONSETS_H
#define WF_TOOLS_ONSETS_H

#include <glib.h>

#include "wireframe.h"

G_BEGIN_DECLS

/* Tick onsets in mono S16 audio: the first sample above 5% of the tick's
 * amplitude after at least 50 ms below it, moved back to the sine's zero
 * crossing. The state carries the silence across buffers. */
typedef struct {
  guint rate;   /* samples per second */
  gdouble amp;  /* the ticks' amplitude, in sample units */
  gdouble freq; /* the ticks' frequency, Hz */
  guint silent; /* samples below the threshold so far */
} TickDetector;

void tick_detector_init(TickDetector *d, guint rate, gdouble amp, gdouble freq);
/* Feeds n samples. Writes the time of each onset among them (seconds after
 * the first of them) to out, at most max; returns the number written. */
guint tick_detector_feed(TickDetector *d, const gint16 *x, gsize n, gdouble *out, guint max);

/* The lip nodes of the talking head (UpperLip, LowerLip). */
typedef struct {
  guint32 up_off, up_n, lo_off, lo_n; /* first vertex, vertex count */
} LipNodes;

/* FALSE when the scene has no such nodes. */
gboolean lip_nodes_find(const WfScene *scene, LipNodes *lips);
/* The lip gap of a frame: mean y of UpperLip minus mean y of LowerLip. */
gdouble lip_gap(const LipNodes *lips, const float *frame);

/* Mouth-opening onsets in a lip-gap track g[0..n): frame k where the lips,
 * shut, start to part (a rise of more than step after a frame that rose by
 * at most step) and open by more than open within the next 6 frames. Only
 * frames with ok[k] (when ok is given) count. Writes the frames to out, at
 * most max; returns the number written. */
guint mouth_onsets(const gdouble *g, const guint8 *ok, guint n, gdouble step, gdouble open,
                   guint *out, guint max);

G_END_DECLS

#endif
