/*
 * Internal: the symmetric eigenproblem of the segment mode's PCA
 * (segment.c). Not part of the public API.
 */
#ifndef WF_PCA_H
#define WF_PCA_H

#include <stdint.h>

/* Eigenvalues and eigenvectors of the symmetric n x n matrix a (row-major,
 * destroyed) by cyclic Jacobi rotations: w gets the n eigenvalues in
 * descending order, v (n x n, row-major) the matching unit eigenvectors as
 * its columns. Deterministic for the same input (a fixed sweep order and
 * stopping rule). n >= 1. */
void wf_pca_jacobi(double *a, uint32_t n, double *w, double *v);

#endif /* WF_PCA_H */
