/*
 * Rate control for the low-delay profile (docs/profile-study.md, "Rate
 * control"): a leaky bucket of the target rate and a per-frame error target.
 *
 * The profile's frame size is a smooth, monotone function of max_error,
 * close to bits = c * e^-ALPHA with ALPHA 0.27-0.45 on the test sequences
 * (c: the frame's complexity). Each frame gets a bit target from the
 * bucket (the budget plus the distance of the fullness from one half,
 * closed over half the buffer's delay); the error is the model's answer
 * with c measured on the last frames of the same type, quantised to steps
 * of 2^(1/8) (so a P-frame carries a new step only when the target moves
 * by one) and changed by at most a factor 2 per frame. The first frame
 * after creation or a reset has no reference and is coded again with a
 * corrected error (at most RETRIES times) until it fits a quarter of the
 * buffer. The error never leaves [min_error, max_error], whose lower end
 * is at least the smallest error the profile's grid holds, so every frame
 * keeps its bound.
 */
#include "frame_internal.h"

#include <math.h>
#include <stdlib.h>

#define ALPHA 0.35 /* initial slope; then measured */
#define ALPHA_MIN 0.35
#define ALPHA_MAX 2.0
#define RUNG 8.0 /* steps of the error ladder per factor 2 */
#define RETRIES 6
/* Largest change of log2(error) per frame: fast up (a burst of motion must
 * not overflow the bucket), slow down (the onset of motion after a still
 * spell is cheap and would pull the error far below what the motion can
 * be coded at). */
#define UP 1.0
#define DOWN 0.25
#define SETTLE 2.0
#define SMOOTH 0.6 /* weight of the newest frame in the complexity */
/* And from its average over about 2 s: a still spell or a burst moves the
 * error by at most these (log2) from it. */
#define BELOW 1.5
#define ABOVE 3.0

struct WfRateControl {
  WfEncoder *enc;
  double bitrate, fps, buffer;
  double lmin, lmax; /* log2 of the error bounds */
  double fullness;   /* bits in the bucket */
  double lc[2];      /* log2 of the complexity c, I and P */
  int has_c[2];
  double le;        /* log2 of the last P-frame's error (or the initial one) */
  double slow;      /* log2 error of the P-frames averaged over ~2 s */
  double alpha;     /* -d log2(bits) / d log2(error) of P-frames, measured */
  double lb, lb_le; /* log2 of the last P-frame's bits and error (has_lb) */
  int has_lb;
  double last_error; /* error of the last frame coded */
};

static int bitrate_valid(double b)
{
  return b >= WF_RATE_BITRATE_MIN && b <= WF_RATE_BITRATE_MAX;
}

static int error_valid(float e)
{
  return e == 0.0f || (e >= WF_MAX_ERROR_MIN && e <= WF_MAX_ERROR_MAX);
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
}

WfRateControl *wf_rate_new(WfEncoder *enc, const WfRateParams *p, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfRateControl *rc = NULL;
  if (!enc || !enc->ld || !p || !bitrate_valid(p->bitrate) || !(p->fps > 0.0) ||
      p->fps > WF_RATE_FPS_MAX || !(p->buffer >= WF_RATE_BUFFER_MIN) ||
      p->buffer > WF_RATE_BUFFER_MAX || !error_valid(p->min_error) ||
      !error_valid(p->max_error) ||
      (p->min_error > 0.0f && p->max_error > 0.0f && p->min_error > p->max_error))
    goto fail;
  st = WF_ERR_NOMEM;
  rc = calloc(1, sizeof(*rc));
  if (!rc)
    goto fail;
  rc->enc = enc;
  rc->bitrate = p->bitrate;
  rc->fps = p->fps;
  rc->buffer = p->buffer;
  float lo[3], hi[3], ext = 0.0f;
  wf_scene_bounds(enc->scene, lo, hi);
  for (unsigned i = 0; i < 3; i++)
    ext = hi[i] - lo[i] > ext ? hi[i] - lo[i] : ext;
  double grid_min = wf_ld_min_error(enc->scene);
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
  double e0 = (ext > 0.0f ? ext : 1.0f) / 4096.0;
  rc->le = log2(e0);
  rc->le = rc->le < rc->lmin ? rc->lmin : rc->le > rc->lmax ? rc->lmax : rc->le;
  /* a quarter full: the first frame, sized to a quarter, fills it to one half */
  rc->fullness = 0.25 * p->bitrate * p->buffer;
  rc->alpha = ALPHA;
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

static double clampd(double x, double lo, double hi)
{
  return x < lo ? lo : x > hi ? hi : x;
}

/* The rung of the error ladder at or above log2 error l, within the bounds. */
static double ladder(const WfRateControl *rc, double l)
{
  return clampd(ceil(l * RUNG - 1e-9) / RUNG, rc->lmin, rc->lmax);
}

/* log2 of the error that the model gives target bits for type t. */
static double error_for(const WfRateControl *rc, int t, double bits)
{
  return (rc->lc[t] - log2(bits)) / rc->alpha;
}

static int code(WfRateControl *rc, double le, const float *frame, uint8_t *out,
                size_t capacity, size_t *written, WfFrameInfo *fi)
{
  int st = wf_encoder_set_frame_max_error(rc->enc, (float)exp2(le));
  if (st)
    return st;
  return wf_encoder_encode(rc->enc, frame, out, capacity, written, fi);
}

int wf_rate_encode(WfRateControl *rc, const float *frame, uint8_t *out, size_t capacity,
                   size_t *written, WfFrameInfo *info)
{
  if (!rc || !frame || !out || !written)
    return WF_ERR_BAD_ARG;
  WfEncoder *enc = rc->enc;
  const double budget = rc->bitrate / rc->fps, size = rc->bitrate * rc->buffer;
  const double frames =
      rc->buffer * rc->fps * SETTLE > 1.0 ? rc->buffer * rc->fps * SETTLE : 1.0;
  /* The bits this frame should take: the budget, corrected towards a half
   * full bucket over SETTLE times the buffer's delay (faster would keep the
   * bucket nearer one half but every window of its length further from
   * the target). */
  double target = budget + (0.5 * size - rc->fullness) / frames;
  target = clampd(target, budget / 4.0, 1.5 * budget);
  const int key = wf_encoder_next_is_key(enc);
  double le = rc->le;
  if (key) {
    /* An I-frame: the P-frames' error, coarser if the model says it would
     * not fit the room left in the bucket (a quarter of it at the start). */
    double room = enc->has_prev ? size - rc->fullness : 0.25 * size;
    room = room > budget ? room : budget;
    if (rc->has_c[0])
      le = fmax(le, error_for(rc, 0, room));
  } else if (rc->has_c[1]) {
    le = clampd(error_for(rc, 1, target), rc->le - DOWN, rc->le + UP);
  } else if (rc->has_c[0]) {
    /* The first P-frame: a tenth of the I-frame's complexity (a guess the
     * next frames correct). */
    le = clampd((rc->lc[0] - log2(10.0) - log2(target)) / rc->alpha, rc->le - DOWN,
                rc->le + UP);
  }
  if (!key && rc->has_c[1])
    le = clampd(le, rc->slow - BELOW, rc->slow + ABOVE);
  le = ladder(rc, le);

  WfFrameInfo fi;
  size_t n = 0;
  int st;
  if (!enc->has_prev) {
    /* Nothing to predict from: the frame is coded again with a coarser
     * error until it fits a quarter of the buffer (never finer than the
     * error it started from: a small first frame, such as the reference
     * pose itself, says nothing about the motion to come). */
    const double want = fmax(0.25 * size, budget);
    const uint64_t clipped = enc->clipped;
    for (int i = 0;; i++) {
      st = code(rc, le, frame, out, capacity, &n, &fi);
      if (st)
        return st;
      double bits = 8.0 * (double)n;
      double next = ladder(rc, le + clampd((log2(bits) - log2(want)) / rc->alpha, 0.0, 4.0));
      if (bits <= 1.25 * want || i == RETRIES || next <= le)
        break;
      wf_encoder_reset(enc);
      enc->clipped = clipped;
      le = next;
    }
  } else {
    st = code(rc, le, frame, out, capacity, &n, &fi);
    if (st)
      return st;
  }

  const double bits = 8.0 * (double)n;
  rc->fullness += bits - budget;
  if (rc->fullness < 0.0)
    rc->fullness = 0.0;
  rc->last_error = exp2(le);
  if (fi.type == WF_FRAME_P) {
    /* The slope, from consecutive P-frames whose error differs. */
    const double lb = log2(bits);
    if (rc->has_lb && fabs(le - rc->lb_le) >= 0.5 / RUNG) {
      double a = clampd((rc->lb - lb) / (le - rc->lb_le), ALPHA_MIN, ALPHA_MAX);
      rc->alpha = 0.7 * rc->alpha + 0.3 * a;
    }
    rc->lb = lb;
    rc->lb_le = le;
    rc->has_lb = 1;
  } else if (fi.type == WF_FRAME_I) {
    rc->has_lb = 0;
  }
  if (fi.type != WF_FRAME_EMPTY) {
    /* The complexity of this frame's type, smoothed over a few frames. */
    const int ft = fi.type == WF_FRAME_I ? 0 : 1;
    double lc = log2(bits) + rc->alpha * le;
    rc->lc[ft] = rc->has_c[ft] ? (1.0 - SMOOTH) * rc->lc[ft] + SMOOTH * lc : lc;
    rc->has_c[ft] = 1;
  }
  /* EMPTY frames say nothing about the error's rate. */
  if (fi.type == WF_FRAME_P || (fi.type == WF_FRAME_I && !rc->has_c[1]))
    rc->le = le;
  if (fi.type == WF_FRAME_P) {
    double w = 1.0 / (2.0 * rc->fps);
    rc->slow = rc->has_c[1] ? (1.0 - w) * rc->slow + w * le : le;
  }
  *written = n;
  if (info)
    *info = fi;
  return WF_OK;
}
