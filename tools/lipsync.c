/* The lip-sync analysis of a wfnetlab session (lipsync.h). */
#include "lipsync.h"

#include <math.h>
#include <string.h>


void lipsync_analyse(const LipSyncInput *s, LipSync *ls)
{
  const guint n = s->n, fps = s->fps;
  gdouble *g0 = g_new(gdouble, MAX(n, 1));
  float *orig = g_new(float, 3 * wf_synth_scene(s->synth)->num_vertices);
  guint on0[LIPSYNC_MAX_ONSETS], on[LIPSYNC_MAX_ONSETS], n0, n1;
  double sched[LIPSYNC_MAX_ONSETS];
  gdouble step, open, maxg = 0, ming = G_MAXDOUBLE;
  gdouble skew = 0;
  const long k0 = (long)s->k0;

  memset(ls, 0, sizeof *ls);
  for (guint k = 0; k < n; k++) {
    wf_synth_frame(s->synth, k + s->k0, orig);
    g0[k] = lip_gap(s->lips, orig);
    maxg = MAX(maxg, g0[k]);
    ming = MIN(ming, g0[k]);
  }
  /* thresholds from the original track: a rise of 0.2% of the full opening
   * between two frames starts an opening; 20% within 6 frames confirms it */
  step = 0.002 * (maxg - ming);
  open = 0.2 * (maxg - ming);
  n0 = mouth_onsets(g0, NULL, n, step, open, on0, LIPSYNC_MAX_ONSETS);
  ls->scheduled =
      wf_synth_mouth_openings(s->synth, (double)n / fps, sched, LIPSYNC_MAX_ONSETS);
  /* the detector itself must find the schedule on the originals */
  for (guint i = 0; i < n0; i++) {
    gboolean hit = FALSE;

    for (guint j = 0; j < MIN(ls->scheduled, LIPSYNC_MAX_ONSETS); j++)
      hit |= lround(sched[j] * fps) - k0 == (long)on0[i];
    ls->schedule_errors += !hit;
  }
  for (guint j = 0; j < MIN(ls->scheduled, LIPSYNC_MAX_ONSETS); j++) {
    long f = lround(sched[j] * fps) - k0;
    gboolean found = FALSE;

    if (f < 1 || f + 6 >= (long)n)
      continue;
    for (guint i = 0; i < n0; i++)
      found |= on0[i] == (guint)f;
    ls->schedule_errors += !found;
  }

  n1 = mouth_onsets(s->gap, s->clean, n, step, open, on, LIPSYNC_MAX_ONSETS);
  ls->mouth = n1;
  ls->ticks = s->ticks;
  /* the schedule at the sender: mesh frame k (synth frame k + k0) at
   * t0_mesh + k / fps, ticks on the grid through the first tick onset
   * actually produced; the mesh grid's origin is where synth frame 0 is */
  if (!isnan(s->t0_mesh) && !isnan(s->tx_tick)) {
    gdouble t0 = s->t0_mesh - (gdouble)k0 / fps;

    skew = t0 - (s->tx_tick - WF_SYNTH_SYLLABLE_INTERVAL *
                                  round((s->tx_tick - t0) / WF_SYNTH_SYLLABLE_INTERVAL));
  }
  ls->skew = skew * 1000;
  for (guint i = 0; i < n1; i++) {
    guint k = on[i], best = G_MAXUINT;
    gboolean scheduled = FALSE;
    gdouble d_ntp, d_rt, d_av;

    for (guint j = 0; j < MIN(ls->scheduled, LIPSYNC_MAX_ONSETS); j++)
      scheduled |= lround(sched[j] * fps) - k0 == (long)k;
    if (!scheduled)
      ls->schedule_errors++;
    if (isnan(s->ntp_m[k]) || isnan(s->rt_m[k]))
      continue;
    for (guint j = 0; j < s->ticks; j++)
      if (best == G_MAXUINT ||
          fabs(s->tick_ntp[j] - s->ntp_m[k]) < fabs(s->tick_ntp[best] - s->ntp_m[k]))
        best = j;
    if (best == G_MAXUINT || fabs(s->tick_ntp[best] - s->ntp_m[k]) > 0.15)
      continue;
    /* at the sender: both onsets on the same 0.3 s grid, ground truth 0
     * (the grid offset is reported apart, never taken off) */
    d_ntp = (s->ntp_m[k] - s->tick_ntp[best]) * 1000;
    /* at the receiver: when the two are played, relative to when the
     * sender says they happened */
    d_rt = ((s->rt_m[k] - s->tick_rt[best]) - (s->ntp_m[k] - s->tick_ntp[best])) * 1000;
    /* what a viewer sees: mouth against tick as played */
    d_av = (s->rt_m[k] - s->tick_rt[best]) * 1000;
    {
      const guint part = k >= (guint)MAX(s->first_k, 0) + 3 * fps;

      ls->part_n[part]++;
      ls->part_sum[part] += d_av;
      ls->part_sq[part] += d_av * d_av;
      ls->part_max[part] = MAX(ls->part_max[part], fabs(d_av));
      if (g_getenv("WFNETLAB_ONSETS"))
        g_print("onset: frame %u played at %.3f s, mouth - tick %+.2f ms\n", k, s->rt_m[k],
                d_av);
    }
    ls->matched++;
    ls->av_mean += d_av;
    ls->av_max = MAX(ls->av_max, fabs(d_av));
    d_av = (s->rt_c[k] - s->tick_rt[best]) * 1000;
    ls->jb_mean += d_av;
    ls->jb_max = MAX(ls->jb_max, fabs(d_av));
    ls->sender_mean += d_ntp;
    ls->play_mean += d_rt;
    ls->sender_max = MAX(ls->sender_max, fabs(d_ntp));
    ls->play_max = MAX(ls->play_max, fabs(d_rt));
  }
  if (ls->matched) {
    ls->sender_mean /= ls->matched;
    ls->play_mean /= ls->matched;
    ls->av_mean /= ls->matched;
    ls->jb_mean /= ls->matched;
  }
  g_free(g0);
  g_free(orig);
}
