/* Progress of long tool runs on stderr (progress.h). */
#include "progress.h"

#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double) ts.tv_sec + ts.tv_nsec * 1e-9;
}

void wf_progress_start(WfProgress *p, const char *label, int force)
{
  memset(p, 0, sizeof *p);
  p->tty = isatty(STDERR_FILENO);
  p->on = force || p->tty;
  p->start = p->last = now();
  p->last_tenth = -1;
  snprintf(p->label, sizeof p->label, "%s", label);
}

static void print(WfProgress *p, double frac, double t)
{
  double elapsed = t - p->start;
  char left[32] = "";
  if (frac > 0 && frac < 1) {
    long s = (long) (elapsed * (1 - frac) / frac + 0.5);
    snprintf(left, sizeof left, ", %ld:%02ld left", s / 60, s % 60);
  }
  fprintf(stderr, "%s%s: %3.0f%%%s%s", p->tty ? "\r" : "", p->label, 100 * frac, left,
          p->tty ? "\033[K" : "\n");
  fflush(stderr);
}

void wf_progress_update(WfProgress *p, double done, double total)
{
  if (!p->on || !(total > 0))
    return;
  double frac = done / total;
  frac = frac < 0 ? 0 : frac > 1 ? 1 : frac;
  double t = now();
  if (p->tty) {
    if (t - p->last < 0.25 && frac < 1)
      return;
  } else {
    int tenth = (int) (frac * 10);
    if (tenth <= p->last_tenth)
      return;
    p->last_tenth = tenth;
  }
  p->last = t;
  print(p, frac, t);
}

void wf_progress_done(WfProgress *p)
{
  if (!p->on)
    return;
  if (!p->tty && p->last_tenth >= 10)
    return;
  print(p, 1.0, now());
  if (p->tty)
    fputc('\n', stderr);
  p->on = 0;
}
