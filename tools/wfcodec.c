/*
 * wfcodec: encode, decode and benchmark animated wireframe meshes with the
 * gst-wireframe codec core, like opus_demo for Opus.
 *
 *   wfcodec encode [input] [coding] -o out.wfc
 *   wfcodec decode in.wfc -o out.pc2 | -o out.glb | --obj 'frames/%04d.obj'
 *   wfcodec bench  [input] [coding] [--json] [--table1] [--runs N]
 *
 * Input: the built-in talking head (764 frames at 30 Hz) by default, another
 * pattern (--pattern cloth|sphere --size N), or --mesh FILE --animation FILE.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "wireframe.h"
#include "wfmeshio.h"
#include "toolutil.h"

typedef struct Options {
  const char *command;
  const char *mesh;
  const char *animation;
  const char *output;
  const char *obj_pattern;
  const char *input; /* decode: the .wfc file */
  WfPattern pattern;
  uint32_t size;
  uint32_t seed;
  uint32_t frames; /* 0 = all */
  double fps;
  int json;
  int progress; /* --progress: also when stderr is not a terminal */
  int table1;
  int runs;
  uint32_t repeat; /* --repeat: the frames this many times over (0, 1: once) */
  double bitrate;  /* --bitrate, bit/s; 0 = off */
  double buffer;   /* --buffer, seconds */
  /* --table-repeats */
  uint32_t table_repeats;
  WfEncoderParams params;
  int segment;         /* --profile segment */
  WfSegmentParams seg; /* its --segment, --components, --key-segments */
} Options;

/* A whole sequence in memory (wf_sequence_load). */
typedef WfSequence Sequence;

static void usage(FILE *f)
{
  fprintf(
      f,
      "usage: wfcodec encode [input] [coding] -o OUT.wfc\n"
      "       wfcodec decode IN.wfc (-o OUT.pc2 | -o OUT.mdd | -o OUT.gltf | -o OUT.glb |\n"
      "                          --obj PATTERN)\n"
      "       wfcodec bench [input] [coding] [--json] [--table1] [--runs N]\n"
      "input:\n"
      "  (default)             the built-in talking head, 764 frames at 30 Hz\n"
      "  --pattern NAME        talking-head | cloth | sphere\n"
      "  --size N              approximate vertex count of cloth and sphere\n"
      "  --seed N              seed of the synthetic motion (default 0, as wftestsrc)\n"
      "  --mesh FILE[,FILE..]  reference mesh (OBJ, OFF, PLY, STL, OM, glTF, FBX, DAE; OBJ\n"
      "                        groups and glTF primitives are nodes), or node files\n"
      "  --animation FILE      PC2, MDD, glTF/FBX/DAE (file#name or #index picks one), or a\n"
      "                        per-frame pattern like frames/%%04d.obj; without --mesh the\n"
      "                        mesh is the scene file or the pattern's first file\n"
      "  --frames N            use only the first N frames\n"
      "  --fps F               frame rate (default: the file's, else 30)\n"
      "coding:\n"
      "  --profile NAME        paper (the paper's scheme, default) | predictive "
      "(mesh-neighbour contexts)\n"
      "                        | lowdelay (one grid from --max-error, space-time prediction)\n"
      "                        | segment (a basis per segment of --segment frames, carried\n"
      "                        over; the low-delay coder for the residual, to --max-error)\n"
      "  --segment N           segment: frames per segment, 1..%u (default 30)\n"
      "  --components N        segment: basis size, 0..%u (default 32)\n"
      "  --key-segments N      segment: a full basis every N segments, 0 = first only "
      "(default 10)\n"
      "  --max-error E         lowdelay, segment: largest |error| per sample in model units\n"
      "                        (0 = auto, 1/4096 of the model's largest extent); --levels "
      "and\n"
      "                        ranges unused\n"
      "  --bitrate K           lowdelay, segment: rate control to K kbit/s (0 = off,\n"
      "                        default), the error chosen per frame or segment (--max-error,\n"
      "                        if set, is its ceiling);\n"
      "                        bench reports the rate of every 1 s window after the first\n"
      "  --buffer S            --bitrate: buffer of S seconds of the target rate (default 1)\n"
      "  --table-repeats N     --bitrate: P-frames after a step change that repeat the new\n"
      "                        step (0..8, default 2): a lost step change then costs only\n"
      "                        the frames until the next that carries it\n"
      "  --repeat N            the input N times over (e.g. a short cycle such as "
      "horse-gallop)\n"
      "  --levels N            quantiser levels, %u..%u (default 256)\n"
      "  --key-int N           I-frame every N frames, 0 = only the first (default 0)\n"
      "  --range-mode M        sequence (two-pass, default) | fixed | adaptive\n"
      "  --range R             max |displacement| for fixed/adaptive (default auto)\n"
      "  --progress            percent done and time left on stderr (default: when it is a\n"
      "                        terminal)\n",
      WF_SEGMENT_MAX_FRAMES, WF_SEGMENT_MAX_COMPONENTS, WF_LEVELS_MIN, WF_LEVELS_MAX);
}

static int parse_uint(const char *s, uint32_t *out)
{
  char *end;
  errno = 0;
  unsigned long v = strtoul(s, &end, 10);
  if (errno || end == s || *end || v > UINT32_MAX || s[0] == '-')
    return 0;
  *out = (uint32_t)v;
  return 1;
}

static int parse_args(int argc, char **argv, Options *o)
{
  memset(o, 0, sizeof *o);
  wf_encoder_params_default(&o->params);
  wf_segment_params_default(&o->seg);
  o->seed = 0;
  o->runs = 5;
  o->table_repeats = WF_RATE_TABLE_REPEATS;
  if (argc < 2)
    return 0;
  o->command = argv[1];
  for (int i = 2; i < argc; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    uint32_t u;
#define NEED_VALUE()                                     \
  do {                                                   \
    if (!v) {                                            \
      fprintf(stderr, "wfcodec: %s needs a value\n", a); \
      return 0;                                          \
    }                                                    \
    i++;                                                 \
  } while (0)
    if (!strcmp(a, "--json")) {
      o->json = 1;
    } else if (!strcmp(a, "--progress")) {
      o->progress = 1;
    } else if (!strcmp(a, "--table1")) {
      o->table1 = 1;
    } else if (!strcmp(a, "--mesh")) {
      NEED_VALUE();
      o->mesh = v;
    } else if (!strcmp(a, "--animation")) {
      NEED_VALUE();
      o->animation = v;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
      NEED_VALUE();
      o->output = v;
    } else if (!strcmp(a, "--obj")) {
      NEED_VALUE();
      o->obj_pattern = v;
    } else if (!strcmp(a, "--pattern")) {
      NEED_VALUE();
      if (!strcmp(v, "talking-head"))
        o->pattern = WF_PATTERN_TALKING_HEAD;
      else if (!strcmp(v, "cloth"))
        o->pattern = WF_PATTERN_CLOTH;
      else if (!strcmp(v, "sphere"))
        o->pattern = WF_PATTERN_SPHERE;
      else {
        fprintf(stderr, "wfcodec: unknown pattern '%s'\n", v);
        return 0;
      }
    } else if (!strcmp(a, "--profile")) {
      NEED_VALUE();
      if (!strcmp(v, "paper"))
        o->params.profile = WF_PROFILE_PAPER;
      else if (!strcmp(v, "predictive"))
        o->params.profile = WF_PROFILE_PREDICTIVE;
      else if (!strcmp(v, "lowdelay"))
        o->params.profile = WF_PROFILE_LOWDELAY;
      else if (!strcmp(v, "segment"))
        o->segment = 1;
      else {
        fprintf(
            stderr,
            "wfcodec: unknown profile '%s' (known: paper, predictive, lowdelay, segment)\n",
            v);
        return 0;
      }
    } else if (!strcmp(a, "--max-error")) {
      NEED_VALUE();
      char *end;
      double e = strtod(v, &end);
      if (end == v || *end ||
          !(e == 0.0 || (e >= WF_MAX_ERROR_MIN && e <= WF_MAX_ERROR_MAX))) {
        fprintf(stderr, "wfcodec: --max-error needs 0 (auto) or %g..%g\n", WF_MAX_ERROR_MIN,
                WF_MAX_ERROR_MAX);
        return 0;
      }
      o->params.max_error = (float)e;
      o->seg.max_error = (float)e;
    } else if (!strcmp(a, "--bitrate") || !strcmp(a, "--buffer")) {
      NEED_VALUE();
      char *end;
      double x = strtod(v, &end);
      int is_rate = !strcmp(a, "--bitrate");
      if (end == v || *end ||
          (is_rate ? !(x == 0.0 || (x * 1000.0 >= WF_RATE_BITRATE_MIN &&
                                    x * 1000.0 <= WF_RATE_BITRATE_MAX))
                   : !(x >= WF_RATE_BUFFER_MIN && x <= WF_RATE_BUFFER_MAX))) {
        if (is_rate)
          fprintf(stderr, "wfcodec: --bitrate needs 0 (off) or %g..%g kbit/s\n",
                  WF_RATE_BITRATE_MIN / 1000.0, WF_RATE_BITRATE_MAX / 1000.0);
        else
          fprintf(stderr, "wfcodec: --buffer needs %g..%g seconds\n", WF_RATE_BUFFER_MIN,
                  WF_RATE_BUFFER_MAX);
        return 0;
      }
      if (is_rate)
        o->bitrate = 1000.0 * x;
      else
        o->buffer = x;
    } else if (!strcmp(a, "--range-mode")) {
      NEED_VALUE();
      if (!strcmp(v, "sequence"))
        o->params.range_mode = WF_RANGE_SEQUENCE;
      else if (!strcmp(v, "fixed"))
        o->params.range_mode = WF_RANGE_FIXED;
      else if (!strcmp(v, "adaptive"))
        o->params.range_mode = WF_RANGE_ADAPTIVE;
      else {
        fprintf(stderr, "wfcodec: unknown range mode '%s'\n", v);
        return 0;
      }
    } else if (!strcmp(a, "--range")) {
      NEED_VALUE();
      o->params.range = (float)atof(v);
    } else if (!strcmp(a, "--fps")) {
      NEED_VALUE();
      o->fps = atof(v);
      if (!(o->fps > 0 && o->fps < 10000)) {
        fprintf(stderr, "wfcodec: bad --fps '%s'\n", v);
        return 0;
      }
    } else if (!strcmp(a, "--segment") || !strcmp(a, "--components") ||
               !strcmp(a, "--key-segments")) {
      NEED_VALUE();
      if (!parse_uint(v, &u) ||
          (!strcmp(a, "--segment") && (u == 0 || u > WF_SEGMENT_MAX_FRAMES)) ||
          (!strcmp(a, "--components") && u > WF_SEGMENT_MAX_COMPONENTS)) {
        fprintf(stderr, "wfcodec: bad %s '%s'\n", a, v);
        return 0;
      }
      if (!strcmp(a, "--segment"))
        o->seg.frames = u;
      else if (!strcmp(a, "--components"))
        o->seg.max_components = u;
      else
        o->seg.key_segments = u;
    } else if (!strcmp(a, "--levels") || !strcmp(a, "--key-int") || !strcmp(a, "--size") ||
               !strcmp(a, "--seed") || !strcmp(a, "--frames") || !strcmp(a, "--runs") ||
               !strcmp(a, "--repeat") || !strcmp(a, "--table-repeats")) {
      NEED_VALUE();
      if (!parse_uint(v, &u)) {
        fprintf(stderr, "wfcodec: %s needs a number, got '%s'\n", a, v);
        return 0;
      }
      if (!strcmp(a, "--levels"))
        o->params.levels = u;
      else if (!strcmp(a, "--key-int"))
        o->params.key_int = u;
      else if (!strcmp(a, "--size"))
        o->size = u;
      else if (!strcmp(a, "--seed"))
        o->seed = u;
      else if (!strcmp(a, "--frames"))
        o->frames = u;
      else if (!strcmp(a, "--repeat"))
        o->repeat = u;
      else if (!strcmp(a, "--table-repeats") && u > WF_RATE_TABLE_REPEATS_MAX) {
        fprintf(stderr, "wfcodec: --table-repeats needs 0..%u\n", WF_RATE_TABLE_REPEATS_MAX);
        return 0;
      } else if (!strcmp(a, "--table-repeats"))
        o->table_repeats = u;
      else
        o->runs = u ? (int)u : 1;
    } else if (a[0] != '-' && !o->input) {
      o->input = a;
    } else {
      fprintf(stderr, "wfcodec: unknown argument '%s'\n", a);
      return 0;
    }
#undef NEED_VALUE
  }
  if (o->params.levels < WF_LEVELS_MIN || o->params.levels > WF_LEVELS_MAX) {
    fprintf(stderr, "wfcodec: --levels must be %u..%u\n", WF_LEVELS_MIN, WF_LEVELS_MAX);
    return 0;
  }
  if (o->bitrate > 0 && !o->segment && o->params.profile != WF_PROFILE_LOWDELAY) {
    fprintf(stderr, "wfcodec: --bitrate needs --profile lowdelay or segment\n");
    return 0;
  }
  if (o->mesh && !o->animation) {
    fprintf(stderr, "wfcodec: --mesh needs --animation\n");
    return 0;
  }
  return 1;
}

/* Loads the whole input sequence into memory. */
static int sequence_load(const Options *o, Sequence *s)
{
  WfSequenceSpec spec = {
      .mesh = o->mesh,
      .animation = o->animation,
      .pattern = o->pattern,
      .size = o->size,
      .seed = o->seed,
      .frames = o->frames,
      .fps = o->fps,
      .flags = WF_SEQUENCE_NODE_FILES,
  };
  WfProgress pr; /* files only: a pattern is made, not read */
  if (o->animation)
    wf_progress_start(&pr, "wfcodec: reading", o->progress);
  int st = wf_sequence_load(&spec, s, o->animation ? wf_progress_callback : NULL, &pr);
  if (st) {
    fprintf(stderr, "wfcodec: %s\n", wf_meshio_last_error());
    return st;
  }
  if (o->animation)
    wf_progress_done(&pr);
  return WF_OK;
}

/* --repeat: the frames n times over, back to back. */
static int sequence_repeat(Sequence *s, uint32_t n)
{
  if (n <= 1)
    return WF_OK;
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  if ((uint64_t)s->num_frames * n > (1u << 20) ||
      (uint64_t)s->num_frames * n * stride > ((uint64_t)1 << 31)) {
    fprintf(stderr, "wfcodec: --repeat %u makes the sequence too long\n", n);
    return WF_ERR_BAD_ARG;
  }
  float *f = realloc(s->frames, (size_t)s->num_frames * n * stride * sizeof(float));
  if (!f)
    return WF_ERR_NOMEM;
  for (uint32_t k = 1; k < n; k++)
    memcpy(f + (size_t)k * s->num_frames * stride, f,
           (size_t)s->num_frames * stride * sizeof(float));
  s->frames = f;
  s->num_frames *= n;
  return WF_OK;
}

/* Figures of one encode + decode of a whole sequence. */
typedef struct BenchResult {
  WfProfile profile;
  uint32_t levels, key_int, frames, vertices;
  float max_error;
  uint64_t samples[3];
  double bits[3]; /* mask + value bits per axis */
  uint64_t total_bytes;
  uint32_t i_frames, p_frames, empty_frames;
  uint64_t clipped;                /* samples clipped by the quantiser range */
  double bits_per_sample[3];       /* axis bits / every input sample of the axis */
  double bits_per_coded_sample[3]; /* axis bits / the non-zero samples coded */
  double bpvf, kbps, kbps_stddev;
  double encode_msps, decode_msps; /* frames only, CPU time, median */
  double encode_ms_per_frame, decode_ms_per_frame;
  double encoder_setup_ms, decoder_setup_ms; /* creating the coder (once per stream) */
  WfMetricsSummary metrics;
  /* --bitrate: the target (kbit/s), and the rate of every window of one
   * second (round(fps) frames) starting after the first second, in % of
   * the target: their mean, lowest and highest, and how many. */
  double target_kbps, window_mean, window_min, window_max;
  uint32_t windows;
  /* frames the rate control coded again; P-frames with a step, repeats */
  uint64_t recoded;
  uint32_t table_frames, table_repeats;
  double worst_error_ratio; /* largest max |error| / the frame's error target */
} BenchResult;

static const char *profile_name(WfProfile p)
{
  return p == WF_PROFILE_PREDICTIVE ? "predictive"
         : p == WF_PROFILE_LOWDELAY ? "lowdelay"
                                    : "paper";
}

/* Clipping is never silent: a clipped sample has more error than the step
 * allows (FIXED mode with a range smaller than the motion). */
static void warn_clipped(uint64_t clipped, uint64_t samples)
{
  if (clipped)
    fprintf(stderr,
            "wfcodec: warning: %llu of %llu samples (%.3g %%) clipped by the quantiser "
            "range; use --range-mode adaptive or a larger --range\n",
            (unsigned long long)clipped, (unsigned long long)samples,
            100.0 * (double)clipped / (double)(samples ? samples : 1));
}

/* The rate control of --bitrate (0 when off). */
static int rate_params(const Options *o, double fps, WfRateParams *rp)
{
  wf_rate_params_default(rp);
  rp->bitrate = o->bitrate;
  rp->fps = fps;
  rp->buffer = o->buffer > 0 ? o->buffer : 1.0;
  rp->max_error = o->params.max_error;
  rp->table_repeats = o->table_repeats;
  return o->bitrate > 0;
}

/* Encodes the sequence; *setup gets the CPU seconds of creating the encoder
 * (and measuring the ranges), *coding those of the frames. */
static int encode_all(const Sequence *s, const WfEncoderParams *params, const WfRateParams *rp,
                      uint8_t *coded, size_t capacity, size_t *used, uint32_t *sizes,
                      float *targets, BenchResult *r, double *setup, double *coding)
{
  int st = WF_OK;
  double t0 = wf_tool_cpu_seconds();
  WfEncoder *enc = wf_encoder_new(s->scene, params, &st);
  if (!enc)
    return st;
  WfRateControl *rate = NULL;
  if (rp) {
    if (!(rate = wf_rate_new(enc, rp, &st))) {
      wf_encoder_free(enc);
      return st;
    }
  }
  if (params->range_mode == WF_RANGE_SEQUENCE &&
      (st = wf_encoder_set_sequence_ranges(enc, s->frames, s->num_frames))) {
    wf_encoder_free(enc);
    return st;
  }
  size_t pos = 0;
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  unsigned last_table = 256;
  double t1 = wf_tool_cpu_seconds();
  for (uint32_t k = 0; k < s->num_frames; k++) {
    WfFrameInfo info;
    size_t n = 0;
    if (rate)
      st =
          wf_rate_encode(rate, s->frames + k * stride, coded + pos, capacity - pos, &n, &info);
    else
      st = wf_encoder_encode(enc, s->frames + k * stride, coded + pos, capacity - pos, &n,
                             &info);
    if (st)
      break;
    sizes[k] = (uint32_t)n;
    if (targets)
      targets[k] = rate ? wf_rate_error(rate) : 0.0f;
    pos += n;
    if (r) {
      for (int a = 0; a < 3; a++) {
        r->samples[a] += info.samples[a];
        r->bits[a] += info.mask_bits[a] + info.value_bits[a];
      }
      r->i_frames += info.type == WF_FRAME_I;
      r->p_frames += info.type == WF_FRAME_P;
      r->empty_frames += info.type == WF_FRAME_EMPTY;
      /* P-frames that carry a table (FORMAT.md "Step change"): a new one,
       * or the current one repeated */
      if (info.type == WF_FRAME_P && n >= 6 && (coded[pos - n] >> 4) == 2) {
        r->table_frames++;
        r->table_repeats += coded[pos - n + 5] == last_table;
      }
      if (info.type != WF_FRAME_EMPTY && n >= 6)
        last_table = coded[pos - n + 5];
    }
  }
  double t2 = wf_tool_cpu_seconds();
  if (setup)
    *setup = t1 - t0;
  if (coding)
    *coding = t2 - t1;
  if (r) {
    r->clipped = wf_encoder_clipped(enc);
    r->recoded = wf_rate_recoded(rate);
  }
  *used = pos;
  wf_rate_free(rate);
  wf_encoder_free(enc);
  return st;
}

/* Decodes every frame; when m is non-NULL, measures against the originals. */
static int decode_all(const Sequence *s, const uint8_t *coded, const uint32_t *sizes,
                      float *out, WfMetrics *m, const float *targets, double *worst,
                      double *setup, double *coding)
{
  int st = WF_OK;
  double t0 = wf_tool_cpu_seconds();
  WfDecoder *dec = wf_decoder_new(s->scene, &st);
  if (!dec)
    return st;
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  size_t pos = 0;
  double t1 = wf_tool_cpu_seconds();
  for (uint32_t k = 0; k < s->num_frames && !st; k++) {
    st = wf_decoder_decode(dec, coded + pos, sizes[k], out, NULL);
    pos += sizes[k];
    if (!st && m)
      st = wf_metrics_add(m, s->frames + k * stride, out, NULL);
    if (!st && targets && worst) {
      /* each frame against its own error target */
      double e = 0;
      for (size_t j = 0; j < stride; j++) {
        double d = fabs((double)out[j] - (double)s->frames[k * stride + j]);
        e = d > e ? d : e;
      }
      e /= targets[k];
      *worst = e > *worst ? e : *worst;
    }
  }
  double t2 = wf_tool_cpu_seconds();
  if (setup)
    *setup = t1 - t0;
  if (coding)
    *coding = t2 - t1;
  wf_decoder_free(dec);
  return st;
}

/* --bitrate: the rate of every window of one second (round(fps) frames,
 * sizes[] bytes per frame) starting after the first second, in % of the
 * target, into r. */
static void rate_windows(const uint32_t *sizes, uint32_t frames, double fps, double bitrate,
                         BenchResult *r)
{
  uint32_t w = (uint32_t)lround(fps);
  w = w ? w : 1;
  r->target_kbps = bitrate / 1000.0;
  r->window_min = INFINITY;
  r->window_max = 0;
  double sum = 0;
  for (uint32_t k = w; k + w <= frames; k++) {
    double bits = 0;
    for (uint32_t j = k; j < k + w; j++)
      bits += 8.0 * sizes[j];
    double pct = 100.0 * bits * fps / w / bitrate;
    sum += pct;
    r->window_min = pct < r->window_min ? pct : r->window_min;
    r->window_max = pct > r->window_max ? pct : r->window_max;
    r->windows++;
  }
  r->window_mean = r->windows ? sum / r->windows : 0;
  if (!r->windows)
    r->window_min = 0;
}

static int bench_one(const Sequence *s, const WfEncoderParams *params, const WfRateParams *rp,
                     int runs, BenchResult *r)
{
  memset(r, 0, sizeof *r);
  r->profile = params->profile;
  r->levels = params->levels;
  r->max_error = params->max_error;
  r->key_int = params->key_int;
  r->frames = s->num_frames;
  r->vertices = s->scene->num_vertices;

  int st = WF_OK;
  WfEncoder *probe = wf_encoder_new(s->scene, params, &st);
  if (!probe)
    return st;
  size_t bound = wf_encoder_frame_bound(probe);
  wf_encoder_free(probe);

  const size_t stride = (size_t)s->scene->num_vertices * 3;
  size_t capacity = bound * s->num_frames;
  uint8_t *coded = malloc(capacity);
  uint32_t *sizes = calloc(s->num_frames, sizeof *sizes);
  float *out = malloc(stride * sizeof(float));
  double *enc_t = calloc((size_t)runs, sizeof(double));
  double *dec_t = calloc((size_t)runs, sizeof(double));
  double *enc_s = calloc((size_t)runs, sizeof(double));
  double *dec_s = calloc((size_t)runs, sizeof(double));
  WfMetrics *m = wf_metrics_new(s->scene, s->num_frames);
  const double bitrate = rp ? rp->bitrate : 0.0;
  float *targets = bitrate > 0 ? calloc(s->num_frames, sizeof(float)) : NULL;
  if (!coded || !sizes || !out || !enc_t || !dec_t || !enc_s || !dec_s || !m ||
      (bitrate > 0 && !targets)) {
    st = WF_ERR_NOMEM;
    goto done;
  }

  size_t used = 0;
  for (int run = 0; run < runs && !st; run++) {
    BenchResult scratch;
    memset(&scratch, 0, sizeof scratch);
    st = encode_all(s, params, rp, coded, capacity, &used, sizes, targets,
                    run == 0 ? r : &scratch, &enc_s[run], &enc_t[run]);
  }
  if (st)
    goto done;
  for (int run = 0; run < runs && !st; run++) {
    st = decode_all(s, coded, sizes, out, NULL, NULL, NULL, &dec_s[run], &dec_t[run]);
  }
  if (st)
    goto done;

  /* One more decode for the metrics, checked against the encoder's loop. */
  st = decode_all(s, coded, sizes, out, m, targets, &r->worst_error_ratio, NULL, NULL);
  if (st)
    goto done;
  if (bitrate > 0)
    rate_windows(sizes, s->num_frames, s->fps, bitrate, r);
  wf_metrics_summary(m, &r->metrics);

  r->total_bytes = used;
  double samples_total = (double)stride * s->num_frames;
  for (int a = 0; a < 3; a++) {
    r->bits_per_sample[a] = r->bits[a] / ((double)s->scene->num_vertices * s->num_frames);
    r->bits_per_coded_sample[a] = r->samples[a] ? r->bits[a] / (double)r->samples[a] : 0.0;
  }
  r->bpvf = 8.0 * (double)used / ((double)s->scene->num_vertices * s->num_frames);
  r->kbps = 8.0 * (double)used * s->fps / s->num_frames / 1000.0;
  double var = 0;
  for (uint32_t k = 0; k < s->num_frames; k++) {
    double kb = 8.0 * sizes[k] * s->fps / 1000.0 - r->kbps;
    var += kb * kb;
  }
  r->kbps_stddev = s->num_frames > 1 ? sqrt(var / (s->num_frames - 1)) : 0.0;
  r->encode_msps = samples_total / wf_tool_median(enc_t, (size_t)runs) / 1e6;
  r->decode_msps = samples_total / wf_tool_median(dec_t, (size_t)runs) / 1e6;
  r->encode_ms_per_frame = 1e3 * wf_tool_median(enc_t, (size_t)runs) / s->num_frames;
  r->decode_ms_per_frame = 1e3 * wf_tool_median(dec_t, (size_t)runs) / s->num_frames;
  r->encoder_setup_ms = 1e3 * wf_tool_median(enc_s, (size_t)runs);
  r->decoder_setup_ms = 1e3 * wf_tool_median(dec_s, (size_t)runs);

done:
  free(targets);
  wf_metrics_free(m);
  free(dec_t);
  free(enc_t);
  free(dec_s);
  free(enc_s);
  free(out);
  free(sizes);
  free(coded);
  return st;
}

static void print_bench(const Sequence *s, const BenchResult *r, int json)
{
  if (json) {
    printf("{\"input\": ");
    wf_tool_json_string(stdout, s->name);
    printf(
        ", \"frames\": %u, \"vertices\": %u, \"fps\": %.3f, "
        "\"profile\": \"%s\", \"levels\": %u, \"max_error\": %.6g, \"key_int\": %u, "
        "\"bits_per_sample\": {\"x\": %.4f, \"y\": %.4f, \"z\": %.4f}, "
        "\"bits_per_coded_sample\": {\"x\": %.4f, \"y\": %.4f, \"z\": %.4f}, "
        "\"coded_samples\": {\"x\": %llu, \"y\": %llu, \"z\": %llu}, "
        "\"bpvf\": %.4f, \"kbps\": %.3f, \"kbps_stddev\": %.3f, \"bytes\": %llu, "
        "\"i_frames\": %u, \"p_frames\": %u, \"empty_frames\": %u, "
        "\"psnr_db\": %.4f, \"kg_error\": %.6f, \"max_abs_error\": %.6g, \"rms_error\": %.6g, "
        "\"peak\": %.6g, \"clipped\": %llu, "
        "\"encode_msamples_per_s\": %.3f, \"decode_msamples_per_s\": %.3f, "
        "\"encode_ms_per_frame\": %.4f, \"decode_ms_per_frame\": %.4f, "
        "\"encoder_setup_ms\": %.3f, \"decoder_setup_ms\": %.3f",
        r->frames, r->vertices, s->fps, profile_name(r->profile), r->levels,
        (double)r->max_error, r->key_int, r->bits_per_sample[0], r->bits_per_sample[1],
        r->bits_per_sample[2], r->bits_per_coded_sample[0], r->bits_per_coded_sample[1],
        r->bits_per_coded_sample[2], (unsigned long long)r->samples[0],
        (unsigned long long)r->samples[1], (unsigned long long)r->samples[2], r->bpvf, r->kbps,
        r->kbps_stddev, (unsigned long long)r->total_bytes, r->i_frames, r->p_frames,
        r->empty_frames, r->metrics.mean_psnr_db, r->metrics.kg_error,
        r->metrics.max_abs_error, r->metrics.rms_error, r->metrics.peak,
        (unsigned long long)r->clipped, r->encode_msps, r->decode_msps, r->encode_ms_per_frame,
        r->decode_ms_per_frame, r->encoder_setup_ms, r->decoder_setup_ms);
    if (r->target_kbps > 0)
      printf(", \"bitrate\": {\"target_kbps\": %.3f, \"windows\": %u, "
             "\"window_mean_pct\": %.2f, \"window_min_pct\": %.2f, \"window_max_pct\": %.2f, "
             "\"worst_error_over_target\": %.4f, \"recoded\": %llu, \"table_frames\": %u, "
             "\"table_repeats\": %u}",
             r->target_kbps, r->windows, r->window_mean, r->window_min, r->window_max,
             r->worst_error_ratio, (unsigned long long)r->recoded, r->table_frames,
             r->table_repeats);
    printf("}\n");
    return;
  }
  printf("input            %s: %u frames x %u vertices (%u nodes) at %.2f fps\n", s->name,
         r->frames, r->vertices, s->scene->num_nodes, s->fps);
  printf("coding           %s profile, %u levels, key-int %u (%u I, %u P, %u empty)\n",
         profile_name(r->profile), r->levels, r->key_int, r->i_frames, r->p_frames,
         r->empty_frames);
  printf("bits/sample      x %.3f  y %.3f  z %.3f  (over all %u x %u samples per axis)\n",
         r->bits_per_sample[0], r->bits_per_sample[1], r->bits_per_sample[2], r->frames,
         r->vertices);
  printf("bits/coded       x %.3f  y %.3f  z %.3f  (over the %.1f, %.1f, %.1f non-zero "
         "samples per frame)\n",
         r->bits_per_coded_sample[0], r->bits_per_coded_sample[1], r->bits_per_coded_sample[2],
         (double)r->samples[0] / r->frames, (double)r->samples[1] / r->frames,
         (double)r->samples[2] / r->frames);
  printf("size             %llu bytes, %.3f bits/vertex/frame, %.2f kbps (sd %.2f)\n",
         (unsigned long long)r->total_bytes, r->bpvf, r->kbps, r->kbps_stddev);
  printf("quality          PSNR %.2f dB, KG error %.4f, max error %.4g (R = %.4g)\n",
         r->metrics.mean_psnr_db, r->metrics.kg_error, r->metrics.max_abs_error,
         r->metrics.peak);
  if (r->target_kbps > 0)
    printf(
        "rate control     target %.2f kbps: 1 s windows after the first second (%u): mean "
        "%.1f %%, lowest %.1f %%, highest %.1f %% of target; max error <= %.4f x the target\n",
        r->target_kbps, r->windows, r->window_mean, r->window_min, r->window_max,
        r->worst_error_ratio);
  if (r->target_kbps > 0)
    printf("                 %llu frames coded again; %u P-frames carry a step (%u of them "
           "repeat the current one)\n",
           (unsigned long long)r->recoded, r->table_frames, r->table_repeats);
  if (r->clipped)
    printf("clipped          %llu samples outside the quantiser range\n",
           (unsigned long long)r->clipped);
  printf("speed            encode %.2f, decode %.2f M samples/s (median, thread CPU time)\n",
         r->encode_msps, r->decode_msps);
  printf("per frame        encode %.3f, decode %.3f ms; setup encoder %.2f, decoder %.2f ms\n",
         r->encode_ms_per_frame, r->decode_ms_per_frame, r->encoder_setup_ms,
         r->decoder_setup_ms);
}

/* The paper's Table 1 layout: levels 256/128/64/32 x I-frame only first,
 * every 20, every 8; printed per input sample and per coded sample. */
static int run_table1(const Sequence *s, const Options *o)
{
  static const uint32_t levels[] = {256, 128, 64, 32};
  static const uint32_t key_ints[] = {0, 20, 8};
  BenchResult r[4][3];
  for (size_t li = 0; li < 4; li++)
    for (size_t ki = 0; ki < 3; ki++) {
      WfEncoderParams p = o->params;
      p.levels = levels[li];
      p.key_int = key_ints[ki];
      int st = bench_one(s, &p, NULL, 1, &r[li][ki]);
      if (st) {
        fprintf(stderr, "wfcodec: %s\n", wf_strerror(st));
        return st;
      }
    }
  if (o->json) {
    printf("{\"input\": ");
    wf_tool_json_string(stdout, s->name);
    printf(", \"table1\": [");
    for (size_t li = 0; li < 4; li++)
      for (size_t ki = 0; ki < 3; ki++) {
        const BenchResult *b = &r[li][ki];
        printf("%s{\"levels\": %u, \"key_int\": %u, "
               "\"bits_per_sample\": {\"x\": %.4f, \"y\": %.4f, \"z\": %.4f}, "
               "\"bits_per_coded_sample\": {\"x\": %.4f, \"y\": %.4f, \"z\": %.4f}, "
               "\"kbps\": %.3f, \"psnr_db\": %.3f}",
               li || ki ? ", " : "", b->levels, b->key_int, b->bits_per_sample[0],
               b->bits_per_sample[1], b->bits_per_sample[2], b->bits_per_coded_sample[0],
               b->bits_per_coded_sample[1], b->bits_per_coded_sample[2], b->kbps,
               b->metrics.mean_psnr_db);
      }
    printf("]}\n");
    return WF_OK;
  }
  for (int coded = 0; coded < 2; coded++) {
    printf("Table 1: %s (%u frames x %u vertices), bits per %s\n", s->name, s->num_frames,
           s->scene->num_vertices,
           coded ? "coded (non-zero) sample, masks included"
                 : "sample (every vertex, every frame)");
    printf("%-7s | %-23s | %-23s | %-23s\n", "levels", "I-frame only frame 1",
           "I-frame every 20", "I-frame every 8");
    printf("%-7s | %7s %7s %7s | %7s %7s %7s | %7s %7s %7s\n", "", "x", "y", "z", "x", "y",
           "z", "x", "y", "z");
    for (size_t li = 0; li < 4; li++) {
      printf("%-7u |", levels[li]);
      for (size_t ki = 0; ki < 3; ki++) {
        const double *b = coded ? r[li][ki].bits_per_coded_sample : r[li][ki].bits_per_sample;
        printf(" %7.3f %7.3f %7.3f |", b[0], b[1], b[2]);
      }
      printf("\n");
    }
    printf("\n");
  }
  return WF_OK;
}

/* --profile segment: the whole sequence as units (one basis unit per
 * segment, one unit per frame) into one growing buffer; sizes[i] is unit
 * i's length. *coding gets the CPU seconds of coding. */
typedef struct SegUnits {
  uint8_t *data;
  size_t size, cap;
  uint32_t *sizes;
  uint8_t *basis; /* unit i is a basis unit */
  uint32_t n, bases, keys;
} SegUnits;

static void seg_units_clear(SegUnits *u)
{
  free(u->data);
  free(u->sizes);
  free(u->basis);
  memset(u, 0, sizeof(*u));
}

static int seg_drain(WfSegmentEncoder *enc, SegUnits *u, uint32_t max_units)
{
  while (wf_segment_encoder_pending(enc)) {
    size_t need = wf_segment_encoder_next_size(enc), n = 0;
    if (u->size + need > u->cap) {
      size_t cap = u->cap ? u->cap : 1u << 20;
      while (cap < u->size + need)
        cap *= 2;
      uint8_t *d = realloc(u->data, cap);
      if (!d)
        return WF_ERR_NOMEM;
      u->data = d;
      u->cap = cap;
    }
    if (u->n >= max_units)
      return WF_ERR_BAD_ARG;
    WfSegmentUnit info;
    int st = wf_segment_encoder_next(enc, u->data + u->size, u->cap - u->size, &n, &info);
    if (st)
      return st;
    u->basis[u->n] = info.type == WF_SEGMENT_UNIT_BASIS;
    u->sizes[u->n++] = (uint32_t)n;
    u->size += n;
    u->bases += info.type == WF_SEGMENT_UNIT_BASIS;
    u->keys += info.key;
  }
  return WF_OK;
}

/* The frames of units [*from, u->n) get the error target e. */
static void seg_targets(const SegUnits *u, uint32_t *from, uint32_t *frame, float e,
                        float *targets)
{
  for (; *from < u->n; (*from)++)
    if (!u->basis[*from])
      targets[(*frame)++] = e;
}

/* With rp (--bitrate), through the rate control: targets[] (when not
 * NULL) then gets the error of every frame's segment, *recoded the
 * segments coded again. */
static int seg_encode_all(const Sequence *s, const WfSegmentParams *sp, const WfRateParams *rp,
                          SegUnits *u, float *targets, uint64_t *recoded, double *setup,
                          double *coding)
{
  memset(u, 0, sizeof(*u));
  /* every frame a unit, and a basis unit per segment (at most one per frame) */
  uint32_t max_units = 2u * s->num_frames + 1u;
  int st = WF_OK;
  double t0 = wf_tool_cpu_seconds();
  WfSegmentEncoder *enc = wf_segment_encoder_new(s->scene, sp, &st);
  if (!enc)
    return st;
  WfRateControl *rate = rp ? wf_rate_new_segment(enc, s->scene, rp, &st) : NULL;
  u->sizes = malloc(max_units * sizeof(uint32_t));
  u->basis = malloc(max_units);
  if ((rp && !rate) || !u->sizes || !u->basis) {
    wf_segment_encoder_free(enc);
    return rp && !rate ? st : WF_ERR_NOMEM;
  }
  double t1 = wf_tool_cpu_seconds();
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  uint32_t from = 0, frame = 0;
  for (uint32_t k = 0; k < s->num_frames && !st; k++) {
    st = rate ? wf_rate_push(rate, s->frames + k * stride)
              : wf_segment_encoder_push(enc, s->frames + k * stride);
    if (!st)
      st = seg_drain(enc, u, max_units);
    if (!st && targets)
      seg_targets(u, &from, &frame, wf_rate_error(rate), targets);
  }
  if (!st)
    st = rate ? wf_rate_flush(rate) : wf_segment_encoder_flush(enc);
  if (!st)
    st = seg_drain(enc, u, max_units);
  if (!st && targets)
    seg_targets(u, &from, &frame, wf_rate_error(rate), targets);
  double t2 = wf_tool_cpu_seconds();
  if (setup)
    *setup = t1 - t0;
  if (coding)
    *coding = t2 - t1;
  if (recoded)
    *recoded = wf_rate_recoded(rate);
  wf_rate_free(rate);
  wf_segment_encoder_free(enc);
  return st;
}

/* Decodes every unit; with m, measures the frames against the originals,
 * with targets and worst each frame against its error target. */
static int seg_decode_all(const Sequence *s, const SegUnits *u, float *out, WfMetrics *m,
                          const float *targets, double *worst, double *setup, double *coding)
{
  int st = WF_OK;
  double t0 = wf_tool_cpu_seconds();
  WfSegmentDecoder *dec = wf_segment_decoder_new(s->scene, &st);
  if (!dec)
    return st;
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  size_t pos = 0;
  uint32_t frame = 0;
  double t1 = wf_tool_cpu_seconds();
  for (uint32_t i = 0; i < u->n && !st; i++) {
    WfSegmentUnit info;
    st = wf_segment_decoder_decode(dec, u->data + pos, u->sizes[i], out, &info);
    pos += u->sizes[i];
    if (!st && info.type == WF_SEGMENT_UNIT_FRAME) {
      if (m && frame < s->num_frames)
        st = wf_metrics_add(m, s->frames + frame * stride, out, NULL);
      if (targets && worst && frame < s->num_frames) {
        double e = 0;
        for (size_t j = 0; j < stride; j++) {
          double d = fabs((double)out[j] - (double)s->frames[frame * stride + j]);
          e = d > e ? d : e;
        }
        e /= targets[frame];
        *worst = e > *worst ? e : *worst;
      }
      frame++;
    }
  }
  double t2 = wf_tool_cpu_seconds();
  if (!st && frame != s->num_frames)
    st = WF_ERR_CORRUPT;
  if (setup)
    *setup = t1 - t0;
  if (coding)
    *coding = t2 - t1;
  wf_segment_decoder_free(dec);
  return st;
}

static int bench_segment(const Sequence *s, const Options *o)
{
  const int runs = o->runs > 0 ? o->runs : 1;
  const size_t stride = (size_t)s->scene->num_vertices * 3;
  double *et = calloc((size_t)runs * 4, sizeof(double));
  float *out = malloc(stride * sizeof(float));
  WfMetrics *m = wf_metrics_new(s->scene, s->num_frames);
  WfRateParams rp;
  const int rate = rate_params(o, s->fps, &rp);
  float *targets = rate ? calloc(s->num_frames, sizeof(float)) : NULL;
  uint32_t *fsizes = rate ? calloc(s->num_frames, sizeof(uint32_t)) : NULL;
  BenchResult rr;
  memset(&rr, 0, sizeof(rr));
  double seg_mean = 0, seg_min = 0, seg_max = 0;
  uint32_t seg_n = 0;
  SegUnits u;
  memset(&u, 0, sizeof(u));
  int st = et && out && m && (!rate || (targets && fsizes)) ? WF_OK : WF_ERR_NOMEM;
  for (int r = 0; r < runs && !st; r++) {
    seg_units_clear(&u);
    st = seg_encode_all(s, &o->seg, rate ? &rp : NULL, &u, targets, &rr.recoded,
                        &et[2 * runs + r], &et[r]);
    wf_metrics_reset(m);
    rr.worst_error_ratio = 0;
    if (!st)
      st = seg_decode_all(s, &u, out, m, targets, &rr.worst_error_ratio, &et[3 * runs + r],
                          &et[runs + r]);
  }
  if (!st && rate) {
    /* the access units: a basis unit counts with the frame after it */
    uint32_t frame = 0, basis = 0;
    for (uint32_t i = 0; i < u.n && frame < s->num_frames; i++) {
      if (u.basis[i]) {
        basis += u.sizes[i];
        continue;
      }
      fsizes[frame++] = basis + u.sizes[i];
      basis = 0;
    }
    rate_windows(fsizes, s->num_frames, s->fps, rp.bitrate, &rr);
    /* the segments after the first (the full ones), each against its
     * budget: what the controller sets; a window that straddles two also
     * depends on how each spreads its bits (the basis comes first) */
    const uint32_t F = o->seg.frames;
    seg_min = INFINITY;
    double sum = 0;
    for (uint32_t k = F; k + F <= s->num_frames; k += F) {
      double bits = 0;
      for (uint32_t j = k; j < k + F; j++)
        bits += 8.0 * fsizes[j];
      double pct = 100.0 * bits * s->fps / F / rp.bitrate;
      sum += pct;
      seg_min = pct < seg_min ? pct : seg_min;
      seg_max = pct > seg_max ? pct : seg_max;
      seg_n++;
    }
    seg_mean = seg_n ? sum / seg_n : 0;
    if (!seg_n)
      seg_min = 0;
  }
  if (!st) {
    WfMetricsSummary sum;
    wf_metrics_summary(m, &sum);
    double samples = (double)s->num_frames * stride;
    double bpvf = 8.0 * u.size / ((double)s->num_frames * s->scene->num_vertices);
    double kbps = 8.0 * u.size * s->fps / s->num_frames / 1000.0;
    double enc_s = wf_tool_median(et, (size_t)runs),
           dec_s = wf_tool_median(et + runs, (size_t)runs);
    float max_error = o->seg.max_error;
    if (o->json) {
      printf("{\"input\": ");
      wf_tool_json_string(stdout, s->name);
      printf(
          ", \"frames\": %u, \"vertices\": %u, \"fps\": %.3f, \"profile\": \"segment\", "
          "\"segment\": %u, \"components\": %u, \"key_segments\": %u, \"max_error\": %.6g, "
          "\"basis_units\": %u, \"key_units\": %u, \"bpvf\": %.4f, \"kbps\": %.3f, "
          "\"bytes\": %llu, \"psnr_db\": %.4f, \"kg_error\": %.6f, \"max_abs_error\": %.6g, "
          "\"rms_error\": %.6g, \"peak\": %.6g, \"encode_msamples_per_s\": %.3f, "
          "\"decode_msamples_per_s\": %.3f, \"encode_ms_per_frame\": %.4f, "
          "\"decode_ms_per_frame\": %.4f",
          s->num_frames, s->scene->num_vertices, s->fps, o->seg.frames, o->seg.max_components,
          o->seg.key_segments, (double)max_error, u.bases, u.keys, bpvf, kbps,
          (unsigned long long)u.size, sum.mean_psnr_db, sum.kg_error, sum.max_abs_error,
          sum.rms_error, sum.peak, samples / enc_s / 1e6, samples / dec_s / 1e6,
          1e3 * enc_s / s->num_frames, 1e3 * dec_s / s->num_frames);
      if (rate)
        printf(", \"bitrate\": {\"target_kbps\": %.3f, \"windows\": %u, "
               "\"window_mean_pct\": %.2f, \"window_min_pct\": %.2f, "
               "\"window_max_pct\": %.2f, \"worst_error_over_target\": %.4f, "
               "\"recoded_segments\": %llu, \"segments\": %u, \"segment_mean_pct\": %.2f, "
               "\"segment_min_pct\": %.2f, \"segment_max_pct\": %.2f}",
               rr.target_kbps, rr.windows, rr.window_mean, rr.window_min, rr.window_max,
               rr.worst_error_ratio, (unsigned long long)rr.recoded, seg_n, seg_mean, seg_min,
               seg_max);
      printf("}\n");
    } else {
      printf("input            %s: %u frames x %u vertices (%u nodes) at %.2f fps\n", s->name,
             s->num_frames, s->scene->num_vertices, s->scene->num_nodes, s->fps);
      printf("coding           segment profile, %u frames per segment, %u components, key "
             "every %u segments (%u basis units, %u key)\n",
             o->seg.frames, o->seg.max_components, o->seg.key_segments, u.bases, u.keys);
      printf("size             %llu bytes, %.3f bits/vertex/frame, %.2f kbps\n",
             (unsigned long long)u.size, bpvf, kbps);
      printf("quality          PSNR %.2f dB, KG error %.4f, max error %.4g (R = %.4g)\n",
             sum.mean_psnr_db, sum.kg_error, sum.max_abs_error, sum.peak);
      printf(
          "speed            encode %.2f, decode %.2f M samples/s (median, thread CPU time)\n",
          samples / enc_s / 1e6, samples / dec_s / 1e6);
      printf("per frame        encode %.3f, decode %.3f ms\n", 1e3 * enc_s / s->num_frames,
             1e3 * dec_s / s->num_frames);
      if (rate)
        printf("rate control     target %.2f kbps: 1 s windows after the first second (%u): "
               "mean %.1f %%, lowest %.1f %%, highest %.1f %% of target; max error <= %.4f x "
               "the target\n                 segments after the first (%u): mean %.1f %%, "
               "lowest %.1f %%, highest %.1f %% of their budget; %llu segments coded "
               "again\n",
               rr.target_kbps, rr.windows, rr.window_mean, rr.window_min, rr.window_max,
               rr.worst_error_ratio, seg_n, seg_mean, seg_min, seg_max,
               (unsigned long long)rr.recoded);
    }
  } else {
    fprintf(stderr, "wfcodec: %s\n", wf_strerror(st));
  }
  seg_units_clear(&u);
  wf_metrics_free(m);
  free(fsizes);
  free(targets);
  free(out);
  free(et);
  return st;
}

static int write_all(FILE *f, const void *data, size_t n)
{
  return fwrite(data, 1, n, f) == n ? WF_OK : WF_MESHIO_ERR_IO;
}

/* encode --profile segment: the container header, then every unit as a
 * record (FORMAT.md "Segment mode", "Carriage"). */
static int encode_segment(const Sequence *s, const Options *o)
{
  SegUnits u;
  WfRateParams rp;
  const int rate = rate_params(o, s->fps, &rp);
  int st = seg_encode_all(s, &o->seg, rate ? &rp : NULL, &u, NULL, NULL, NULL, NULL);
  size_t hsize = wf_container_header_size(s->scene), n = 0;
  uint8_t *hdr = st ? NULL : malloc(hsize);
  FILE *f = NULL;
  if (!st && !hdr)
    st = WF_ERR_NOMEM;
  if (!st)
    st = wf_container_write_header(s->scene, s->fps, hdr, hsize, &n);
  if (st) {
    fprintf(stderr, "wfcodec: encoding failed: %s\n", wf_strerror(st));
    goto done;
  }
  if (!(f = fopen(o->output, "wb"))) {
    fprintf(stderr, "wfcodec: cannot write %s: %s\n", o->output, strerror(errno));
    st = WF_MESHIO_ERR_IO;
    goto done;
  }
  st = write_all(f, hdr, n);
  size_t pos = 0;
  for (uint32_t i = 0; i < u.n && !st; i++) {
    uint8_t len[4];
    for (int b = 0; b < 4; b++)
      len[b] = (uint8_t)(u.sizes[i] >> (8 * b));
    st = write_all(f, len, 4);
    if (!st)
      st = write_all(f, u.data + pos, u.sizes[i]);
    pos += u.sizes[i];
  }
  if (fclose(f) && !st)
    st = WF_MESHIO_ERR_IO;
  if (st)
    fprintf(stderr, "wfcodec: cannot write %s\n", o->output);
  else
    fprintf(stderr,
            "wfcodec: %u frames in %u segments, %llu bytes of units, %.2f kbps -> %s\n",
            s->num_frames, u.bases, (unsigned long long)u.size,
            8.0 * u.size * s->fps / s->num_frames / 1000.0, o->output);
done:
  free(hdr);
  seg_units_clear(&u);
  return st;
}

static int cmd_encode(const Options *o)
{
  if (!o->output) {
    fprintf(stderr, "wfcodec encode: -o OUT.wfc is required\n");
    return 2;
  }
  Sequence s;
  int st = sequence_load(o, &s);
  if (st)
    return 1;
  if (sequence_repeat(&s, o->repeat)) {
    wf_sequence_clear(&s);
    return 1;
  }
  if (o->segment) {
    st = encode_segment(&s, o);
    wf_sequence_clear(&s);
    return st ? 1 : 0;
  }
  WfRateControl *rate = NULL;
  WfRateParams rp;
  WfEncoder *enc = wf_encoder_new(s.scene, &o->params, &st);
  if (enc && rate_params(o, s.fps, &rp))
    rate = wf_rate_new(enc, &rp, &st);
  if (!enc || (o->bitrate > 0 && !rate)) {
    fprintf(stderr, "wfcodec: %s\n", wf_strerror(st));
    wf_encoder_free(enc);
    wf_sequence_clear(&s);
    return 1;
  }
  size_t hsize = wf_container_header_size(s.scene);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc((hsize > bound ? hsize : bound) + 4);
  FILE *f = fopen(o->output, "wb");
  if (!buf || !f) {
    fprintf(stderr, "wfcodec: cannot write %s: %s\n", o->output, strerror(errno));
    st = WF_MESHIO_ERR_IO;
    goto done;
  }
  size_t n = 0;
  if (o->params.range_mode == WF_RANGE_SEQUENCE)
    st = wf_encoder_set_sequence_ranges(enc, s.frames, s.num_frames);
  if (!st)
    st = wf_container_write_header(s.scene, s.fps, buf, hsize, &n);
  if (!st)
    st = write_all(f, buf, n);
  uint64_t total = 0;
  WfProgress pr;
  wf_progress_start(&pr, "wfcodec: encoding", o->progress);
  for (uint32_t k = 0; k < s.num_frames && !st; k++) {
    const float *fr = s.frames + (size_t)k * s.scene->num_vertices * 3;
    st = rate ? wf_rate_encode(rate, fr, buf + 4, bound, &n, NULL)
              : wf_encoder_encode(enc, fr, buf + 4, bound, &n, NULL);
    wf_progress_update(&pr, k + 1.0, s.num_frames);
    if (st)
      break;
    for (int b = 0; b < 4; b++)
      buf[b] = (uint8_t)(n >> (8 * b));
    st = write_all(f, buf, n + 4);
    total += n;
  }
  if (!st) {
    wf_progress_done(&pr);
    warn_clipped(wf_encoder_clipped(enc), (uint64_t)s.num_frames * s.scene->num_vertices * 3);
  }
  if (!st)
    fprintf(stderr, "wfcodec: %u frames, %llu bytes of frames, %.2f kbps -> %s\n",
            s.num_frames, (unsigned long long)total,
            8.0 * total * s.fps / s.num_frames / 1000.0, o->output);
  else
    fprintf(stderr, "wfcodec: encoding failed: %s\n", wf_meshio_strerror(st));
done:
  if (f && fclose(f) && !st)
    st = WF_MESHIO_ERR_IO;
  free(buf);
  wf_rate_free(rate);
  wf_encoder_free(enc);
  wf_sequence_clear(&s);
  return st ? 1 : 0;
}

static int cmd_decode(const Options *o)
{
  if (!o->input || (!o->output && !o->obj_pattern)) {
    fprintf(stderr, "wfcodec decode: IN.wfc and -o OUT.pc2 or --obj PATTERN are required\n");
    return 2;
  }
  size_t size = 0;
  uint8_t *data = NULL;
  if (wf_meshio_read_file(o->input, &data, &size)) {
    fprintf(stderr, "wfcodec: %s\n", wf_meshio_last_error());
    return 1;
  }
  WfScene *scene = NULL;
  double fps = 0;
  size_t pos = 0;
  int st = wf_container_read_header(data, size, &scene, &fps, &pos);
  if (st) {
    fprintf(stderr, "wfcodec: %s is not a valid .wfc file: %s\n", o->input, wf_strerror(st));
    free(data);
    return 1;
  }
  /* a segment-mode file: its first record is a segment unit */
  const uint8_t *first;
  size_t first_size;
  WfProfile profile = WF_PROFILE_PAPER;
  if (!wf_container_next_frame(data + pos, size - pos, &first, &first_size, NULL) &&
      ((first[0] >> 2) & 3u) == (unsigned)WF_PROFILE_SEGMENT)
    profile = WF_PROFILE_SEGMENT;
  WfAccessDecoder *dec = wf_access_decoder_new(scene, profile, &st);
  /* a segment's basis record and its first frame record, as one access unit */
  uint8_t *au = NULL;
  size_t au_cap = 0, basis = 0;
  float *out = dec ? malloc((size_t)scene->num_vertices * 3 * sizeof(float)) : NULL;
  WfPc2Writer *pc2 = NULL;
  WfMddWriter *mdd = NULL;
  WfGltfWriter *gltf = NULL;
  WfObjSeqWriter *objs = NULL;
  size_t olen = o->output ? strlen(o->output) : 0;
  int is_mdd = olen > 4 && !strcasecmp(o->output + olen - 4, ".mdd"), refused = 0;
  if (!out)
    st = st ? st : WF_ERR_NOMEM;
  else if (o->obj_pattern)
    st = wf_objseq_writer_open(o->obj_pattern, scene, 0, &objs);
  else if (is_mdd)
    st = wf_mdd_writer_open(o->output, scene->num_vertices, fps > 0 ? fps : 30.0, &mdd);
  else if (olen > 4 && !strcasecmp(o->output + olen - 4, ".pc2"))
    st = wf_pc2_writer_open(o->output, scene->num_vertices, &pc2);
  else if ((olen > 5 && !strcasecmp(o->output + olen - 5, ".gltf")) ||
           (olen > 4 && !strcasecmp(o->output + olen - 4, ".glb")))
    st = wf_gltf_writer_open(o->output, scene, fps > 0 ? fps : 30.0, &gltf);
  else {
    fprintf(stderr, "wfcodec decode: -o %s: write .pc2, .mdd, .gltf, .glb or --obj PATTERN\n",
            o->output);
    st = WF_ERR_UNSUPPORTED;
    refused = 1;
  }
  int io_error = st && out;
  uint32_t frames = 0, corrupt = 0;
  WfProgress pr;
  wf_progress_start(&pr, "wfcodec: decoding", o->progress);
  while (!st && pos < size) {
    wf_progress_update(&pr, (double)pos, (double)size);
    const uint8_t *frame;
    size_t frame_size, record;
    st = wf_container_next_frame(data + pos, size - pos, &frame, &frame_size, &record);
    if (st) {
      fprintf(stderr, "wfcodec: %s: truncated frame record at byte %zu\n", o->input, pos);
      break;
    }
    pos += record;
    WfSegmentUnit unit;
    if (profile == WF_PROFILE_SEGMENT) {
      /* a basis record goes in front of the frame record after it (one
       * that the file ends on, or followed by another, has no frame:
       * dropped, as wfcdemux does) */
      int is_basis = !wf_segment_unit_peek(frame, frame_size, &unit) &&
                     unit.type == WF_SEGMENT_UNIT_BASIS;
      size_t at = is_basis ? 0 : basis;
      if (is_basis || basis) {
        if (at + frame_size > au_cap) {
          uint8_t *p = realloc(au, at + frame_size);
          if (!p) {
            st = WF_ERR_NOMEM;
            break;
          }
          au = p;
          au_cap = at + frame_size;
        }
        memcpy(au + at, frame, frame_size);
        basis = is_basis ? frame_size : 0;
        if (is_basis)
          continue;
        frame = au;
        frame_size += at;
      }
    }
    int ds = wf_access_decoder_decode(dec, frame, frame_size, out, NULL);
    if (ds) {
      /* A bad frame is concealed, as a receiver would. */
      corrupt++;
      fprintf(stderr, "wfcodec: frame %u: %s (concealed)\n", frames, wf_strerror(ds));
      wf_access_decoder_lost(dec, WF_CONCEAL_REPEAT, out);
    }
    st = objs   ? wf_objseq_writer_write(objs, out)
         : mdd  ? wf_mdd_writer_write(mdd, out)
         : gltf ? wf_gltf_writer_write(gltf, out)
                : wf_pc2_writer_write(pc2, out);
    io_error = st != 0;
    frames++;
  }
  wf_objseq_writer_close(objs);
  if (pc2 || mdd || gltf) {
    int cs = pc2   ? wf_pc2_writer_close(pc2)
             : mdd ? wf_mdd_writer_close(mdd)
                   : wf_gltf_writer_close(gltf);
    if (!st) {
      st = cs;
      io_error = cs != 0;
    }
  }
  if (!st)
    wf_progress_done(&pr);
  if (st && !refused)
    fprintf(stderr, "wfcodec: %s\n", io_error ? wf_meshio_last_error() : wf_strerror(st));
  else if (!st)
    fprintf(stderr, "wfcodec: decoded %u frames (%u concealed) -> %s\n", frames, corrupt,
            o->obj_pattern ? o->obj_pattern : o->output);
  free(out);
  free(au);
  wf_access_decoder_free(dec);
  wf_scene_free(scene);
  free(data);
  return st ? 1 : 0;
}

static int cmd_bench(const Options *o)
{
  Sequence s;
  if (sequence_load(o, &s))
    return 1;
  if (sequence_repeat(&s, o->repeat)) {
    wf_sequence_clear(&s);
    return 1;
  }
  int st;
  if (o->segment) {
    st = bench_segment(&s, o);
  } else if (o->table1) {
    st = run_table1(&s, o);
  } else {
    BenchResult r;
    WfRateParams rp;
    st = bench_one(&s, &o->params, rate_params(o, s.fps, &rp) ? &rp : NULL, o->runs, &r);
    if (!st) {
      print_bench(&s, &r, o->json);
      warn_clipped(r.clipped, (uint64_t)s.num_frames * s.scene->num_vertices * 3);
    } else
      fprintf(stderr, "wfcodec: %s\n", wf_strerror(st));
  }
  wf_sequence_clear(&s);
  return st ? 1 : 0;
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
  if (!strcmp(o.command, "encode"))
    return cmd_encode(&o);
  if (!strcmp(o.command, "decode"))
    return cmd_decode(&o);
  if (!strcmp(o.command, "bench"))
    return cmd_bench(&o);
  fprintf(stderr, "wfcodec: unknown command '%s'\n", o.command);
  usage(stderr);
  return 2;
}
