/*
 * wfloss: the paper's packet-loss experiments (section 3, Figure 5 and
 * Table 2) at the codec level.
 *
 *   wfloss [input] [sweep] [--csv | --json]
 *   wfloss [input] --table2 [--csv | --json]
 *
 * One coded frame is one packet. A 2-state Gilbert model (wf_gilbert_*)
 * drops frames; the decoder conceals each loss with wf_access_decoder_lost()
 * (repeat = the paper's replenishment, or extrapolate) and drifts until the
 * next I-frame. The decoded sequence is measured against the original with
 * WfMetrics: the mean PSNR of every node (wf_metrics_node_psnr) and of the
 * whole model, averaged over several seeds (mean, standard deviation, min,
 * max). Patterns are either independent for every loss rate
 * ("non-cumulative") or the paper's cumulative ones (footnote 1): the
 * pattern of a loss rate keeps every loss of the previous rate and adds
 * bursts until the new rate is reached exactly (wf_gilbert_cumulative). The
 * same patterns are used for every I-frame interval and concealment, as the
 * paper did in its experiment 2.
 *
 * The first frame is never dropped: the paper assumes the reference model at
 * the decoder, and our first I-frame also carries the quantiser table. Loss
 * rates are measured over the other frames.
 *
 * Input: the built-in talking head (764 frames at 30 Hz) by default, or
 * --mesh FILE --animation FILE. Coding: the paper profile with sequence
 * (two-pass) ranges, 256 levels unless --levels says otherwise; --profile
 * predictive (sequence ranges too), lowdelay or segment (to --max-error, no
 * ranges) instead. Every profile is decoded through WfAccessDecoder, one
 * access unit per packet (segment mode: a segment's basis travels with its
 * first frame).
 */
#include <errno.h>
#include <pthread.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "wireframe.h"
#include "wfmeshio.h"
#include "toolutil.h"

#define MAX_LIST 64
#define MAX_JOBS 64

typedef enum PatternKind {
  KIND_CUMULATIVE = 0,
  KIND_NONCUMULATIVE = 1
} PatternKind;
static const char *const kind_names[] = {"cumulative", "noncumulative"};
static const char *const conceal_names[] = {"repeat", "extrapolate"};

typedef struct Options {
  const char *mesh;
  const char *animation;
  uint32_t frames; /* 0 = all */
  uint32_t motion_seed;
  double fps;
  uint32_t levels;
  uint32_t key_ints[MAX_LIST];
  size_t num_key_ints;
  double bursts[MAX_LIST];
  size_t num_bursts;
  double rates[256]; /* percent, ascending */
  size_t num_rates;
  int kinds[2];
  size_t num_kinds;
  int concealments[2];
  size_t num_concealments;
  uint32_t seeds;
  uint64_t seed;
  const char *nodes; /* comma-separated names for the printed table */
  int csv;
  int json;
  int table2_only;
  int no_shortcut;
  uint32_t jobs;
  int progress;        /* --progress: also when stderr is not a terminal */
  const char *plot;    /* --plot FILE.png */
  WfProfile profile;   /* --profile; WF_PROFILE_SEGMENT: WfSegmentEncoder */
  float max_error;     /* --max-error: lowdelay, segment (0 = auto) */
  WfSegmentParams seg; /* --segment, --components; key_segments from the key-int */
} Options;

typedef struct Sequence {
  WfSequence in;       /* wf_sequence_load */
  uint8_t *node_moves; /* per node: 1 when some frame of it differs from the one before */
} Sequence;

/* One coded sequence: every frame of it, back to back. */
typedef struct Stream {
  uint32_t key_int;
  uint8_t *data;
  size_t *offset;
  uint32_t *size;
  uint8_t *is_key;
  float *decoded; /* the lossless decode, num_frames frames */
  uint32_t keys;
  uint64_t bytes;
  double kbps, kbps_sd;
  double bits_per_sample[3];
} Stream;

/* Mean, spread and range of one figure over the seeds. */
typedef struct Stat {
  uint32_t n;
  double sum, sumsq, min, max;
} Stat;

static void usage(FILE *f)
{
  fprintf(
      f,
      "usage: wfloss [input] [sweep] [--csv | --json]\n"
      "       wfloss [input] --table2 [--levels N] [--key-ints LIST] [--csv | --json]\n"
      "input:\n"
      "  (default)             the built-in talking head, 764 frames at 30 Hz\n"
      "  --mesh FILE           reference mesh (OBJ, OFF, PLY, STL, OM, glTF, FBX, DAE)\n"
      "  --animation FILE      PC2, MDD, glTF/FBX/DAE (file#name picks an animation), or a\n"
      "                        per-frame pattern like frames/%%04d.obj (then --mesh may be\n"
      "                        left out)\n"
      "  --frames N            use only the first N frames (at least 2)\n"
      "  --fps F               frame rate (default: the file's, else 30)\n"
      "  --motion-seed N       seed of the talking head's motion (default 0, as wfcodec)\n"
      "coding:\n"
      "  --profile NAME        paper (default) | predictive (both with sequence ranges)\n"
      "                        | lowdelay | segment (to --max-error; as wfcodec)\n"
      "  --levels N            paper, predictive: quantiser levels, %u..%u (default 256)\n"
      "  --max-error E         lowdelay, segment: largest |error| per sample, 0 = auto\n"
      "                        (default) or %g..%g\n"
      "  --segment N           segment: frames per segment, 1..%u (default 30)\n"
      "  --components N        segment: basis size, 0..%u (default 32)\n"
      "  --key-ints LIST       I-frame intervals, 0 = only the first (default 0,30,15,8);\n"
      "                        segment: key units, multiples of --segment (default 0,30)\n"
      "sweep:\n"
      "  --max-rate P          highest loss rate in percent (default 30)\n"
      "  --step P              loss rate step in percent (default 1)\n"
      "  --rates LIST          explicit ascending loss rates in percent (instead)\n"
      "  --bursts LIST         mean burst lengths b (default 2,3,4)\n"
      "  --patterns LIST       cumulative,noncumulative (default both)\n"
      "  --concealment LIST    repeat,extrapolate (default repeat, the paper's)\n"
      "  --seeds N             loss patterns per configuration (default 3)\n"
      "  --seed N              first seed (default 1; seeds are N, N+1, ...)\n"
      "  --nodes LIST          nodes in the printed table (default Skin,Teeth, else the first "
      "two)\n"
      "output:\n"
      "  --csv                 one CSV row per configuration and loss rate\n"
      "  --json                everything as one JSON object\n"
      "  --table2              only the paper's Table 2 (bitrate per I-frame interval)\n"
      "  --jobs N              threads (default: one per CPU, at most 8)\n"
      "  --no-shortcut         decode every frame of every run (slower, same figures)\n"
      "  --progress            percent done and time left on stderr (default: when it is a\n"
      "                        terminal)\n"
      "  --plot FILE.png       also plot PSNR against loss (tools/plot_results.py, needs\n"
      "                        matplotlib)\n",
      WF_LEVELS_MIN, WF_LEVELS_MAX, WF_MAX_ERROR_MIN, WF_MAX_ERROR_MAX, WF_SEGMENT_MAX_FRAMES,
      WF_SEGMENT_MAX_COMPONENTS);
}

static int parse_uint(const char *s, uint32_t *out)
{
  char *end;
  errno = 0;
  unsigned long long v = strtoull(s, &end, 10);
  if (errno || end == s || *end || v > UINT32_MAX || s[0] == '-')
    return 0;
  *out = (uint32_t)v;
  return 1;
}

static int parse_double(const char *s, double *out)
{
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end || !isfinite(v))
    return 0;
  *out = v;
  return 1;
}

/* Splits a comma-separated list of numbers into out (at most max). */
static int parse_double_list(const char *s, double *out, size_t max, size_t *n)
{
  char buf[1024];
  if (strlen(s) >= sizeof buf)
    return 0;
  strcpy(buf, s);
  *n = 0;
  for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    if (*n >= max || !parse_double(tok, &out[*n]))
      return 0;
    (*n)++;
  }
  return *n > 0;
}

static int parse_uint_list(const char *s, uint32_t *out, size_t max, size_t *n)
{
  char buf[1024];
  if (strlen(s) >= sizeof buf)
    return 0;
  strcpy(buf, s);
  *n = 0;
  for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    if (*n >= max || !parse_uint(tok, &out[*n]))
      return 0;
    (*n)++;
  }
  return *n > 0;
}

/* A list of names from a fixed set; out gets the indices. */
static int parse_name_list(const char *s, const char *const *names, size_t num_names, int *out,
                           size_t *n)
{
  char buf[256];
  if (strlen(s) >= sizeof buf)
    return 0;
  strcpy(buf, s);
  *n = 0;
  for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    size_t i = 0;
    while (i < num_names && strcmp(tok, names[i]))
      i++;
    if (i == num_names || *n >= num_names)
      return 0;
    for (size_t j = 0; j < *n; j++)
      if (out[j] == (int)i)
        return 0;
    out[(*n)++] = (int)i;
  }
  return *n > 0;
}

static int parse_args(int argc, char **argv, Options *o)
{
  memset(o, 0, sizeof *o);
  o->motion_seed = 0;
  o->levels = 256;
  static const uint32_t default_keys[] = {0, 30, 15, 8};
  memcpy(o->key_ints, default_keys, sizeof default_keys);
  o->num_key_ints = 4;
  o->profile = WF_PROFILE_PAPER;
  wf_segment_params_default(&o->seg);
  int key_ints_set = 0, max_error_set = 0, levels_set = 0, seg_set = 0;
  o->bursts[0] = 2;
  o->bursts[1] = 3;
  o->bursts[2] = 4;
  o->num_bursts = 3;
  o->kinds[0] = KIND_CUMULATIVE;
  o->kinds[1] = KIND_NONCUMULATIVE;
  o->num_kinds = 2;
  /* The paper's replenishment; extrapolation on request. */
  o->concealments[0] = WF_CONCEAL_REPEAT;
  o->num_concealments = 1;
  o->seeds = 3;
  /* One thread per online CPU (at most 8); the figures do not depend on it. */
  long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  o->jobs = cpus > 1 ? (uint32_t)(cpus < 8 ? cpus : 8) : 1;
  o->seed = 1;
  double max_rate = 30, step = 1;
  const char *rates = NULL;

  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    uint32_t u;
    int ok = 1;
#define NEED_VALUE()                                    \
  do {                                                  \
    if (!v) {                                           \
      fprintf(stderr, "wfloss: %s needs a value\n", a); \
      return 0;                                         \
    }                                                   \
    i++;                                                \
  } while (0)
    if (!strcmp(a, "--csv")) {
      o->csv = 1;
    } else if (!strcmp(a, "--json")) {
      o->json = 1;
    } else if (!strcmp(a, "--table2")) {
      o->table2_only = 1;
    } else if (!strcmp(a, "--no-shortcut")) {
      o->no_shortcut = 1;
    } else if (!strcmp(a, "--progress")) {
      o->progress = 1;
    } else if (!strcmp(a, "--plot")) {
      NEED_VALUE();
      o->plot = v;
    } else if (!strcmp(a, "--mesh")) {
      NEED_VALUE();
      o->mesh = v;
    } else if (!strcmp(a, "--animation")) {
      NEED_VALUE();
      o->animation = v;
    } else if (!strcmp(a, "--nodes")) {
      NEED_VALUE();
      o->nodes = v;
    } else if (!strcmp(a, "--fps")) {
      NEED_VALUE();
      ok = parse_double(v, &o->fps) && o->fps > 0 && o->fps < 10000;
    } else if (!strcmp(a, "--max-rate")) {
      NEED_VALUE();
      ok = parse_double(v, &max_rate);
    } else if (!strcmp(a, "--step")) {
      NEED_VALUE();
      ok = parse_double(v, &step) && step > 0;
    } else if (!strcmp(a, "--rates")) {
      NEED_VALUE();
      rates = v;
    } else if (!strcmp(a, "--bursts")) {
      NEED_VALUE();
      ok = parse_double_list(v, o->bursts, MAX_LIST, &o->num_bursts);
      for (size_t k = 0; ok && k < o->num_bursts; k++)
        ok = o->bursts[k] >= 1.0;
    } else if (!strcmp(a, "--key-ints")) {
      NEED_VALUE();
      ok = parse_uint_list(v, o->key_ints, MAX_LIST, &o->num_key_ints);
      key_ints_set = 1;
    } else if (!strcmp(a, "--profile")) {
      NEED_VALUE();
      if (!strcmp(v, "paper"))
        o->profile = WF_PROFILE_PAPER;
      else if (!strcmp(v, "predictive"))
        o->profile = WF_PROFILE_PREDICTIVE;
      else if (!strcmp(v, "lowdelay"))
        o->profile = WF_PROFILE_LOWDELAY;
      else if (!strcmp(v, "segment"))
        o->profile = WF_PROFILE_SEGMENT;
      else {
        fprintf(stderr,
                "wfloss: unknown profile '%s' (known: paper, predictive, lowdelay, segment)\n",
                v);
        return 0;
      }
    } else if (!strcmp(a, "--max-error")) {
      NEED_VALUE();
      double e;
      ok = parse_double(v, &e) &&
           (e == 0.0 || (e >= WF_MAX_ERROR_MIN && e <= WF_MAX_ERROR_MAX));
      o->max_error = (float)e;
      max_error_set = 1;
    } else if (!strcmp(a, "--segment") || !strcmp(a, "--components")) {
      NEED_VALUE();
      ok = parse_uint(v, &u);
      seg_set = 1;
      if (!strcmp(a, "--segment")) {
        ok = ok && u > 0 && u <= WF_SEGMENT_MAX_FRAMES;
        o->seg.frames = u;
      } else {
        ok = ok && u <= WF_SEGMENT_MAX_COMPONENTS;
        o->seg.max_components = u;
      }
    } else if (!strcmp(a, "--patterns")) {
      NEED_VALUE();
      ok = parse_name_list(v, kind_names, 2, o->kinds, &o->num_kinds);
    } else if (!strcmp(a, "--concealment")) {
      NEED_VALUE();
      ok = parse_name_list(v, conceal_names, 2, o->concealments, &o->num_concealments);
    } else if (!strcmp(a, "--levels") || !strcmp(a, "--frames") || !strcmp(a, "--seeds") ||
               !strcmp(a, "--seed") || !strcmp(a, "--motion-seed") || !strcmp(a, "--jobs")) {
      NEED_VALUE();
      ok = parse_uint(v, &u);
      if (!strcmp(a, "--levels")) {
        o->levels = u;
        levels_set = 1;
      } else if (!strcmp(a, "--frames"))
        o->frames = u;
      else if (!strcmp(a, "--seeds")) {
        o->seeds = u;
        ok = ok && u > 0 && u <= 10000;
      } else if (!strcmp(a, "--seed"))
        o->seed = u;
      else if (!strcmp(a, "--jobs")) {
        o->jobs = u;
        ok = ok && u > 0 && u <= MAX_JOBS;
      } else
        o->motion_seed = u;
    } else {
      fprintf(stderr, "wfloss: unknown argument '%s'\n", a);
      return 0;
    }
    if (!ok) {
      fprintf(stderr, "wfloss: bad value '%s' for %s\n", v, a);
      return 0;
    }
#undef NEED_VALUE
  }
  if (o->levels < WF_LEVELS_MIN || o->levels > WF_LEVELS_MAX) {
    fprintf(stderr, "wfloss: --levels must be %u..%u\n", WF_LEVELS_MIN, WF_LEVELS_MAX);
    return 0;
  }
  if (o->mesh && !o->animation) {
    fprintf(stderr, "wfloss: --mesh needs --animation\n");
    return 0;
  }
  const int quality = o->profile == WF_PROFILE_LOWDELAY || o->profile == WF_PROFILE_SEGMENT;
  if (max_error_set && !quality) {
    fprintf(stderr, "wfloss: --max-error needs --profile lowdelay or segment\n");
    return 0;
  }
  if (levels_set && quality) {
    fprintf(stderr, "wfloss: --levels is for the paper and predictive profiles\n");
    return 0;
  }
  if (o->profile == WF_PROFILE_SEGMENT) {
    o->seg.max_error = o->max_error;
    if (!key_ints_set) {
      o->key_ints[0] = 0;
      o->key_ints[1] = o->seg.frames;
      o->num_key_ints = 2;
    }
    for (size_t k = 0; k < o->num_key_ints; k++)
      if (o->key_ints[k] % o->seg.frames) {
        fprintf(stderr,
                "wfloss: --profile segment: a key-int of %u is not a multiple of the segment "
                "length %u (--segment)\n",
                o->key_ints[k], o->seg.frames);
        return 0;
      }
  } else if (seg_set) {
    fprintf(stderr, "wfloss: --segment and --components need --profile segment\n");
    return 0;
  }
  if (o->csv && o->json) {
    fprintf(stderr, "wfloss: choose one of --csv and --json\n");
    return 0;
  }
  if (rates) {
    if (!parse_double_list(rates, o->rates, sizeof o->rates / sizeof o->rates[0],
                           &o->num_rates)) {
      fprintf(stderr, "wfloss: bad --rates '%s'\n", rates);
      return 0;
    }
  } else {
    if (!(max_rate >= 0 && max_rate < 100)) {
      fprintf(stderr, "wfloss: --max-rate must be in [0, 100)\n");
      return 0;
    }
    /* The small epsilon keeps max_rate itself when step divides it. */
    for (double r = 0; r <= max_rate + 1e-9; r = step * (double)o->num_rates) {
      if (o->num_rates >= sizeof o->rates / sizeof o->rates[0]) {
        fprintf(stderr, "wfloss: too many loss rates (at most %zu)\n",
                sizeof o->rates / sizeof o->rates[0]);
        return 0;
      }
      o->rates[o->num_rates++] = r;
    }
  }
  for (size_t k = 0; k < o->num_rates; k++) {
    if (!(o->rates[k] >= 0 && o->rates[k] < 100) || (k && o->rates[k] <= o->rates[k - 1])) {
      fprintf(stderr, "wfloss: loss rates must ascend within [0, 100)\n");
      return 0;
    }
    for (size_t b = 0; b < o->num_bursts; b++) {
      double p, r;
      if (wf_gilbert_from_rate(o->rates[k] / 100.0, o->bursts[b], &p, &r)) {
        fprintf(stderr,
                "wfloss: a loss rate of %g%% is out of reach with bursts of %g "
                "(at most b/(1+b))\n",
                o->rates[k], o->bursts[b]);
        return 0;
      }
    }
  }
  return 1;
}

static void sequence_free(Sequence *s)
{
  free(s->node_moves);
  wf_sequence_clear(&s->in);
  memset(s, 0, sizeof *s);
}

static int sequence_load(const Options *o, Sequence *s)
{
  memset(s, 0, sizeof *s);
  WfSequenceSpec spec = {
      .mesh = o->mesh,
      .animation = o->animation,
      .pattern = WF_PATTERN_TALKING_HEAD,
      .seed = o->motion_seed,
      /* the talking head: its extended length at most */
      .frames = !o->animation && o->frames > WF_TALKING_HEAD_EXTENDED
                    ? WF_TALKING_HEAD_EXTENDED
                    : o->frames,
      .fps = o->fps,
  };
  int st = wf_sequence_load(&spec, &s->in, NULL, NULL);
  if (st) {
    fprintf(stderr, "wfloss: %s\n", wf_meshio_last_error());
    return st;
  }
  if (s->in.num_frames < 2 || s->in.scene->num_vertices == 0) {
    fprintf(stderr, "wfloss: the input needs at least 2 frames and 1 vertex\n");
    sequence_free(s);
    return WF_ERR_BAD_ARG;
  }
  /* Which nodes WfMetrics gives a PSNR: it is what isnan(wf_metrics_node_psnr())
   * says after a run (a mean PSNR below 0 dB, which long extrapolated bursts
   * reach, is a real value), but it depends on the originals only, so it is
   * decided once here. */
  s->node_moves = calloc(s->in.scene->num_nodes ? s->in.scene->num_nodes : 1, 1);
  if (!s->node_moves) {
    sequence_free(s);
    return WF_ERR_NOMEM;
  }
  wf_metrics_changed_nodes(s->in.scene, s->in.frames, s->in.num_frames, s->node_moves);
  return WF_OK;
}

static void stream_free(Stream *c)
{
  free(c->data);
  free(c->offset);
  free(c->size);
  free(c->is_key);
  free(c->decoded);
  memset(c, 0, sizeof *c);
}

/* Takes every pending access unit of the segment encoder into c, from
 * frame *k on. */
static int stream_take_segment(WfSegmentEncoder *enc, Stream *c, size_t *capacity, size_t *pos,
                               uint32_t n, uint32_t *k)
{
  for (size_t need; (need = wf_segment_encoder_access_size(enc)) > 0;) {
    if (*k >= n)
      return WF_ERR_CORRUPT; /* more access units than frames: cannot happen */
    if (*capacity - *pos < need) {
      size_t ncap = *capacity * 2 > *pos + need ? *capacity * 2 : *pos + need;
      uint8_t *d = realloc(c->data, ncap);
      if (!d)
        return WF_ERR_NOMEM;
      c->data = d;
      *capacity = ncap;
    }
    WfSegmentAccess au;
    size_t written = 0;
    int st =
        wf_segment_encoder_next_access(enc, c->data + *pos, *capacity - *pos, &written, &au);
    if (st)
      return st;
    c->offset[*k] = *pos;
    c->size[*k] = (uint32_t)written;
    c->is_key[*k] = (uint8_t)au.key;
    c->keys += c->is_key[*k];
    *pos += written;
    (*k)++;
  }
  return WF_OK;
}

/* The segment profile: one access unit per frame (a segment's basis unit
 * leads its first frame's), a key unit every key_int frames. The bits per
 * sample of each axis are not split out: NAN. */
static int stream_encode_segment(const Sequence *s, const Options *o, Stream *c)
{
  WfSegmentParams sp = o->seg;
  sp.key_segments = c->key_int / sp.frames; /* parse_args: a multiple; 0 = the first only */
  int st = WF_OK;
  WfSegmentEncoder *enc = wf_segment_encoder_new(s->in.scene, &sp, &st);
  if (!enc)
    return st;
  const size_t stride = (size_t)s->in.scene->num_vertices * 3;
  const uint32_t n = s->in.num_frames;
  size_t capacity = stride * sizeof(float) * 4, pos = 0;
  uint32_t k = 0;
  c->data = malloc(capacity);
  c->offset = calloc(n, sizeof *c->offset);
  c->size = calloc(n, sizeof *c->size);
  c->is_key = calloc(n, 1);
  if (!c->data || !c->offset || !c->size || !c->is_key)
    st = WF_ERR_NOMEM;
  for (uint32_t f = 0; f < n && !st; f++)
    if (!(st = wf_segment_encoder_push(enc, s->in.frames + f * stride)))
      st = stream_take_segment(enc, c, &capacity, &pos, n, &k);
  if (!st && !(st = wf_segment_encoder_flush(enc)))
    st = stream_take_segment(enc, c, &capacity, &pos, n, &k);
  if (!st && k != n)
    st = WF_ERR_CORRUPT; /* fewer access units than frames: cannot happen */
  wf_segment_encoder_free(enc);
  c->bytes = pos;
  for (int a = 0; a < 3; a++)
    c->bits_per_sample[a] = NAN;
  return st;
}

/* Bitrate and its spread over the frames, from c->size. */
static void stream_rates(const Sequence *s, Stream *c)
{
  const uint32_t n = s->in.num_frames;
  c->kbps = 8.0 * (double)c->bytes * s->in.fps / n / 1000.0;
  double var = 0;
  for (uint32_t k = 0; k < n; k++) {
    double d = 8.0 * c->size[k] * s->in.fps / 1000.0 - c->kbps;
    var += d * d;
  }
  c->kbps_sd = sqrt(var / (n - 1));
}

/* The lossless decode through the access-unit layer, which the sweep
 * copies wherever a run is known to be in the same state (runner_run). */
static int stream_decode(const Sequence *s, const Options *o, Stream *c)
{
  const size_t stride = (size_t)s->in.scene->num_vertices * 3;
  const uint32_t n = s->in.num_frames;
  int st = WF_OK;
  c->decoded = malloc((size_t)n * stride * sizeof(float));
  WfAccessDecoder *dec = wf_access_decoder_new(s->in.scene, o->profile, &st);
  if (!c->decoded || !dec)
    st = st ? st : WF_ERR_NOMEM;
  for (uint32_t k = 0; k < n && !st; k++)
    st = wf_access_decoder_decode(dec, c->data + c->offset[k], c->size[k],
                                  c->decoded + k * stride, NULL);
  wf_access_decoder_free(dec);
  return st;
}

/* Codes the whole sequence once: paper and predictive with sequence
 * (two-pass) ranges, lowdelay to --max-error, segment by
 * stream_encode_segment. */
static int stream_encode(const Sequence *s, const Options *o, uint32_t key_int, Stream *c)
{
  memset(c, 0, sizeof *c);
  c->key_int = key_int;
  int st = WF_OK;
  if (o->profile == WF_PROFILE_SEGMENT) {
    if (!(st = stream_encode_segment(s, o, c))) {
      stream_rates(s, c);
      st = stream_decode(s, o, c);
    }
    if (st)
      stream_free(c);
    return st;
  }
  WfEncoderParams params;
  wf_encoder_params_default(&params);
  params.profile = o->profile;
  params.levels = o->levels;
  params.key_int = key_int;
  params.max_error = o->max_error;
  params.range_mode = WF_RANGE_SEQUENCE;
  WfEncoder *enc = wf_encoder_new(s->in.scene, &params, &st);
  if (!enc)
    return st;
  if (o->profile != WF_PROFILE_LOWDELAY &&
      (st = wf_encoder_set_sequence_ranges(enc, s->in.frames, s->in.num_frames))) {
    wf_encoder_free(enc);
    return st;
  }
  const size_t bound = wf_encoder_frame_bound(enc);
  const size_t stride = (size_t)s->in.scene->num_vertices * 3;
  const uint32_t n = s->in.num_frames;
  /* Grown by doubling: the coded size is usually far below n * bound. */
  size_t capacity = bound * 16;
  c->data = malloc(capacity);
  c->offset = calloc(n, sizeof *c->offset);
  c->size = calloc(n, sizeof *c->size);
  c->is_key = calloc(n, 1);
  if (!c->data || !c->offset || !c->size || !c->is_key) {
    st = WF_ERR_NOMEM;
    goto done;
  }
  double bits[3] = {0, 0, 0};
  size_t pos = 0;
  for (uint32_t k = 0; k < n; k++) {
    if (capacity - pos < bound) {
      size_t ncap = capacity * 2;
      uint8_t *d = realloc(c->data, ncap);
      if (!d) {
        st = WF_ERR_NOMEM;
        goto done;
      }
      c->data = d;
      capacity = ncap;
    }
    WfFrameInfo info;
    size_t written = 0;
    st = wf_encoder_encode(enc, s->in.frames + k * stride, c->data + pos, capacity - pos,
                           &written, &info);
    if (st)
      goto done;
    c->offset[k] = pos;
    c->size[k] = (uint32_t)written;
    c->is_key[k] = info.type == WF_FRAME_I;
    c->keys += c->is_key[k];
    for (int a = 0; a < 3; a++)
      bits[a] += info.mask_bits[a] + info.value_bits[a];
    pos += written;
  }
  c->bytes = pos;
  stream_rates(s, c);
  for (int a = 0; a < 3; a++)
    c->bits_per_sample[a] = bits[a] / ((double)s->in.scene->num_vertices * n);
  st = stream_decode(s, o, c);
done:
  wf_encoder_free(enc);
  if (st)
    stream_free(c);
  return st;
}

/* Decoder, metrics and output frame, made once and reused by every run. */
typedef struct Runner {
  const Sequence *seq;
  WfAccessDecoder *dec;
  WfMetrics *metrics;
  float *out;
  double *node_psnr; /* num_nodes */
  int shortcut;      /* skip decoding in clean stretches (runner_run) */
} Runner;

typedef struct RunResult {
  double psnr_all;
  uint32_t keys_lost;
  uint32_t errors; /* frames the decoder refused (then concealed) */
} RunResult;

static int runner_init(Runner *r, const Sequence *s, WfProfile profile)
{
  memset(r, 0, sizeof *r);
  int st = WF_OK;
  r->seq = s;
  r->dec = wf_access_decoder_new(s->in.scene, profile, &st);
  r->metrics = wf_metrics_new(s->in.scene, s->in.num_frames);
  r->out = malloc((size_t)s->in.scene->num_vertices * 3 * sizeof(float));
  r->node_psnr = calloc(s->in.scene->num_nodes ? s->in.scene->num_nodes : 1, sizeof(double));
  if (!r->dec || !r->metrics || !r->out || !r->node_psnr)
    return st ? st : WF_ERR_NOMEM;
  return WF_OK;
}

static void runner_free(Runner *r)
{
  wf_access_decoder_free(r->dec);
  wf_metrics_free(r->metrics);
  free(r->out);
  free(r->node_psnr);
  memset(r, 0, sizeof *r);
}

/* Decodes c with the frames flagged in lost dropped and concealed. Fills
 * r->node_psnr (NAN for a node that never moved: seq->node_moves).
 *
 * Shortcut (exact, not an approximation): the decoder's state (current and
 * previous frame, quantiser table) after a received I-frame i followed by
 * received frames i+1..k-1 is the lossless decoder's, whatever came before
 * i. While a run is in such a "clean" stretch its output is the lossless
 * decode, so the decoder is left idle and c->decoded is measured instead.
 * At the next loss the decoder is brought to the same state by decoding
 * from the last I-frame of the stretch that leaves both the current and the
 * previous frame inside it (extrapolation reads both), then conceals as
 * usual. Only streams with I-frames after the first gain much; tests
 * compare the result with the plain path (--no-shortcut) bit for bit. */
static int runner_run(Runner *r, const Stream *c, const uint8_t *lost, WfConcealment mode,
                      RunResult *res)
{
  const Sequence *s = r->seq;
  const size_t stride = (size_t)s->in.scene->num_vertices * 3;
  memset(res, 0, sizeof *res);
  wf_access_decoder_reset(r->dec);
  wf_metrics_reset(r->metrics);
  int live = 1;       /* the decoder object holds the run's state */
  int64_t clean = -1; /* first I-frame of the current clean stretch, or -1 */
  for (uint32_t k = 0; k < s->in.num_frames; k++) {
    int st = WF_OK;
    const float *out = r->out;
    if (!lost[k]) {
      if (c->is_key[k] && clean < 0)
        clean = k;
      if (!live) {
        out = c->decoded + k * stride;
      } else {
        st =
            wf_access_decoder_decode(r->dec, c->data + c->offset[k], c->size[k], r->out, NULL);
        if (st) {
          /* A P-frame against a state the decoder never got: conceal it. */
          res->errors++;
          clean = -1;
          st = wf_access_decoder_lost(r->dec, mode, r->out);
        } else if (r->shortcut && clean >= 0 && (int64_t)k >= clean + 1) {
          live = 0; /* current and previous frame are both clean */
        }
      }
    } else {
      res->keys_lost += c->is_key[k];
      if (!live) {
        /* Catch up: the latest I-frame i of the stretch with i <= k-2. */
        int64_t i = (int64_t)k - 2;
        while (i > clean && !c->is_key[i])
          i--;
        wf_access_decoder_reset(r->dec);
        for (int64_t j = i; j < (int64_t)k && !st; j++)
          st = wf_access_decoder_decode(r->dec, c->data + c->offset[j], c->size[j], r->out,
                                        NULL);
        if (st)
          return st; /* cannot happen: these frames decoded before */
        live = 1;
      }
      clean = -1;
      st = wf_access_decoder_lost(r->dec, mode, r->out);
    }
    if (!st)
      st = wf_metrics_add(r->metrics, s->in.frames + k * stride, out, NULL);
    if (st)
      return st;
  }
  WfMetricsSummary sum;
  wf_metrics_summary(r->metrics, &sum);
  res->psnr_all = sum.mean_psnr_db;
  for (uint32_t n = 0; n < s->in.scene->num_nodes; n++)
    r->node_psnr[n] = wf_metrics_node_psnr(r->metrics, n);
  return WF_OK;
}

static void stat_add(Stat *s, double v)
{
  if (s->n == 0 || v < s->min)
    s->min = v;
  if (s->n == 0 || v > s->max)
    s->max = v;
  s->n++;
  s->sum += v;
  s->sumsq += v * v;
}

static double stat_mean(const Stat *s)
{
  return s->n ? s->sum / s->n : NAN;
}

/* Sample standard deviation across seeds; 0 for a single seed. */
static double stat_sd(const Stat *s)
{
  if (s->n < 2)
    return s->n ? 0.0 : NAN;
  double m = s->sum / s->n;
  double v = (s->sumsq - s->n * m * m) / (s->n - 1);
  return v > 0 ? sqrt(v) : 0.0;
}

static uint64_t mix64(uint64_t x)
{
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/* The seed of one loss pattern: distinct for every seed, burst length,
 * kind and step, so that no two patterns share a Gilbert chain. */
static uint64_t pattern_seed(uint64_t seed, double burst, int kind, size_t step)
{
  uint64_t h = mix64(seed);
  h = mix64(h ^ (uint64_t)llround(burst * 1000.0));
  h = mix64(h ^ (uint64_t)kind);
  return mix64(h ^ (uint64_t)step);
}

/* Fills patterns[rate][frame] for one seed, burst length and kind. Frame 0
 * is always kept; the rates apply to frames 1..n-1. */
static int make_patterns(const Options *o, uint32_t n, double burst, int kind, uint64_t seed,
                         uint8_t *patterns, uint32_t *lost_counts)
{
  const size_t m = n - 1;
  if (kind == KIND_CUMULATIVE) {
    uint8_t *prev = NULL;
    for (size_t ri = 0; ri < o->num_rates; ri++) {
      uint8_t *pat = patterns + ri * n;
      if (prev)
        memcpy(pat, prev, n);
      else
        memset(pat, 0, n);
      size_t lost = 0;
      int st = wf_gilbert_cumulative(pat + 1, m, o->rates[ri] / 100.0, burst,
                                     pattern_seed(seed, burst, kind, ri), &lost);
      if (st)
        return st;
      lost_counts[ri] = (uint32_t)lost;
      prev = pat;
    }
    return WF_OK;
  }
  for (size_t ri = 0; ri < o->num_rates; ri++) {
    uint8_t *pat = patterns + ri * n;
    double p, r;
    int st = wf_gilbert_from_rate(o->rates[ri] / 100.0, burst, &p, &r);
    if (st)
      return st;
    WfGilbert g;
    wf_gilbert_init(&g, p, r, 1.0, 0.0, pattern_seed(seed, burst, kind, ri));
    uint32_t lost = 0;
    pat[0] = 0;
    for (size_t k = 1; k < n; k++) {
      pat[k] = (uint8_t)wf_gilbert_next(&g);
      lost += pat[k];
    }
    lost_counts[ri] = lost;
  }
  return WF_OK;
}

/* All figures of the sweep, indexed by configuration and loss rate. */
typedef struct Results {
  size_t cells;
  uint32_t num_nodes;
  Stat *loss;      /* measured frame loss rate, percent */
  Stat *keys_lost; /* I-frames lost, percent of the I-frames after frame 0 */
  Stat *all;       /* PSNR of the whole model */
  Stat *node;      /* cells * num_nodes */
  uint32_t errors;
} Results;

static size_t cell_index(const Options *o, size_t kind, size_t conceal, size_t burst,
                         size_t key, size_t rate)
{
  return (((kind * o->num_concealments + conceal) * o->num_bursts + burst) * o->num_key_ints +
          key) *
             o->num_rates +
         rate;
}

/* One unit of work: every run of one pattern kind, burst length and seed.
 * Workers write each run's figures into their own slots of `runs`, and the
 * statistics are summed afterwards in a fixed order, so the output does not
 * depend on the number of threads. */
typedef struct Sweep {
  const Options *o;
  const Sequence *s;
  const Stream *streams;
  size_t slot;  /* doubles per run: loss, keys lost, all, then every node */
  double *runs; /* cells * seeds * slot */
  size_t units, next_unit, units_done;
  WfProgress progress;
  int status;
  uint32_t errors;
  pthread_mutex_t lock;
} Sweep;

static void *sweep_worker(void *arg)
{
  Sweep *w = arg;
  const Options *o = w->o;
  const uint32_t n = w->s->in.num_frames;
  const uint32_t nodes = w->s->in.scene->num_nodes;
  uint8_t *patterns = malloc(o->num_rates * n);
  uint32_t *lost_counts = calloc(o->num_rates, sizeof *lost_counts);
  Runner runner;
  int st = runner_init(&runner, w->s, o->profile);
  runner.shortcut = !o->no_shortcut;
  if (!st && (!patterns || !lost_counts))
    st = WF_ERR_NOMEM;
  uint32_t errors = 0;
  for (int worked = 0;; worked = 1) {
    pthread_mutex_lock(&w->lock);
    if (st && !w->status)
      w->status = st;
    if (worked && !st)
      wf_progress_update(&w->progress, (double)++w->units_done, (double)w->units);
    size_t unit = w->status ? w->units : w->next_unit++;
    pthread_mutex_unlock(&w->lock);
    if (unit >= w->units)
      break;
    const size_t si = unit % o->seeds;
    const size_t bi = (unit / o->seeds) % o->num_bursts;
    const size_t ki = unit / o->seeds / o->num_bursts;
    st = make_patterns(o, n, o->bursts[bi], o->kinds[ki], o->seed + si, patterns, lost_counts);
    for (size_t ii = 0; ii < o->num_key_ints && !st; ii++) {
      const Stream *c = &w->streams[ii];
      for (size_t ci = 0; ci < o->num_concealments && !st; ci++)
        for (size_t ri = 0; ri < o->num_rates && !st; ri++) {
          RunResult rr;
          st = runner_run(&runner, c, patterns + ri * n, (WfConcealment)o->concealments[ci],
                          &rr);
          if (st)
            break;
          double *slot =
              w->runs + (cell_index(o, ki, ci, bi, ii, ri) * o->seeds + si) * w->slot;
          slot[0] = 100.0 * lost_counts[ri] / (n - 1);
          slot[1] = c->keys > 1 ? 100.0 * rr.keys_lost / (c->keys - 1) : NAN;
          slot[2] = rr.psnr_all;
          for (uint32_t nd = 0; nd < nodes; nd++)
            slot[3 + nd] = w->s->node_moves[nd] ? runner.node_psnr[nd] : NAN;
          errors += rr.errors;
        }
    }
  }
  pthread_mutex_lock(&w->lock);
  w->errors += errors;
  pthread_mutex_unlock(&w->lock);
  runner_free(&runner);
  free(lost_counts);
  free(patterns);
  return NULL;
}

static int run_sweep(const Options *o, const Sequence *s, const Stream *streams, Results *res)
{
  const uint32_t nodes = s->in.scene->num_nodes;
  memset(res, 0, sizeof *res);
  res->cells =
      o->num_kinds * o->num_concealments * o->num_bursts * o->num_key_ints * o->num_rates;
  res->num_nodes = nodes;
  res->loss = calloc(res->cells, sizeof(Stat));
  res->keys_lost = calloc(res->cells, sizeof(Stat));
  res->all = calloc(res->cells, sizeof(Stat));
  res->node = calloc(res->cells * (nodes ? nodes : 1), sizeof(Stat));

  Sweep w;
  memset(&w, 0, sizeof w);
  w.o = o;
  w.s = s;
  w.streams = streams;
  w.slot = 3 + nodes;
  w.units = o->num_kinds * o->num_bursts * o->seeds;
  w.runs = malloc(res->cells * o->seeds * w.slot * sizeof(double));
  if (!res->loss || !res->keys_lost || !res->all || !res->node || !w.runs) {
    free(w.runs);
    return WF_ERR_NOMEM;
  }
  pthread_mutex_init(&w.lock, NULL);
  wf_progress_start(&w.progress, "wfloss", o->progress);
  pthread_t threads[MAX_JOBS];
  uint32_t started = 0;
  for (uint32_t t = 1; t < o->jobs; t++, started++)
    if (pthread_create(&threads[started], NULL, sweep_worker, &w))
      break; /* fewer threads: the work still gets done */
  sweep_worker(&w);
  for (uint32_t t = 0; t < started; t++)
    pthread_join(threads[t], NULL);
  pthread_mutex_destroy(&w.lock);
  if (!w.status)
    wf_progress_done(&w.progress);

  for (size_t cell = 0; cell < res->cells && !w.status; cell++)
    for (uint32_t si = 0; si < o->seeds; si++) {
      const double *slot = w.runs + (cell * o->seeds + si) * w.slot;
      stat_add(&res->loss[cell], slot[0]);
      if (isfinite(slot[1]))
        stat_add(&res->keys_lost[cell], slot[1]);
      stat_add(&res->all[cell], slot[2]);
      for (uint32_t nd = 0; nd < nodes; nd++)
        if (isfinite(slot[3 + nd]))
          stat_add(&res->node[cell * nodes + nd], slot[3 + nd]);
    }
  res->errors = w.errors;
  free(w.runs);
  return w.status;
}

static void results_free(Results *r)
{
  free(r->loss);
  free(r->keys_lost);
  free(r->all);
  free(r->node);
  memset(r, 0, sizeof *r);
}

/* ------------------------------------------------------------- printing */

static void print_json_stat(FILE *f, const Stat *s)
{
  fprintf(f, "{\"mean\": ");
  wf_tool_json_number(f, stat_mean(s), 4);
  fprintf(f, ", \"sd\": ");
  wf_tool_json_number(f, stat_sd(s), 4);
  fprintf(f, ", \"min\": ");
  wf_tool_json_number(f, s->n ? s->min : NAN, 4);
  fprintf(f, ", \"max\": ");
  wf_tool_json_number(f, s->n ? s->max : NAN, 4);
  fprintf(f, ", \"n\": %u}", s->n);
}

/* A node name as a CSV column: letters, digits and '_' only. */
static void print_csv_name(const char *s)
{
  for (const unsigned char *p = (const unsigned char *)s; *p; p++)
    putchar((*p >= '0' && *p <= '9') || (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z')
                ? *p
                : '_');
}

static void print_csv_number(double v)
{
  if (isfinite(v))
    printf(",%.4f", v);
  else
    printf(",");
}

static const char *profile_name(WfProfile p)
{
  switch (p) {
  case WF_PROFILE_PREDICTIVE:
    return "predictive";
  case WF_PROFILE_LOWDELAY:
    return "lowdelay";
  case WF_PROFILE_SEGMENT:
    return "segment";
  default:
    return "paper";
  }
}

static void print_table2_json(FILE *f, const Options *o, const Stream *streams)
{
  fprintf(f, "\"table2\": [");
  for (size_t i = 0; i < o->num_key_ints; i++) {
    fprintf(f,
            "%s{\"key_int\": %u, \"kbps\": %.3f, \"kbps_stddev\": %.3f, \"bytes\": %llu, "
            "\"i_frames\": %u, \"bits_per_sample\": {",
            i ? ", " : "", streams[i].key_int, streams[i].kbps, streams[i].kbps_sd,
            (unsigned long long)streams[i].bytes, streams[i].keys);
    for (int a = 0; a < 3; a++) {
      fprintf(f, "%s\"%c\": ", a ? ", " : "", "xyz"[a]);
      wf_tool_json_number(f, streams[i].bits_per_sample[a], 4);
    }
    fprintf(f, "}}");
  }
  fprintf(f, "]");
}

static void print_table2(const Options *o, const Sequence *s, const Stream *streams)
{
  if (o->csv) {
    printf("key_int,kbps,kbps_stddev,bytes,i_frames,bps_x,bps_y,bps_z\n");
    for (size_t i = 0; i < o->num_key_ints; i++) {
      printf("%u,%.3f,%.3f,%llu,%u", streams[i].key_int, streams[i].kbps, streams[i].kbps_sd,
             (unsigned long long)streams[i].bytes, streams[i].keys);
      for (int a = 0; a < 3; a++)
        print_csv_number(streams[i].bits_per_sample[a]);
      printf("\n");
    }
    return;
  }
  if (o->profile == WF_PROFILE_PAPER)
    printf("Table 2: %s (%u frames x %u vertices), %u levels, %.0f Hz, sequence ranges\n",
           s->in.name, s->in.num_frames, s->in.scene->num_vertices, o->levels, s->in.fps);
  else if (o->profile == WF_PROFILE_PREDICTIVE)
    printf("Table 2: %s (%u frames x %u vertices), predictive profile, %u levels, %.0f Hz, "
           "sequence ranges\n",
           s->in.name, s->in.num_frames, s->in.scene->num_vertices, o->levels, s->in.fps);
  else if (o->max_error > 0)
    printf("Table 2: %s (%u frames x %u vertices), %s profile, max error %g, %.0f Hz\n",
           s->in.name, s->in.num_frames, s->in.scene->num_vertices, profile_name(o->profile),
           (double)o->max_error, s->in.fps);
  else
    printf("Table 2: %s (%u frames x %u vertices), %s profile, max error auto, %.0f Hz\n",
           s->in.name, s->in.num_frames, s->in.scene->num_vertices, profile_name(o->profile),
           s->in.fps);
  printf("%-18s | %12s | %9s | %8s\n", "I-frame position", "avg kbps", "std dev", "I-frames");
  for (size_t i = 0; i < o->num_key_ints; i++) {
    char pos[32];
    if (streams[i].key_int)
      snprintf(pos, sizeof pos, "%u", streams[i].key_int);
    else
      snprintf(pos, sizeof pos, "none");
    printf("%-18s | %12.2f | %9.2f | %8u\n", pos, streams[i].kbps, streams[i].kbps_sd,
           streams[i].keys);
  }
  printf("\n");
}

static void print_loss_json(FILE *f, const Options *o, const Sequence *s, const Results *r)
{
  const uint32_t nodes = s->in.scene->num_nodes;
  fprintf(f, "\"loss\": [");
  int first = 1;
  for (size_t ki = 0; ki < o->num_kinds; ki++)
    for (size_t ci = 0; ci < o->num_concealments; ci++)
      for (size_t bi = 0; bi < o->num_bursts; bi++)
        for (size_t ii = 0; ii < o->num_key_ints; ii++)
          for (size_t ri = 0; ri < o->num_rates; ri++) {
            const size_t cell = cell_index(o, ki, ci, bi, ii, ri);
            fprintf(f,
                    "%s\n{\"pattern\": \"%s\", \"concealment\": \"%s\", \"burst\": %g, "
                    "\"key_int\": %u, \"rate\": %g, \"loss\": ",
                    first ? "" : ",", kind_names[o->kinds[ki]],
                    conceal_names[o->concealments[ci]], o->bursts[bi], o->key_ints[ii],
                    o->rates[ri]);
            first = 0;
            print_json_stat(f, &r->loss[cell]);
            fprintf(f, ", \"key_frames_lost\": ");
            print_json_stat(f, &r->keys_lost[cell]);
            fprintf(f, ", \"psnr\": {\"all\": ");
            print_json_stat(f, &r->all[cell]);
            for (uint32_t nd = 0; nd < nodes; nd++) {
              fprintf(f, ", ");
              wf_tool_json_string(f, s->in.scene->nodes[nd].name);
              fprintf(f, ": ");
              print_json_stat(f, &r->node[cell * nodes + nd]);
            }
            fprintf(f, "}}");
          }
  fprintf(f, "]");
}

static void print_loss_csv(const Options *o, const Sequence *s, const Results *r)
{
  const uint32_t nodes = s->in.scene->num_nodes;
  printf("pattern,concealment,burst,key_int,rate,seeds,loss_mean,loss_sd,key_lost_mean,"
         "psnr_all_mean,psnr_all_sd,psnr_all_min,psnr_all_max");
  for (uint32_t nd = 0; nd < nodes; nd++) {
    printf(",");
    print_csv_name(s->in.scene->nodes[nd].name);
    printf("_mean,");
    print_csv_name(s->in.scene->nodes[nd].name);
    printf("_sd");
  }
  printf("\n");
  for (size_t ki = 0; ki < o->num_kinds; ki++)
    for (size_t ci = 0; ci < o->num_concealments; ci++)
      for (size_t bi = 0; bi < o->num_bursts; bi++)
        for (size_t ii = 0; ii < o->num_key_ints; ii++)
          for (size_t ri = 0; ri < o->num_rates; ri++) {
            const size_t cell = cell_index(o, ki, ci, bi, ii, ri);
            printf("%s,%s,%g,%u,%g,%u", kind_names[o->kinds[ki]],
                   conceal_names[o->concealments[ci]], o->bursts[bi], o->key_ints[ii],
                   o->rates[ri], o->seeds);
            print_csv_number(stat_mean(&r->loss[cell]));
            print_csv_number(stat_sd(&r->loss[cell]));
            print_csv_number(stat_mean(&r->keys_lost[cell]));
            print_csv_number(stat_mean(&r->all[cell]));
            print_csv_number(stat_sd(&r->all[cell]));
            print_csv_number(r->all[cell].n ? r->all[cell].min : NAN);
            print_csv_number(r->all[cell].n ? r->all[cell].max : NAN);
            for (uint32_t nd = 0; nd < nodes; nd++) {
              print_csv_number(stat_mean(&r->node[cell * nodes + nd]));
              print_csv_number(stat_sd(&r->node[cell * nodes + nd]));
            }
            printf("\n");
          }
}

/* The nodes of the printed table: --nodes, else Skin and Teeth, else the
 * first two. Returns how many (at most 4). */
static int table_nodes(const Options *o, const WfScene *scene, uint32_t idx[4])
{
  char buf[256];
  snprintf(buf, sizeof buf, "%s", o->nodes ? o->nodes : "Skin,Teeth");
  int count = 0;
  for (char *tok = strtok(buf, ","); tok && count < 4; tok = strtok(NULL, ",")) {
    uint32_t n = 0;
    while (n < scene->num_nodes && strcmp(scene->nodes[n].name, tok))
      n++;
    if (n < scene->num_nodes) {
      idx[count++] = n;
    } else if (o->nodes) {
      fprintf(stderr, "wfloss: no node named '%s'\n", tok);
      return -1;
    }
  }
  if (count == 0)
    for (uint32_t n = 0; n < scene->num_nodes && n < 2; n++)
      idx[count++] = n;
  return count;
}

static void format_stat(char *buf, size_t size, const Stat *s)
{
  if (!s->n)
    snprintf(buf, size, "-");
  else if (s->n == 1)
    snprintf(buf, size, "%.2f", stat_mean(s));
  else
    snprintf(buf, size, "%.2f+-%.2f", stat_mean(s), stat_sd(s));
}

static int print_loss_table(const Options *o, const Sequence *s, const Results *r)
{
  uint32_t idx[4];
  int shown = table_nodes(o, s->in.scene, idx);
  if (shown < 0)
    return WF_ERR_BAD_ARG;
  const uint32_t nodes = s->in.scene->num_nodes;
  for (size_t ki = 0; ki < o->num_kinds; ki++)
    for (size_t ci = 0; ci < o->num_concealments; ci++)
      for (size_t bi = 0; bi < o->num_bursts; bi++) {
        printf("Mean PSNR (dB, mean+-sd over %u seeds): %s patterns, %s concealment, "
               "burst b = %g\n",
               o->seeds, kind_names[o->kinds[ki]], conceal_names[o->concealments[ci]],
               o->bursts[bi]);
        printf("%6s %6s |", "rate%", "lost%");
        for (size_t ii = 0; ii < o->num_key_ints; ii++) {
          char head[32];
          if (o->key_ints[ii])
            snprintf(head, sizeof head, "I every %u", o->key_ints[ii]);
          else
            snprintf(head, sizeof head, "I-frame none");
          printf(" %-*s |", 13 * shown + 8, head);
        }
        printf("\n%6s %6s |", "", "");
        for (size_t ii = 0; ii < o->num_key_ints; ii++) {
          for (int j = 0; j < shown; j++)
            printf(" %12.12s", s->in.scene->nodes[idx[j]].name);
          printf(" %7s |", "all");
        }
        printf("\n");
        for (size_t ri = 0; ri < o->num_rates; ri++) {
          const size_t c0 = cell_index(o, ki, ci, bi, 0, ri);
          printf("%6.1f %6.2f |", o->rates[ri], stat_mean(&r->loss[c0]));
          for (size_t ii = 0; ii < o->num_key_ints; ii++) {
            const size_t cell = cell_index(o, ki, ci, bi, ii, ri);
            for (int j = 0; j < shown; j++) {
              char buf[32];
              format_stat(buf, sizeof buf, &r->node[cell * nodes + idx[j]]);
              printf(" %12s", buf);
            }
            printf(" %7.2f |", stat_mean(&r->all[cell]));
          }
          printf("\n");
        }
        printf("\n");
      }
  return WF_OK;
}

static void print_json(FILE *f, const Options *o, const Sequence *s, const Stream *streams,
                       const Results *res)
{
  fprintf(f, "{\"input\": ");
  wf_tool_json_string(f, s->in.name);
  fprintf(f,
          ", \"frames\": %u, \"vertices\": %u, \"fps\": %.3f, \"levels\": %u, "
          "\"seeds\": %u, \"seed\": %llu, \"nodes\": [",
          s->in.num_frames, s->in.scene->num_vertices, s->in.fps, o->levels, o->seeds,
          (unsigned long long)o->seed);
  for (uint32_t n = 0; n < s->in.scene->num_nodes; n++) {
    fprintf(f, "%s", n ? ", " : "");
    wf_tool_json_string(f, s->in.scene->nodes[n].name);
  }
  fprintf(f, "], ");
  if (o->profile != WF_PROFILE_PAPER) /* the paper's output as it always was */
    fprintf(f, "\"profile\": \"%s\", \"max_error\": %.6g, ", profile_name(o->profile),
            (double)o->max_error);
  print_table2_json(f, o, streams);
  if (!o->table2_only) {
    fprintf(f, ", ");
    print_loss_json(f, o, s, res);
  }
  fprintf(f, "}\n");
}

/* Writes the JSON to a temporary file and runs the plot script on it.
 * Missing Python or matplotlib is a note, not a failure of the run. */
static void plot(const Options *o, const Sequence *s, const Stream *streams,
                 const Results *res)
{
  char json[] = "/tmp/wfloss-XXXXXX";
  int fd = mkstemp(json);
  FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
  if (!f) {
    fprintf(stderr, "wfloss: --plot: cannot create a temporary file: %s\n", strerror(errno));
    if (fd >= 0)
      close(fd);
    return;
  }
  Options jo = *o;
  jo.json = 1;
  print_json(f, &jo, s, streams, res);
  if (fclose(f)) {
    fprintf(stderr, "wfloss: --plot: cannot write %s\n", json);
    unlink(json);
    return;
  }
  const char *script = getenv("WF_PLOT_SCRIPT");
  if (!script || !*script)
    script = WF_PLOT_SCRIPT;
  const char *python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  pid_t pid = fork();
  if (pid == 0) {
    execlp(python, python, script, "--loss", json, "--out", o->plot, (char *)NULL);
    fprintf(stderr, "wfloss: --plot: cannot run %s: %s\n", python, strerror(errno));
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) ||
      WEXITSTATUS(status) != 0)
    fprintf(stderr,
            "wfloss: no plot written (%s %s failed; it needs matplotlib: apt-get "
            "install python3-matplotlib)\n",
            python, script);
  else
    fprintf(stderr, "wfloss: plot -> %s\n", o->plot);
  unlink(json);
}

int main(int argc, char **argv)
{
  Options o;
  if (argc >= 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))) {
    usage(stdout);
    return 0;
  }
  if (!parse_args(argc, argv, &o)) {
    usage(stderr);
    return 2;
  }
  const double t0 = wf_tool_wall_seconds();
  Sequence s;
  if (sequence_load(&o, &s))
    return 1;

  int st = WF_OK;
  uint32_t shown[4];
  if (table_nodes(&o, s.in.scene, shown) < 0) {
    sequence_free(&s);
    return 1;
  }
  Stream *streams = calloc(o.num_key_ints, sizeof *streams);
  Results res;
  memset(&res, 0, sizeof res);
  if (!streams) {
    st = WF_ERR_NOMEM;
    goto done;
  }
  for (size_t i = 0; i < o.num_key_ints && !st; i++)
    st = stream_encode(&s, &o, o.key_ints[i], &streams[i]);
  if (st)
    goto done;
  if (!o.table2_only && (st = run_sweep(&o, &s, streams, &res)))
    goto done;

  if (o.json) {
    print_json(stdout, &o, &s, streams, &res);
  } else if (o.csv) {
    if (o.table2_only)
      print_table2(&o, &s, streams);
    else
      print_loss_csv(&o, &s, &res);
  } else {
    print_table2(&o, &s, streams);
    if (!o.table2_only && (st = print_loss_table(&o, &s, &res)))
      goto done;
  }
  if (o.plot && !o.table2_only)
    plot(&o, &s, streams, &res);
  if (!o.table2_only)
    fprintf(stderr, "wfloss: %s, %zu configurations x %u seeds, %.2f s%s\n", s.in.name,
            res.cells, o.seeds, wf_tool_wall_seconds() - t0,
            res.errors ? " (some frames refused by the decoder were concealed)" : "");

done:
  if (st)
    fprintf(stderr, "wfloss: %s\n", wf_strerror(st));
  results_free(&res);
  for (size_t i = 0; streams && i < o.num_key_ints; i++)
    stream_free(&streams[i]);
  free(streams);
  sequence_free(&s);
  return st ? 1 : 0;
}
