/* Distortion metrics: the paper's frame PSNR, Karni-Gotsman error, max abs
 * and RMS error. The formulas are written out in FORMAT.md "Metrics". */
#include "wireframe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct WfMetrics {
  const WfScene *scene;
  uint32_t num_nodes;
  uint32_t num_vertices;
  uint32_t max_frames;
  uint32_t frames;
  uint32_t *node_first; /* num_nodes + 1 vertex offsets */
  float *reference;     /* 3 * num_vertices */
  float *prev;          /* previous original frame, 3 * num_vertices */
  double *frame_pmse;   /* raw PMSE per frame, < 0: no PSNR */
  double *node_pmse;    /* raw PMSE per frame and node, < 0: node unchanged */
  double peak;          /* R */
  double sum_sq;        /* squared error over all samples: ||A - A'||_F^2 */
  double max_abs;
  double kg_den; /* ||A - E(A)||_F^2 */
};

WfMetrics *wf_metrics_new(const WfScene *scene, uint32_t max_frames)
{
  if (!scene)
    return NULL;
  WfMetrics *m = calloc(1, sizeof(*m));
  if (!m)
    return NULL;
  m->scene = scene;
  m->num_nodes = scene->num_nodes;
  m->num_vertices = scene->num_vertices;
  m->max_frames = max_frames;
  size_t nf = 3u * (size_t)m->num_vertices;
  size_t cells = (size_t)max_frames * m->num_nodes;
  if (m->num_nodes && cells / m->num_nodes != max_frames)
    goto fail;
  m->node_first = malloc(((size_t)m->num_nodes + 1u) * sizeof(uint32_t));
  m->reference = malloc((nf ? nf : 1u) * sizeof(float));
  m->prev = malloc((nf ? nf : 1u) * sizeof(float));
  m->frame_pmse = malloc((max_frames ? max_frames : 1u) * sizeof(double));
  m->node_pmse = malloc((cells ? cells : 1u) * sizeof(double));
  if (!m->node_first || !m->reference || !m->prev || !m->frame_pmse || !m->node_pmse)
    goto fail;
  m->node_first[0] = 0;
  for (uint32_t n = 0; n < m->num_nodes; n++)
    m->node_first[n + 1] = m->node_first[n] + scene->nodes[n].num_vertices;
  wf_scene_reference_frame(scene, m->reference);
  wf_metrics_reset(m);
  return m;
fail:
  wf_metrics_free(m);
  return NULL;
}

void wf_metrics_free(WfMetrics *m)
{
  if (!m)
    return;
  free(m->node_first);
  free(m->reference);
  free(m->prev);
  free(m->frame_pmse);
  free(m->node_pmse);
  free(m);
}

void wf_metrics_reset(WfMetrics *m)
{
  if (!m)
    return;
  memcpy(m->prev, m->reference, 3u * (size_t)m->num_vertices * sizeof(float));
  m->frames = 0;
  m->peak = 0.0;
  m->sum_sq = 0.0;
  m->max_abs = 0.0;
  m->kg_den = 0.0;
}

/* The paper's "changed" rule: a vertex changed when any coordinate of the
 * original differs from the previous original's (as floats: 0.0 == -0.0). */
static int vertex_changed(const float *o, const float *p)
{
  return o[0] != p[0] || o[1] != p[1] || o[2] != p[2];
}

/* PSNR from a raw PMSE (PMSE * R^2) and the peak R. */
static double psnr_of(double pmse_raw, double peak)
{
  if (pmse_raw <= 0.0 || peak <= 0.0)
    return WF_PSNR_MAX;
  double v = -10.0 * log10(pmse_raw / (peak * peak));
  return v > WF_PSNR_MAX ? WF_PSNR_MAX : v;
}

int wf_metrics_add(WfMetrics *m, const float *original, const float *decoded,
                   WfMetricsFrame *frame)
{
  if (!m || (m->num_vertices && (!original || !decoded)))
    return WF_ERR_BAD_ARG;
  if (m->frames >= m->max_frames)
    return WF_ERR_BUFFER_TOO_SMALL;
  const size_t ns = 3u * (size_t)m->num_vertices;
  double cx = 0.0, cy = 0.0, cz = 0.0;
  for (size_t k = 0; k < ns; k++)
    if (!isfinite(original[k]) || !isfinite(decoded[k]))
      return WF_ERR_BAD_ARG;
  for (size_t v = 0; v < m->num_vertices; v++) {
    cx += original[3 * v];
    cy += original[3 * v + 1];
    cz += original[3 * v + 2];
  }
  if (m->num_vertices) {
    cx /= m->num_vertices;
    cy /= m->num_vertices;
    cz /= m->num_vertices;
  }
  const double c[3] = {cx, cy, cz};

  double *node_row = m->node_pmse + (size_t)m->frames * m->num_nodes;
  double frame_sum = 0.0, frame_max = 0.0;
  uint32_t changed_nodes = 0;
  for (uint32_t n = 0; n < m->num_nodes; n++) {
    double node_sum = 0.0;
    uint32_t changed = 0;
    for (uint32_t v = m->node_first[n]; v < m->node_first[n + 1]; v++) {
      const float *o = original + 3u * (size_t)v;
      const float *d = decoded + 3u * (size_t)v;
      const float *p = m->prev + 3u * (size_t)v;
      const float *r = m->reference + 3u * (size_t)v;
      double vsq = 0.0;
      for (int a = 0; a < 3; a++) {
        double e = (double)o[a] - (double)d[a];
        double disp = fabs((double)o[a] - (double)r[a]);
        double dc = (double)o[a] - c[a];
        vsq += e * e;
        m->kg_den += dc * dc;
        if (fabs(e) > frame_max)
          frame_max = fabs(e);
        if (disp > m->peak)
          m->peak = disp;
      }
      m->sum_sq += vsq;
      if (vertex_changed(o, p)) {
        changed++;
        node_sum += vsq / 3.0;
      }
    }
    if (changed) {
      node_row[n] = node_sum / changed;
      frame_sum += node_row[n];
      changed_nodes++;
    } else {
      node_row[n] = -1.0;
    }
  }
  m->frame_pmse[m->frames] = changed_nodes ? frame_sum / changed_nodes : -1.0;
  if (frame_max > m->max_abs)
    m->max_abs = frame_max;
  memcpy(m->prev, original, ns * sizeof(float));

  if (frame) {
    frame->has_psnr = changed_nodes != 0;
    frame->pmse_raw = changed_nodes ? m->frame_pmse[m->frames] : 0.0;
    frame->psnr_db = changed_nodes ? psnr_of(frame->pmse_raw, m->peak) : 0.0;
    frame->max_abs_error = frame_max;
  }
  m->frames++;
  return WF_OK;
}

void wf_metrics_summary(const WfMetrics *m, WfMetricsSummary *out)
{
  if (!out)
    return;
  memset(out, 0, sizeof(*out));
  if (!m)
    return;
  out->frames = m->frames;
  out->peak = m->peak;
  double sum = 0.0;
  for (uint32_t f = 0; f < m->frames; f++) {
    if (m->frame_pmse[f] < 0.0)
      continue;
    sum += psnr_of(m->frame_pmse[f], m->peak);
    out->psnr_frames++;
  }
  out->mean_psnr_db = out->psnr_frames ? sum / out->psnr_frames : 0.0;
  if (m->sum_sq == 0.0)
    out->kg_error = 0.0;
  else if (m->kg_den > 0.0)
    out->kg_error = 100.0 * sqrt(m->sum_sq) / sqrt(m->kg_den);
  else
    out->kg_error = INFINITY;
  out->max_abs_error = m->max_abs;
  double samples = 3.0 * (double)m->num_vertices * (double)m->frames;
  out->rms_error = samples > 0.0 ? sqrt(m->sum_sq / samples) : 0.0;
}

int wf_metrics_changed_nodes(const WfScene *scene, const float *frames, uint32_t num_frames,
                             uint8_t *moves)
{
  if (!scene || (!moves && scene->num_nodes) || (!frames && num_frames && scene->num_vertices))
    return WF_ERR_BAD_ARG;
  const size_t stride = 3u * (size_t)scene->num_vertices;
  int count = 0;
  size_t first = 0; /* the node's first float in a frame */
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *nd = &scene->nodes[n];
    moves[n] = 0;
    for (uint32_t k = 0; k < num_frames && !moves[n]; k++) {
      const float *cur = frames + (size_t)k * stride + first;
      const float *prev = k ? cur - stride : nd->positions;
      for (uint32_t v = 0; v < nd->num_vertices && !moves[n]; v++)
        moves[n] = (uint8_t)vertex_changed(cur + 3u * (size_t)v, prev + 3u * (size_t)v);
    }
    count += moves[n];
    first += 3u * (size_t)nd->num_vertices;
  }
  return count;
}

double wf_metrics_node_psnr(const WfMetrics *m, uint32_t node)
{
  if (!m || node >= m->num_nodes)
    return NAN;
  double sum = 0.0;
  uint32_t count = 0;
  for (uint32_t f = 0; f < m->frames; f++) {
    double p = m->node_pmse[(size_t)f * m->num_nodes + node];
    if (p < 0.0)
      continue;
    sum += psnr_of(p, m->peak);
    count++;
  }
  /* NAN, not a negative value: a mean below 0 dB is a genuine result (errors
   * larger than R, as long extrapolated loss bursts give). */
  return count ? sum / count : NAN;
}
