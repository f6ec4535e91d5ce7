/* Onsets for lip-sync measurements (onsets.h). */
#include "onsets.h"

#include <math.h>
#include <string.h>

void tick_detector_init(TickDetector *d, guint rate, gdouble amp, gdouble freq)
{
  d->rate = rate;
  d->amp = amp;
  d->freq = freq;
  d->silent = 0;
}

guint tick_detector_feed(TickDetector *d, const gint16 *x, gsize n, gdouble *out, guint max)
{
  const gdouble thr = 0.05 * d->amp;
  guint found = 0;

  for (gsize i = 0; i < n; i++) {
    gdouble v = fabs((gdouble)x[i]);

    if (v < thr) {
      d->silent++;
      continue;
    }
    if (d->silent >= d->rate / 20 && found < max)
      out[found++] = (gdouble)i / d->rate - asin(MIN(1.0, v / d->amp)) / (2 * G_PI * d->freq);
    d->silent = 0;
  }
  return found;
}

gboolean lip_nodes_find(const WfScene *scene, LipNodes *lips)
{
  guint32 up = G_MAXUINT32, lo = G_MAXUINT32;

  for (guint32 i = 0; i < scene->num_nodes; i++) {
    if (!strcmp(scene->nodes[i].name, "UpperLip"))
      up = i;
    if (!strcmp(scene->nodes[i].name, "LowerLip"))
      lo = i;
  }
  if (up == G_MAXUINT32 || lo == G_MAXUINT32 || !scene->nodes[up].num_vertices ||
      !scene->nodes[lo].num_vertices)
    return FALSE;
  lips->up_off = wf_scene_node_offset(scene, up);
  lips->up_n = scene->nodes[up].num_vertices;
  lips->lo_off = wf_scene_node_offset(scene, lo);
  lips->lo_n = scene->nodes[lo].num_vertices;
  return TRUE;
}

gdouble lip_gap(const LipNodes *lips, const float *f)
{
  gdouble up = 0, lo = 0;

  for (guint32 i = 0; i < lips->up_n; i++)
    up += f[3 * (lips->up_off + i) + 1];
  for (guint32 i = 0; i < lips->lo_n; i++)
    lo += f[3 * (lips->lo_off + i) + 1];
  return up / lips->up_n - lo / lips->lo_n;
}

guint mouth_onsets(const gdouble *g, const guint8 *ok, guint n, gdouble step, gdouble open,
                   guint *out, guint max)
{
  guint found = 0;

  for (guint k = 1; k + 6 < n && found < max; k++) {
    gdouble peak = g[k + 1];
    gboolean usable = TRUE;

    for (guint j = k - 1; j <= k + 6 && ok; j++)
      usable &= ok[j] != 0;
    if (!usable)
      continue;
    for (guint j = k + 2; j <= k + 6; j++)
      peak = MAX(peak, g[j]);
    if (g[k + 1] - g[k] > step && g[k] - g[k - 1] <= step && peak - g[k] > open)
      out[found++] = k;
  }
  return found;
}
