/* The fixed small scene the frame fuzzer decodes against (shared by the
 * fuzz target and the corpus generator). */
#ifndef WF_FUZZ_SCENE_H
#define WF_FUZZ_SCENE_H

#include "wireframe.h"

/* Two nodes: a 4x3 grid (12 vertices, 6 triangles) and a 5-vertex fan. */
static inline WfScene *fuzz_scene_new(void)
{
  WfScene *s = wf_scene_new();
  if (!s)
    return NULL;
  float grid[3 * 12], fan[3 * 5];
  uint32_t tri[3 * 6];
  for (uint32_t v = 0; v < 12; v++) {
    grid[3 * v] = (float)(v % 4);
    grid[3 * v + 1] = (float)(v / 4);
    grid[3 * v + 2] = 0.25f * (float)(v % 3);
  }
  for (uint32_t t = 0; t < 6; t++) { /* one triangle per grid cell */
    uint32_t c = (t / 3) * 4 + t % 3;
    tri[3 * t] = c;
    tri[3 * t + 1] = c + 1;
    tri[3 * t + 2] = c + 4;
  }
  for (uint32_t v = 0; v < 5; v++) {
    fan[3 * v] = 5.0f + (float)v;
    fan[3 * v + 1] = -1.0f - 0.5f * (float)v;
    fan[3 * v + 2] = 2.0f;
  }
  uint32_t fan_start[3] = {0, 3, 7};
  uint32_t fan_index[7] = {0, 1, 2, 1, 2, 3, 4};
  if (wf_scene_add_node(s, "grid", 12, grid, 6, NULL, tri) ||
      wf_scene_add_node(s, "fan", 5, fan, 2, fan_start, fan_index)) {
    wf_scene_free(s);
    return NULL;
  }
  return s;
}

#endif
