/*
 * Rate control for the low-delay profile (docs/ratecontrol.md): a leaky
 * bucket of the target rate, every frame measured and, when it misses,
 * coded again.
 *
 * The bucket (B = bitrate x buffer bits, drained by one budget per frame)
 * is kept within a band around a set point: a frame whose size would leave
 * the bucket outside the band, or overflow it, is coded again at an error
 * corrected from its measured size (the encoder's state is put back
 * first), so the bits of any run of frames differ from its budget by less
 * than the band's width. The error of the first try comes from a model
 * per frame type, log2 bits = lc - alpha log2 error (lc: the last frames'
 * complexity; alpha: measured on the frames coded twice), on a ladder of
 * 2^(1/8). A P-frame keeps the current step while the model lets it (a
 * change costs a table); a new step travels in the P-frame (FORMAT.md
 * "Step change") and is repeated in the next table_repeats coded P-frames.
 * Content that cannot fill the band (a still spell at the finest error
 * allowed) takes the set point down with the bucket rather than repaying
 * the deficit later in a burst; the set point then creeps back to one half.
 * I-frames after the first may take I_EXTRA of the bucket above the set
 * point, paid back by the next P-frames.
 *
 * The segment mode (wf_rate_new_segment) uses the same bucket, band, set
 * point, ladder, model and bracketed tries with a segment in the place of
 * a frame: one error per segment, chosen before the push that codes it
 * and measured after; a segment that leaves the band is coded again
 * (wf_segment_encoder_recode).
 */
#include "frame_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ALPHA 0.6 /* initial slope of the model; then measured */
#define ALPHA_MIN 0.25
#define ALPHA_MAX 3.0
#define RUNG 8.0 /* steps of the error ladder per factor 2 */
/* Encodes of one frame: the first after creation or a reset, the others;
 * more only to keep the bucket from overflowing (at most TRIES_HARD). */
#define TRIES_FIRST 7
#define TRIES 4
#define TRIES_HARD 40
/* Half the band around the set point, a fraction of the bucket (at least
 * BAND_FRAMES budgets): the windows of 1 s of a 1 s bucket then stay within
 * +-2 x 4 %. */
#define BAND 0.04
#define BAND_FRAMES 0.5
/* The first guess aims at the set point over SOFT frames; it keeps the
 * current step unless the model puts that more than KEEP (log2 of the
 * error) away. */
#define SOFT 4.0
#define KEEP 0.25
/* Largest move of the first guess per frame, log2 of the error (UP, DOWN:
 * the first P-frame). */
#define UP 2.0
#define DOWN 1.0
#define MOVE 0.5
/* A frame coded again aims this fraction of the band inside the edge it
 * crossed (nearer the centre: fewer frames coded again, larger changes of
 * the error). */
#define AIM 0.3
/* A P-frame's error stays above 2^-BELOW times its average over 2 s: a
 * still spell is refined, but not without end. */
#define BELOW 8.0
/* Above the band (after an I-frame), at most this many budgets per frame
 * are paid back. */
#define PAYBACK 0.5
/* An I-frame after the first may leave the bucket this fraction above the
 * set point; the P-frames then pay it back. */
#define I_EXTRA 0.1
/* The set point creeps back to one half at this many budgets per frame. */
#define CREEP 0.01
/* Tables (a step change and its repeats) take at most this fraction of
 * the rate when the step changes of its own accord. */
#define COST 0.02
#define STEP_TABLE_BYTES 5.0
#define SMOOTH 0.5 /* weight of the newest frame in the complexity */

struct WfRateControl {
  WfEncoder *enc;
  WfSegmentEncoder *seg; /* the segment mode instead of enc */
  double bitrate, fps, buffer;
  double lmin, lmax; /* log2 of the error bounds */
  double flo;        /* the frame's lower bound */
  double slow;       /* log2 error of the P-frames averaged over ~2 s */
  double fullness;   /* bits in the bucket */
  double setpoint;   /* bits: where the bucket is kept */
  double lc[2];      /* log2 of the complexity c, I and P */
  double alpha[2];   /* -d log2(bits) / d log2(error), I and P */
  int has_c[2];
  double le;             /* log2 of the last P-frame's error (or the initial one) */
  double last_error;     /* error of the last frame coded */
  uint32_t repeats;      /* table repeats after a step change */
  uint32_t repeat;       /* coded P-frames still to repeat the current table */
  uint32_t since_change; /* P-frames since the last step change */
  uint32_t table_id;     /* of the last table sent (has_table) */
  int has_table;
  int started;      /* a frame has been coded */
  uint64_t recoded; /* frames coded again */
  WfEncoder saved;  /* the encoder before the frame being coded */
};

static int bitrate_valid(double b)
{
  return b >= WF_RATE_BITRATE_MIN && b <= WF_RATE_BITRATE_MAX;
}

static int error_valid(float e)
{
  return e == 0.0f || (e >= WF_MAX_ERROR_MIN && e <= WF_MAX_ERROR_MAX);
}

static double clampd(double x, double lo, double hi)
{
  return x < lo ? lo : x > hi ? hi : x;
}

void wf_rate_params_default(WfRateParams *params)
{
  if (!params)
    return;
  params->bitrate = 0.0;
  params->fps = 30.0;
  params->buffer = 1.0;
  params->min_error = 0.0f;
  params->max_error = 0.0f;
  params->table_repeats = WF_RATE_TABLE_REPEATS;
}

static int params_valid(const WfRateParams *p)
{
  return p && bitrate_valid(p->bitrate) && p->fps > 0.0 && p->fps <= WF_RATE_FPS_MAX &&
         p->buffer >= WF_RATE_BUFFER_MIN && p->buffer <= WF_RATE_BUFFER_MAX &&
         error_valid(p->min_error) && error_valid(p->max_error) &&
         !(p->min_error > 0.0f && p->max_error > 0.0f && p->min_error > p->max_error) &&
         p->table_repeats <= WF_RATE_TABLE_REPEATS_MAX;
}

/* A new controller of params p for a model, with the error's bounds
 * (lmin, lmax), the set point and the initial slopes; *ext_out gets the
 * model's largest extent (0 for a flat one). NULL when out of memory. */
static WfRateControl *rate_alloc(const WfScene *scene, const WfRateParams *p, float *ext_out)
{
  WfRateControl *rc = calloc(1, sizeof(*rc));
  if (!rc)
    return NULL;
  rc->bitrate = p->bitrate;
  rc->fps = p->fps;
  rc->buffer = p->buffer;
  rc->repeats = p->table_repeats;
  float lo[3], hi[3], ext = 0.0f;
  wf_scene_bounds(scene, lo, hi);
  for (unsigned i = 0; i < 3; i++)
    ext = hi[i] - lo[i] > ext ? hi[i] - lo[i] : ext;
  double grid_min = wf_ld_min_error(scene);
  double emin = p->min_error > 0.0f ? p->min_error : grid_min;
  double emax = p->max_error > 0.0f ? p->max_error : (ext > 0.0f ? ext : 1.0f);
  if (emin < grid_min)
    emin = grid_min;
  if (emax < emin)
    emax = emin;
  if (emax > WF_MAX_ERROR_MAX)
    emax = WF_MAX_ERROR_MAX;
  rc->lmin = log2(emin);
  rc->lmax = log2(emax);
  rc->setpoint = 0.5 * p->bitrate * p->buffer;
  rc->alpha[0] = rc->alpha[1] = ALPHA;
  *ext_out = ext;
  return rc;
}

WfRateControl *wf_rate_new(WfEncoder *enc, const WfRateParams *p, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfRateControl *rc = NULL;
  float ext = 0.0f;
  if (!enc || !enc->ld || !params_valid(p))
    goto fail;
  st = WF_ERR_NOMEM;
  rc = rate_alloc(enc->scene, p, &ext);
  if (!rc)
    goto fail;
  rc->enc = enc;
  /* A stream under way (a controller started or restarted while playing)
   * goes on from the encoder's error, at the set point; a new one starts a
   * quarter full (the first frame, sized to a quarter, fills it to one
   * half) at 1/4096 of the model's extent. */
  double e0 = (ext > 0.0f ? ext : 1.0f) / 4096.0;
  if (enc->has_prev && enc->max_error > 0.0f)
    e0 = enc->max_error;
  rc->le = clampd(log2(e0), rc->lmin, rc->lmax);
  rc->fullness = enc->has_prev ? rc->setpoint : 0.25 * p->bitrate * p->buffer;
  rc->started = enc->has_prev;
  rc->has_table = enc->has_prev && enc->has_table;
  rc->table_id = enc->ld_table_id;
  rc->slow = rc->le;
  if (status)
    *status = WF_OK;
  return rc;
fail:
  if (status)
    *status = st;
  return NULL;
}

void wf_rate_free(WfRateControl *rc)
{
  free(rc);
}

int wf_rate_set_bitrate(WfRateControl *rc, double bitrate)
{
  if (!rc || !bitrate_valid(bitrate))
    return WF_ERR_BAD_ARG;
  /* The fullness keeps its fraction of the buffer: the new rate holds from
   * the next frame, not after the old backlog drained. */
  rc->fullness *= bitrate / rc->bitrate;
  rc->setpoint *= bitrate / rc->bitrate;
  rc->bitrate = bitrate;
  return WF_OK;
}

float wf_rate_error(const WfRateControl *rc)
{
  return rc ? (float)rc->last_error : 0.0f;
}

double wf_rate_fullness(const WfRateControl *rc)
{
  return rc ? rc->fullness / (rc->bitrate * rc->buffer) : 0.0;
}

uint64_t wf_rate_recoded(const WfRateControl *rc)
{
  return rc ? rc->recoded : 0;
}

/* The rung of the error ladder at or above log2 error l, within
 * [rc->flo, rc->lmax]. */
static double ladder(const WfRateControl *rc, double l)
{
  return clampd(ceil(l * RUNG - 1e-9) / RUNG, rc->flo, rc->lmax);
}

/* The bucket after a frame or segment of bits, drained by budget. */
static void bucket_add(WfRateControl *rc, double bits, double budget)
{
  rc->fullness += bits - budget;
  if (rc->fullness < 0.0)
    rc->fullness = 0.0;
  if (!rc->started && rc->fullness < rc->setpoint) {
    /* The bucket's initial fullness is the decoder's start-up delay: a
     * small first frame (such as the reference pose itself) leaves it at
     * the set point rather than below it, to be filled in a burst. */
    rc->fullness = rc->setpoint;
  }
  rc->started = 1;
}

/* The complexity of type ft from a unit of log2 bits lb (per frame) at
 * log2 error le, smoothed over a few units. */
static void model_add(WfRateControl *rc, int ft, double lb, double le)
{
  double lc = lb + rc->alpha[ft] * le;
  rc->lc[ft] = rc->has_c[ft] ? (1.0 - SMOOTH) * rc->lc[ft] + SMOOTH * lc : lc;
  rc->has_c[ft] = 1;
}

/* The average error over ~2 s, after frames coded at log2 error le. */
static void slow_add(WfRateControl *rc, double le, double frames)
{
  double w = frames / (2.0 * rc->fps);
  w = w > 1.0 ? 1.0 : w;
  rc->slow = (1.0 - w) * rc->slow + w * le;
}

/* The set point after a unit of budget bits (not a key unit): down with a
 * bucket the content could not fill, then back to one half. */
static void setpoint_follow(WfRateControl *rc, int key, double band, double budget)
{
  const double size = rc->bitrate * rc->buffer;
  if (!key && rc->fullness < rc->setpoint - band)
    rc->setpoint = rc->fullness + band;
  rc->setpoint += clampd(0.5 * size - rc->setpoint, -CREEP * budget, CREEP * budget);
}

/* Codes the frame at log2 error le. The encoder's state before it is in
 * rc->saved (wf_encoder_keep): undo() puts it back. */
static int code(WfRateControl *rc, double le, const float *frame, uint8_t *out,
                size_t capacity, size_t *written, WfFrameInfo *fi)
{
  int st = wf_encoder_set_frame_max_error(rc->enc, (float)exp2(le));
  if (st)
    return st;
  return wf_encoder_encode(rc->enc, frame, out, capacity, written, fi);
}

static void undo(WfRateControl *rc)
{
  wf_encoder_rewind(rc->enc, &rc->saved);
}

/* The tries of one frame: the largest error that came out too large and
 * the smallest that came out too small bound the next. */
typedef struct Tries {
  double big_le, small_le; /* log2 errors; -INF / +INF when none */
  double le1, lb1;         /* the last non-EMPTY try: log2 error, log2 bits */
  int has1;
  double alpha;         /* the slope measured on this frame, else the model's */
  double best_le, miss; /* the try nearest the band within the room, how far */
} Tries;

/* The next error to try, aiming at bits want, or NAN when no rung is left
 * between the bounds. */
static double next_error(const WfRateControl *rc, const Tries *t, double le, double bits,
                         int empty, double want)
{
  double next;
  if (empty) {
    next = le - 1.0; /* finer: the motion is below the bound */
  } else {
    next = le + (log2(bits) - log2(want)) / t->alpha;
  }
  next = ladder(rc, next);
  /* strictly between the bounds, on the ladder */
  const double lo = t->big_le + 0.5 / RUNG, hi = t->small_le - 0.5 / RUNG;
  if (lo > hi)
    return NAN;
  if (next < lo)
    next = ceil(lo * RUNG - 1e-9) / RUNG;
  if (next > hi)
    next = floor(hi * RUNG + 1e-9) / RUNG;
  if (next < lo - 1e-9 || next > hi + 1e-9 || next < rc->flo - 1e-9 || next > rc->lmax + 1e-9)
    return NAN;
  return next;
}

/* One try at log2 error le came out at bits: the slope of model ft from
 * the last two tries (unless the frame was EMPTY: its bits say nothing of
 * it) and, outside the band [lo, hi], the bound the try sets and the try
 * nearest the band within the room. Returns 1 too large, -1 too small
 * (never for a key frame: an I-frame only ever gets coarser), 0 in the
 * band. */
static int tries_add(WfRateControl *rc, Tries *t, int ft, double le, double bits, int empty,
                     int key, double lo, double hi, double room)
{
  if (!empty) {
    const double lb = log2(bits);
    if (t->has1 && fabs(le - t->le1) >= 0.5 / RUNG) {
      t->alpha = clampd((t->lb1 - lb) / (le - t->le1), ALPHA_MIN, ALPHA_MAX);
      rc->alpha[ft] = 0.5 * rc->alpha[ft] + 0.5 * t->alpha;
    }
    t->le1 = le;
    t->lb1 = lb;
    t->has1 = 1;
  }
  const int too_big = bits > hi, too_small = !key && bits < lo;
  if (!too_big && !too_small)
    return 0;
  const double miss = too_big ? bits - hi : lo - bits;
  if (bits <= room && miss < t->miss) {
    t->miss = miss;
    t->best_le = le;
  }
  if (too_big)
    t->big_le = le;
  else
    t->small_le = le;
  return too_big ? 1 : -1;
}

int wf_rate_encode(WfRateControl *rc, const float *frame, uint8_t *out, size_t capacity,
                   size_t *written, WfFrameInfo *info)
{
  if (!rc || !rc->enc || !frame || !out || !written)
    return WF_ERR_BAD_ARG;
  WfEncoder *enc = rc->enc;
  const double budget = rc->bitrate / rc->fps, size = rc->bitrate * rc->buffer;
  const int key = wf_encoder_next_is_key(enc), first = !enc->has_prev;
  const int ft = key ? 0 : 1;
  double band = fmax(BAND * size, BAND_FRAMES * budget);
  band = fmin(band, 0.45 * size);
  /* Largest bits without overflow. */
  const double room = size - rc->fullness + budget;
  /* The window of sizes a frame may take: [lo, hi], aiming at want. */
  double lo, hi, want;
  if (first) {
    /* Nothing to predict from: a quarter of the bucket (a coarser error if
     * it does not fit; never finer than the error it started from: a small
     * first frame, such as the reference pose itself, says nothing about
     * the motion to come). */
    want = fmax(0.25 * size, budget);
    lo = 0.0;
    hi = 1.25 * want;
  } else if (key) {
    want = budget + (rc->setpoint - rc->fullness) + I_EXTRA * size;
    want = clampd(want, budget, room);
    lo = 0.0;
    hi = 1.25 * want;
  } else {
    /* The bucket after the frame within the band; above it (after an
     * I-frame), PAYBACK budgets nearer. */
    const double f = rc->fullness;
    hi = fmax(rc->setpoint + band, f - PAYBACK * budget) - f + budget;
    lo = fmax(rc->setpoint - band - f + budget, 0.0);
    want = clampd(budget + rc->setpoint - f, lo, hi);
  }
  hi = fmin(hi, room);
  lo = fmin(lo, hi);

  rc->flo = rc->lmin;
  if (!key)
    rc->flo = clampd(ceil((rc->slow - BELOW) * RUNG - 1e-9) / RUNG, rc->lmin, rc->lmax);

  /* The first guess. */
  double le = rc->le;
  if (key) {
    if (rc->has_c[0])
      le = fmax(le, (rc->lc[0] - log2(want)) / rc->alpha[0]);
  } else if (rc->has_c[1]) {
    /* The model at the current error says the last frames' size; the
     * error moves (by at most MOVE) when that would take the bucket away
     * from the set point over SOFT frames. */
    double soft =
        clampd(budget + (rc->setpoint - rc->fullness) / SOFT, budget / 4.0, 2.0 * budget);
    double pred = rc->lc[1] - rc->alpha[1] * rc->le; /* log2 bits */
    double d = (pred - log2(soft)) / rc->alpha[1];
    double after = rc->fullness + exp2(pred) - budget;
    /* A step change costs its table and the repeats: not more often than
     * every gap frames, unless the model says the frame leaves the band. */
    double gap = (double)(1u + rc->repeats) * 8.0 * STEP_TABLE_BYTES / (COST * budget);
    if (fabs(d) > KEEP && (rc->since_change >= gap || fabs(after - rc->setpoint) > band))
      le = rc->le + clampd(d, -MOVE, MOVE);
  } else if (rc->has_c[0]) {
    /* The first P-frame: a tenth of the I-frame's complexity (a guess the
     * measurement corrects). */
    le = clampd((rc->lc[0] - log2(10.0) - log2(want)) / rc->alpha[0], rc->le - DOWN,
                rc->le + UP);
  }
  le = ladder(rc, le);

  /* The table repeat (FORMAT.md "Step change") of a plain P-frame. */
  enc->ld_repeat = rc->repeat > 0;
  wf_encoder_keep(enc, &rc->saved);
  const double alpha = rc->alpha[ft];
  const uint64_t recoded = rc->recoded;
  Tries t = {-INFINITY, INFINITY, 0, 0, 0, rc->alpha[ft], 0, INFINITY};
  const int tries = first ? TRIES_FIRST : TRIES;
  WfFrameInfo fi;
  size_t n = 0;
  double bits = 0;
  for (int i = 0, last = 0;; i++) {
    int st = code(rc, le, frame, out, capacity, &n, &fi);
    if (st) {
      undo(rc);
      enc->ld_repeat = 0;
      rc->alpha[ft] = alpha;
      rc->recoded = recoded;
      return st;
    }
    bits = 8.0 * (double)n;
    const int empty = fi.type == WF_FRAME_EMPTY;
    const int side = tries_add(rc, &t, ft, le, bits, empty, key, lo, hi, room);
    if (!side || last)
      break;
    /* Aimed inside the band, near the edge it crossed: the least change. */
    const double m = AIM * (hi - lo);
    const double aim = key ? want : side > 0 ? hi - m : lo + m;
    double next = next_error(rc, &t, le, bits, empty, aim);
    if (key && next < le)
      next = NAN;
    if (i + 1 >= TRIES_HARD)
      break;
    if (isnan(next) || next == le || i + 1 >= tries) {
      /* No rung or try left: the try nearest the band (coded again if it
       * was not the last), unless every try overflows the bucket. */
      if (t.miss < INFINITY) {
        if (t.best_le == le)
          break;
        next = t.best_le;
        last = 1;
      } else if (le >= rc->lmax) {
        break;
      } else {
        next = ladder(rc, le + 1.0 / RUNG);
      }
    }
    undo(rc);
    rc->recoded++;
    le = next;
  }

  enc->ld_repeat = 0; /* for this frame only */
  bucket_add(rc, bits, budget);
  rc->last_error = exp2(le);
  if (fi.type != WF_FRAME_EMPTY)
    model_add(rc, ft, log2(bits), le);
  /* EMPTY frames say nothing about the error's rate. */
  if (fi.type == WF_FRAME_P || (fi.type == WF_FRAME_I && !rc->has_c[1]))
    rc->le = le;
  if (fi.type == WF_FRAME_P)
    slow_add(rc, le, 1.0);
  setpoint_follow(rc, key, band, budget);
  /* The table repeats: a new table id on a P-frame is a step change. */
  if (fi.type == WF_FRAME_I) {
    rc->repeat = 0;
  } else if (fi.type == WF_FRAME_P) {
    const uint32_t tid = enc->ld_table_id;
    if (rc->has_table && tid != rc->table_id) {
      rc->repeat = rc->repeats;
      rc->since_change = 0;
    } else if (rc->repeat > 0) {
      rc->repeat--;
    }
  }
  if (!key)
    rc->since_change++;
  if (fi.type != WF_FRAME_EMPTY) {
    rc->table_id = enc->ld_table_id;
    rc->has_table = 1;
  }
  *written = n;
  if (info)
    *info = fi;
  return WF_OK;
}

/* ------------------------------------------------------- segment mode */

/* Codings of one segment: the first (nothing to predict from), the
 * others. A segment's cost depends on the basis it can keep, which the
 * model does not see: coded once, segments came out at 42-318 % of their
 * budget on chickenCrossing, with up to 3 codings at 80-106 %, for 2-3
 * times the encoding time (docs/ratecontrol.md "Segment mode"). */
#define SEG_TRIES_FIRST 6
#define SEG_TRIES 3
/* The first try aims at the set point over this many segments. */
#define SEG_SOFT 2.0
/* Largest move of the first try from the last segment's error (log2). */
#define SEG_MOVE 1.0

WfRateControl *wf_rate_new_segment(WfSegmentEncoder *enc, const WfScene *scene,
                                   const WfRateParams *p, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfRateControl *rc = NULL;
  float ext = 0.0f;
  if (!enc || !scene || !params_valid(p))
    goto fail;
  st = WF_ERR_NOMEM;
  rc = rate_alloc(scene, p, &ext);
  if (!rc)
    goto fail;
  rc->seg = enc;
  /* from the encoder's error (the automatic one, max-error, or what a
   * controller before this one left), the bucket at the set point */
  rc->le = clampd(log2(wf_segment_encoder_get_max_error(enc)), rc->lmin, rc->lmax);
  rc->fullness = rc->setpoint;
  rc->slow = rc->le;
  if (status)
    *status = WF_OK;
  return rc;
fail:
  if (status)
    *status = st;
  return NULL;
}

/* The window of sizes (bits) a segment of n frames may take, [*lo, *hi],
 * the size aimed at, and the band around the set point. */
static void seg_window(const WfRateControl *rc, uint32_t n, double *lo, double *hi,
                       double *want, double *band)
{
  const double budget = n * rc->bitrate / rc->fps, size = rc->bitrate * rc->buffer;
  const double room = size - rc->fullness + budget;
  double b = fmax(BAND * size, BAND_FRAMES * rc->bitrate / rc->fps);
  b = fmin(b, 0.45 * size);
  if (!rc->has_c[1]) {
    /* nothing to predict from: within a quarter of the budget */
    *want = budget;
    *lo = 0.75 * budget;
    *hi = 1.25 * budget;
  } else {
    const double f = rc->fullness;
    *hi = fmax(rc->setpoint + b, f - PAYBACK * budget) - f + budget;
    *lo = fmax(rc->setpoint - b - f + budget, 0.0);
    *want = clampd(budget + rc->setpoint - f, *lo, *hi);
  }
  *hi = fmin(*hi, room);
  *lo = fmin(*lo, *hi);
  *band = b;
}

/* The error of the first try of a segment of n frames (log2). */
static double seg_guess(WfRateControl *rc, uint32_t n)
{
  const double budget = rc->bitrate / rc->fps;
  rc->flo = clampd(ceil((rc->slow - BELOW) * RUNG - 1e-9) / RUNG, rc->lmin, rc->lmax);
  if (!rc->has_c[1])
    return ladder(rc, rc->le);
  /* the bucket back to the set point over SEG_SOFT segments */
  double soft = n * budget + (rc->setpoint - rc->fullness) / SEG_SOFT;
  soft = clampd(soft, n * budget / 4.0, 2.0 * n * budget);
  /* at most SEG_MOVE from the last segment's error: the cost of a
   * segment depends on the basis it can keep, which the model does not
   * know */
  const double le = (rc->lc[1] - log2(soft / n)) / rc->alpha[1];
  return ladder(rc, clampd(le, rc->le - SEG_MOVE, rc->le + SEG_MOVE));
}

/* The segment of n frames the encoder just coded at log2 error le:
 * measured, coded again while it leaves its window, then counted. */
static int seg_measure(WfRateControl *rc, uint32_t n, double le)
{
  WfSegmentEncoder *enc = rc->seg;
  double lo, hi, want, band;
  seg_window(rc, n, &lo, &hi, &want, &band);
  const int first = !rc->has_c[1];
  const int tries = first ? SEG_TRIES_FIRST : SEG_TRIES;
  const double room = rc->bitrate * rc->buffer - rc->fullness + n * rc->bitrate / rc->fps;
  Tries t = {-INFINITY, INFINITY, 0, 0, 0, rc->alpha[1], 0, INFINITY};
  double bits = 0;
  for (int i = 0, last = 0;; i++) {
    bits = 8.0 * (double)wf_segment_encoder_pending_bytes(enc);
    const int side = tries_add(rc, &t, 1, le, bits, 0, 0, lo, hi, room);
    if (!side || last)
      break;
    const double m = AIM * (hi - lo);
    double next = next_error(rc, &t, le, bits, 0, side > 0 ? hi - m : lo + m);
    if (isnan(next) || next == le || i + 1 >= tries) {
      /* the try nearest the window, unless it was this one */
      if (t.miss == INFINITY || t.best_le == le)
        break;
      next = t.best_le;
      last = 1;
    }
    int st = wf_segment_encoder_set_max_error(enc, (float)exp2(next));
    if (!st)
      st = wf_segment_encoder_recode(enc);
    if (st)
      return st;
    rc->recoded++;
    le = next;
  }
  const double budget = n * rc->bitrate / rc->fps;
  bucket_add(rc, bits, budget);
  rc->last_error = exp2(le);
  model_add(rc, 1, log2(bits / n), le);
  rc->le = le;
  slow_add(rc, le, n);
  setpoint_follow(rc, 0, band, budget);
  return WF_OK;
}

/* Sets the error of the segment being held as if it were coded with n
 * frames; the push or flush after it codes it when it completes. */
static int seg_prepare(WfRateControl *rc, uint32_t n, double *le)
{
  *le = seg_guess(rc, n);
  return wf_segment_encoder_set_max_error(rc->seg, (float)exp2(*le));
}

int wf_rate_push(WfRateControl *rc, const float *frame)
{
  if (!rc || !rc->seg || !frame || wf_segment_encoder_pending(rc->seg))
    return WF_ERR_BAD_ARG;
  const uint32_t n = wf_segment_encoder_held(rc->seg) + 1u;
  double le;
  int st = seg_prepare(rc, n, &le);
  if (!st)
    st = wf_segment_encoder_push(rc->seg, frame);
  if (st || !wf_segment_encoder_pending(rc->seg))
    return st;
  return seg_measure(rc, n, le);
}

int wf_rate_flush(WfRateControl *rc)
{
  if (!rc || !rc->seg || wf_segment_encoder_pending(rc->seg))
    return WF_ERR_BAD_ARG;
  const uint32_t n = wf_segment_encoder_held(rc->seg);
  if (!n)
    return WF_OK;
  double le;
  int st = seg_prepare(rc, n, &le);
  if (!st)
    st = wf_segment_encoder_flush(rc->seg);
  if (st || !wf_segment_encoder_pending(rc->seg))
    return st;
  return seg_measure(rc, n, le);
}
