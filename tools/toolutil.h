/* What the command-line tools and benchmarks share: clocks, the median of
 * several runs, JSON output, and progress on stderr. */
#ifndef WF_TOOLS_TOOLUTIL_H
#define WF_TOOLS_TOOLUTIL_H

#include <stddef.h>
#include <stdio.h>

/* CPU time of the calling thread, in seconds: the machine may be shared,
 * and waiting for a core is not the codec's time. */
double wf_tool_cpu_seconds(void);
/* Monotonic wall-clock time, in seconds. */
double wf_tool_wall_seconds(void);

/* The median of n > 0 values (the mean of the middle two for even n);
 * sorts v ascending, so v[0] and v[n - 1] are then the extremes. */
double wf_tool_median(double *v, size_t n);

/* s as a JSON string, quoted and escaped. */
void wf_tool_json_string(FILE *f, const char *s);
/* v with that many decimals (printf "%.*f"), or null when it is not finite
 * (JSON has no NaN). */
void wf_tool_json_number(FILE *f, double v, int decimals);

/* Progress of long runs on stderr: percent done and time left. */
typedef struct WfProgress {
  int on;         /* printing at all */
  int tty;        /* stderr is a terminal: one line rewritten in place */
  double start;   /* seconds, monotonic */
  double last;    /* last print */
  int last_tenth; /* not a terminal: last 10% step printed */
  char label[32];
} WfProgress;

/* On when `force` (a --progress option) or when stderr is a terminal. */
void wf_progress_start(WfProgress *p, const char *label, int force);
/* done of total units: on a terminal at most 4 updates per second, else a
 * line per 10%. Not thread safe: callers serialise. */
void wf_progress_update(WfProgress *p, double done, double total);
/* Ends the line (a terminal) after a last 100%. */
void wf_progress_done(WfProgress *p);
/* wf_progress_update for a callback taking a void * (a WfSequenceProgress
 * of wf_sequence_load, with the WfProgress as user data). */
void wf_progress_callback(void *progress, double done, double total);

#endif
