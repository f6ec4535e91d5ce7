/*
 * The lip-sync analysis of a wfnetlab session: mouth-opening onsets in the
 * decoded talking head against audio tick onsets, at the sender (NTP), at
 * the receiver (running time minus NTP) and as played, from what the
 * session recorded per sender frame and per tick.
 */
#ifndef WF_TOOLS_LIPSYNC_H
#define WF_TOOLS_LIPSYNC_H

#include <glib.h>

#include "onsets.h"
#include "wireframe.h"

G_BEGIN_DECLS

#define LIPSYNC_MAX_ONSETS 512

/* A session's record; arrays indexed by sender frame k < n, NAN (or 0 in
 * clean) where unknown. */
typedef struct {
  WfSynth *synth; /* the sender's talking head */
  const LipNodes *lips;
  guint fps;
  guint n;                           /* sender frames 0..n-1 recorded */
  guint64 k0;                        /* synth frame of sender frame 0 */
  gint64 first_k;                    /* first decoded sender frame */
  const gdouble *gap;                /* decoded lip gap */
  const guint8 *clean;               /* decoded from its own data, no loss before */
  const gdouble *ntp_m;              /* the frame's sender NTP time, s */
  const gdouble *rt_m;               /* its running time as played, s */
  const gdouble *rt_c;               /* its coded frame's running time, s */
  const gdouble *tick_ntp, *tick_rt; /* tick onsets: NTP, as played, s */
  guint ticks;
  gdouble t0_mesh; /* sender PTS of frame 0, s, NAN unknown */
  gdouble tx_tick; /* first tick onset at the sender, s, NAN */
} LipSyncInput;

typedef struct {
  guint scheduled, mouth, ticks, matched;
  gdouble sender_mean, sender_max; /* NTP(mouth) - NTP(tick), ms */
  gdouble play_mean, play_max;     /* receiver running-time offset, ms */
  gdouble av_mean, av_max;         /* mouth - tick as played, ms */
  gdouble jb_mean, jb_max;         /* the same with the coded frame's PTS */
  guint schedule_errors;           /* detected onsets off the schedule */
  gdouble skew;                    /* sender: mesh grid - tick grid, ms */
  /* as played, split at 3 s: [0] onsets in the first 3 s, [1] after */
  guint part_n[2];
  gdouble part_sum[2], part_sq[2], part_max[2];
} LipSync;

/* Matches each decoded mouth onset with the nearest tick (within 0.15 s of
 * NTP time) and sums up the offsets; onsets the detector finds off the
 * synth's schedule, on the originals or the decoded frames, are counted in
 * schedule_errors. With WFNETLAB_ONSETS set, prints each matched onset. */
void lipsync_analyse(const LipSyncInput *in, LipSync *ls);

G_END_DECLS

#endif
