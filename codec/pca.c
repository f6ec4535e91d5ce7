/*
 * The segment mode's eigenproblem (pca.h): cyclic Jacobi on a small dense
 * symmetric matrix (the Gram matrix of a segment's frames, n <= 256).
 */
#include "pca.h"

#include <math.h>

#define JACOBI_SWEEPS 60

void wf_pca_jacobi(double *a, uint32_t n, double *w, double *v)
{
  for (uint32_t i = 0; i < n; i++)
    for (uint32_t j = 0; j < n; j++)
      v[i * n + j] = i == j ? 1.0 : 0.0;
  double total = 0.0;
  for (uint32_t i = 0; i < n * n; i++)
    total += a[i] * a[i];
  for (int sweep = 0; sweep < JACOBI_SWEEPS; sweep++) {
    double off = 0.0;
    for (uint32_t p = 0; p < n; p++)
      for (uint32_t q = p + 1; q < n; q++)
        off += a[p * n + q] * a[p * n + q];
    /* Converged to the precision the PCA needs (relative 1e-24 of the
     * squared norm: far below what the quantisers see). */
    if (off <= 1e-24 * total || off == 0.0)
      break;
    for (uint32_t p = 0; p < n; p++)
      for (uint32_t q = p + 1; q < n; q++) {
        double apq = a[p * n + q];
        if (apq == 0.0)
          continue;
        double app = a[p * n + p], aqq = a[q * n + q];
        double theta = (aqq - app) / (2.0 * apq);
        double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        for (uint32_t k = 0; k < n; k++) {
          double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (uint32_t k = 0; k < n; k++) {
          double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        for (uint32_t k = 0; k < n; k++) {
          double vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
  }
  for (uint32_t i = 0; i < n; i++)
    w[i] = a[i * n + i];
  /* selection sort, descending; ties keep their order */
  for (uint32_t i = 0; i < n; i++) {
    uint32_t best = i;
    for (uint32_t j = i + 1; j < n; j++)
      if (w[j] > w[best])
        best = j;
    if (best != i) {
      double t = w[i];
      w[i] = w[best];
      w[best] = t;
      for (uint32_t k = 0; k < n; k++) {
        t = v[k * n + i];
        v[k * n + i] = v[k * n + best];
        v[k * n + best] = t;
      }
    }
  }
}
