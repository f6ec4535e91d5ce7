/* Progress of long tool runs on stderr: percent done and time left. */
#ifndef WF_TOOLS_PROGRESS_H
#define WF_TOOLS_PROGRESS_H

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

#endif
