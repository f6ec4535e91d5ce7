/* The examples' own animation: a 20x20 grid waving, one node. Plain
 * arrays, nothing of the wire format: this is what an application has. */
#ifndef EXAMPLES_GRID_H
#define EXAMPLES_GRID_H

#include <math.h>
#include <stdint.h>

#define GRID_SIDE 20
#define GRID_VERTICES (GRID_SIDE * GRID_SIDE)
#define GRID_FLOATS (3 * GRID_VERTICES)
#define GRID_FACE_INDICES (6 * (GRID_SIDE - 1) * (GRID_SIDE - 1))
#define GRID_FPS 25
/* What the sender's wfenc is told and the receiver's error bound follows
 * from: displacements within +-GRID_RANGE, GRID_LEVELS quantiser levels. */
#define GRID_RANGE 0.25f
#define GRID_LEVELS 1024
#define GRID_ENCODER \
  "wfenc range=fixed range-limit=0.25 levels=1024 key-int-max=25"

/* Positions of frame k: x y z per vertex. */
static inline void
grid_frame (unsigned k, float *pos)
{
  for (unsigned i = 0; i < GRID_SIDE; i++)
    for (unsigned j = 0; j < GRID_SIDE; j++) {
      float *p = pos + 3 * (i * GRID_SIDE + j), x = j / (GRID_SIDE - 1.0f),
            y = i / (GRID_SIDE - 1.0f);
      p[0] = x;
      p[1] = y;
      p[2] = 0.2f * sinf (0.3f * k + 6.0f * x) * cosf (0.2f * k + 4.0f * y);
    }
}

/* Two triangles per grid cell. */
static inline void
grid_faces (uint32_t *faces)
{
  uint32_t *f = faces;

  for (uint32_t i = 0; i + 1 < GRID_SIDE; i++)
    for (uint32_t j = 0; j + 1 < GRID_SIDE; j++) {
      uint32_t a = i * GRID_SIDE + j, b = a + 1, c = a + GRID_SIDE, d = c + 1;
      *f++ = a;
      *f++ = b;
      *f++ = c;
      *f++ = b;
      *f++ = d;
      *f++ = c;
    }
}

#endif
