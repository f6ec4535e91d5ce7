/* What the tools share (toolutil.h). */
#include "toolutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* ------------------------------------------------------------- clocks */

double wf_tool_cpu_seconds(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

double wf_tool_wall_seconds(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int compare_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double wf_tool_median(double *v, size_t n)
{
  if (n == 0)
    return NAN;
  qsort(v, n, sizeof *v, compare_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* --------------------------------------------------------------- JSON */

void wf_tool_json_string(FILE *f, const char *s)
{
  fputc('"', f);
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p == '"' || *p == '\\')
      fprintf(f, "\\%c", *p);
    else if (*p < 0x20)
      fprintf(f, "\\u%04x", *p);
    else
      fputc(*p, f);
  }
  fputc('"', f);
}

void wf_tool_json_number(FILE *f, double v, int decimals)
{
  if (isfinite(v))
    fprintf(f, "%.*f", decimals, v);
  else
    fputs("null", f);
}

/* ----------------------------------------------------------- progress */

static double now(void)
{
  return wf_tool_wall_seconds();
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
    long s = (long)(elapsed * (1 - frac) / frac + 0.5);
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
    int tenth = (int)(frac * 10);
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

void wf_progress_callback(void *progress, double done, double total)
{
  wf_progress_update(progress, done, total);
}
