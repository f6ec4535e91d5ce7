/*
 * bench_frames: speed and compression of the frame codec on a PC2 sequence.
 *
 *   bench_frames [anim.pc2] [runs]
 *
 * Default input: $WF_DATA_DIR/horse-gallop/anim.pc2. The first frame is the
 * reference model (one node). Prints, for the paper profile at 32..256
 * levels and I-frames every frame 1 only / 20 / 8 frames, the bits per
 * sample per axis (as the paper's Table 1) and, for 256 levels, the median
 * encode and decode speed in samples per second (samples = vertices * 3 *
 * frames). Checks that the decoder reproduces the encoder bit-exactly.
 * Then slices (256 levels, key_int 0) at max 1400, 500 and 200 bytes:
 * slices per frame, largest slice, size over unsliced, and the mean PSNR of
 * a P-frame that lost its middle slice against the same frame lost whole
 * (REPEAT concealment, all frames before it received; WfMetrics with R as
 * seen up to that frame). Ends with one JSON line.
 */
#include "toolutil.h"
#include "wfmeshio.h"
#include "wireframe.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct Result {
  double bits_per_sample[3]; /* all bits of an axis / (vertices * frames) */
  double bits_per_coded[3];  /* ... / coded samples */
  size_t bytes;
  double enc_s, dec_s; /* seconds for the whole sequence */
  int exact;
} Result;

static int run(const WfScene *scene, const float *frames, uint32_t nframes, uint32_t levels,
               uint32_t key_int, Result *res)
{
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels;
  p.key_int = key_int;
  int st;
  WfEncoder *enc = wf_encoder_new(scene, &p, &st);
  WfDecoder *dec = wf_decoder_new(scene, &st);
  if (!enc || !dec)
    return WF_ERR_NOMEM;
  size_t nf = 3u * (size_t)scene->num_vertices;
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound * nframes);
  size_t *sizes = malloc(sizeof(size_t) * nframes);
  float *recon = malloc(sizeof(float) * nf * nframes);
  float *out = malloc(sizeof(float) * nf);
  if (!buf || !sizes || !recon || !out)
    return WF_ERR_NOMEM;
  st = wf_encoder_set_sequence_ranges(enc, frames, nframes);
  double all[3] = {0, 0, 0}, coded[3] = {0, 0, 0};
  res->bytes = 0;
  double t0 = wf_tool_cpu_seconds();
  for (uint32_t f = 0; f < nframes && !st; f++) {
    WfFrameInfo info;
    st = wf_encoder_encode(enc, frames + nf * f, buf + bound * f, bound, &sizes[f], &info);
    memcpy(recon + nf * f, wf_encoder_reconstruction(enc), nf * sizeof(float));
    for (unsigned i = 0; i < 3; i++) {
      all[i] += info.mask_bits[i] + info.value_bits[i];
      coded[i] += info.samples[i];
    }
    res->bytes += sizes[f];
  }
  double t1 = wf_tool_cpu_seconds();
  res->exact = 1;
  for (uint32_t f = 0; f < nframes && !st; f++) {
    st = wf_decoder_decode(dec, buf + bound * f, sizes[f], out, NULL);
    if (memcmp(out, recon + nf * f, nf * sizeof(float)) != 0)
      res->exact = 0;
  }
  double t2 = wf_tool_cpu_seconds();
  res->enc_s = t1 - t0;
  res->dec_s = t2 - t1;
  for (unsigned i = 0; i < 3; i++) {
    res->bits_per_sample[i] = all[i] / ((double)scene->num_vertices * nframes);
    res->bits_per_coded[i] = coded[i] > 0 ? all[i] / coded[i] : 0.0;
  }
  free(buf);
  free(sizes);
  free(recon);
  free(out);
  wf_encoder_free(enc);
  wf_decoder_free(dec);
  return st;
}

typedef struct SliceResult {
  double slices_per_frame;
  uint32_t max_slices;
  size_t largest, bytes;
  double psnr_slice_lost, psnr_frame_lost; /* mean over the P-frames */
} SliceResult;

static int run_slices(const WfScene *scene, const float *frames, uint32_t nframes,
                      uint32_t max_slice, SliceResult *res)
{
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  int st;
  WfEncoder *enc = wf_encoder_new(scene, &p, &st);
  WfDecoder *a = wf_decoder_new(scene, &st), *b = wf_decoder_new(scene, &st);
  WfMetrics *ma = wf_metrics_new(scene, nframes), *mb = wf_metrics_new(scene, nframes);
  if (!enc || !a || !b || !ma || !mb)
    return WF_ERR_NOMEM;
  const size_t nf = 3u * (size_t)scene->num_vertices;
  st = wf_encoder_set_sequence_ranges(enc, frames, nframes);
  if (!st)
    st = wf_encoder_set_max_slice_bytes(enc, max_slice);
  const size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound * nframes), *part = malloc(bound);
  size_t *sizes = malloc(sizeof(size_t) * nframes);
  float *out = malloc(sizeof(float) * nf);
  WfSlice *sl = malloc(sizeof(WfSlice) * WF_MAX_SLICES);
  if (!buf || !part || !sizes || !out || !sl)
    return WF_ERR_NOMEM;
  memset(res, 0, sizeof(*res));
  uint64_t total_slices = 0;
  for (uint32_t f = 0; f < nframes && !st; f++) {
    WfFrameInfo info;
    st = wf_encoder_encode(enc, frames + nf * f, buf + bound * f, bound, &sizes[f], &info);
    size_t ns = 0;
    if (!st)
      st = wf_frame_slices(buf + bound * f, sizes[f], sl, WF_MAX_SLICES, &ns);
    for (size_t k = 0; k < ns && !st; k++)
      if (sl[k].size > res->largest)
        res->largest = sl[k].size;
    total_slices += ns;
    if (ns > res->max_slices)
      res->max_slices = (uint32_t)ns;
    res->bytes += sizes[f];
  }
  res->slices_per_frame = (double)total_slices / nframes;
  uint32_t tested = 0;
  for (uint32_t f = 1; f < nframes && !st; f++) {
    wf_decoder_reset(a);
    wf_decoder_reset(b);
    wf_metrics_reset(ma);
    wf_metrics_reset(mb);
    for (uint32_t g = 0; g < f && !st; g++) {
      st = wf_decoder_decode(a, buf + bound * g, sizes[g], out, NULL);
      if (!st)
        st = wf_decoder_decode(b, buf + bound * g, sizes[g], out, NULL);
      wf_metrics_add(ma, frames + nf * g, out, NULL);
      wf_metrics_add(mb, frames + nf * g, out, NULL);
    }
    size_t ns = 0;
    const uint8_t *fr = buf + bound * f;
    if (!st)
      st = wf_frame_slices(fr, sizes[f], sl, WF_MAX_SLICES, &ns);
    if (st || ns < 2 || sl[0].type != WF_FRAME_P)
      continue;
    size_t m = 0;
    for (size_t k = 0; k < ns; k++)
      if (k != ns / 2) {
        memcpy(part + m, fr + sl[k].offset, sl[k].size);
        m += sl[k].size;
      }
    WfMetricsFrame fa, fb;
    st = wf_decoder_decode(a, part, m, out, NULL);
    if (!st)
      wf_metrics_add(ma, frames + nf * f, out, &fa);
    if (!st)
      st = wf_decoder_lost(b, WF_CONCEAL_REPEAT, out);
    if (!st)
      wf_metrics_add(mb, frames + nf * f, out, &fb);
    if (!st && fa.has_psnr && fb.has_psnr) {
      res->psnr_slice_lost += fa.psnr_db;
      res->psnr_frame_lost += fb.psnr_db;
      tested++;
    }
  }
  if (tested) {
    res->psnr_slice_lost /= tested;
    res->psnr_frame_lost /= tested;
  }
  free(buf);
  free(part);
  free(sizes);
  free(out);
  free(sl);
  wf_metrics_free(ma);
  wf_metrics_free(mb);
  wf_encoder_free(enc);
  wf_decoder_free(a);
  wf_decoder_free(b);
  return st;
}

int main(int argc, char **argv)
{
  char path[4096];
  if (argc > 1) {
    snprintf(path, sizeof(path), "%s", argv[1]);
  } else {
    const char *d = getenv("WF_DATA_DIR");
    if (!d) {
      fprintf(stderr, "usage: bench_frames anim.pc2 [runs] (or set WF_DATA_DIR)\n");
      return 2;
    }
    snprintf(path, sizeof(path), "%s/horse-gallop/anim.pc2", d);
  }
  int runs = argc > 2 ? atoi(argv[2]) : 7;
  if (runs < 1 || runs > 1000)
    runs = 7;
  /* The point cache is its own model: one node, frame 0 the reference. */
  WfSequenceSpec spec = {.animation = path, .flags = WF_SEQUENCE_POINTS};
  WfSequence seq;
  if (wf_sequence_load(&spec, &seq, NULL, NULL)) {
    fprintf(stderr, "bench_frames: %s\n", wf_meshio_last_error());
    return 1;
  }
  const WfScene *scene = seq.scene;
  const float *frames = seq.frames;
  const uint32_t points = scene->num_vertices, nframes = seq.num_frames;
  int st;
  double samples = (double)points * 3.0 * nframes;
  printf("%s: %u vertices, %u frames, %.0f samples\n", path, points, nframes, samples);
  printf("bits per sample (all samples / coded samples), paper profile\n");
  printf("levels key_int |   x            y            z          | bytes\n");
  const uint32_t levels[4] = {256, 128, 64, 32};
  const uint32_t keys[3] = {0, 20, 8};
  Result r256 = {0};
  for (unsigned l = 0; l < 4; l++)
    for (unsigned k = 0; k < 3; k++) {
      Result r;
      st = run(scene, frames, nframes, levels[l], keys[k], &r);
      if (st || !r.exact) {
        fprintf(stderr, "bench_frames: %s\n",
                st ? wf_strerror(st) : "decoder differs from encoder");
        return 1;
      }
      printf("%6u %7u | %5.2f/%5.2f  %5.2f/%5.2f  %5.2f/%5.2f | %zu\n", levels[l], keys[k],
             r.bits_per_sample[0], r.bits_per_coded[0], r.bits_per_sample[1],
             r.bits_per_coded[1], r.bits_per_sample[2], r.bits_per_coded[2], r.bytes);
      if (l == 0 && k == 0)
        r256 = r;
    }
  double *enc_t = malloc(sizeof(double) * runs), *dec_t = malloc(sizeof(double) * runs);
  for (int i = 0; i < runs; i++) {
    Result r;
    st = run(scene, frames, nframes, 256, 0, &r);
    if (st || !r.exact)
      return 1;
    enc_t[i] = r.enc_s;
    dec_t[i] = r.dec_s;
  }
  double enc_rate = samples / wf_tool_median(enc_t, (size_t)runs) / 1e6;
  double dec_rate = samples / wf_tool_median(dec_t, (size_t)runs) / 1e6;
  printf("256 levels, key_int 0, median of %d runs: encode %.1f M samples/s, decode %.1f M "
         "samples/s\n",
         runs, enc_rate, dec_rate);
  printf("slices, 256 levels, key_int 0 (lost: mean PSNR of a P-frame that lost its middle\n"
         "slice / the whole frame, REPEAT concealment)\n");
  printf("max bytes | slices/frame (max) | largest | bytes (over unsliced) | lost slice | "
         "lost frame\n");
  const uint32_t maxes[3] = {1400, 500, 200};
  SliceResult sr[3];
  for (unsigned i = 0; i < 3; i++) {
    st = run_slices(scene, frames, nframes, maxes[i], &sr[i]);
    if (st) {
      fprintf(stderr, "bench_frames: slices: %s\n", wf_strerror(st));
      return 1;
    }
    printf("%9u | %8.1f (%5u)   | %7zu | %8zu (%+6.2f%%)    | %7.2f dB | %7.2f dB\n", maxes[i],
           sr[i].slices_per_frame, sr[i].max_slices, sr[i].largest, sr[i].bytes,
           100.0 * ((double)sr[i].bytes / (double)r256.bytes - 1.0), sr[i].psnr_slice_lost,
           sr[i].psnr_frame_lost);
  }
  printf("{\"input\":");
  wf_tool_json_string(stdout, path);
  printf(",\"vertices\":%u,\"frames\":%u,\"levels\":256,"
         "\"bits_per_sample\":[%.3f,%.3f,%.3f],\"bits_per_coded_sample\":[%.3f,%.3f,%.3f],"
         "\"bytes\":%zu,\"encode_msamples_per_s\":%.2f,\"decode_msamples_per_s\":%.2f,"
         "\"slices_1400\":{\"per_frame\":%.2f,\"largest\":%zu,\"bytes\":%zu,"
         "\"psnr_slice_lost\":%.2f,\"psnr_frame_lost\":%.2f}}\n",
         points, nframes, r256.bits_per_sample[0], r256.bits_per_sample[1],
         r256.bits_per_sample[2], r256.bits_per_coded[0], r256.bits_per_coded[1],
         r256.bits_per_coded[2], r256.bytes, enc_rate, dec_rate, sr[0].slices_per_frame,
         sr[0].largest, sr[0].bytes, sr[0].psnr_slice_lost, sr[0].psnr_frame_lost);
  free(enc_t);
  free(dec_t);
  wf_sequence_clear(&seq);
  return 0;
}
