/* Whole sequences in memory (wf_sequence_load): the reference mesh and
 * every frame, from files or from a built-in pattern, the way the tools
 * take their input. Uses only the public meshio and codec functions. */
#include "meshio_private.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Frames of a pattern when the spec does not say: the extended talking
 * head, or 10 s at 30 Hz for the others. */
#define PATTERN_FRAMES 300u

static const char *const pattern_names[] = {"talking-head", "cloth", "sphere"};

void wf_sequence_clear(WfSequence *seq)
{
  if (!seq)
    return;
  free(seq->frames);
  wf_synth_free(seq->synth);
  wf_scene_free(seq->owned_scene);
  memset(seq, 0, sizeof(*seq));
}

/* The last two components of a path ("horse-gallop/anim.pc2"): data sets
 * keep their name in the folder. */
static const char *short_name(const char *path)
{
  const char *end = path + strlen(path);
  int slashes = 0;
  for (const char *p = end; p > path; p--)
    if (p[-1] == '/' && ++slashes == 2)
      return p;
  return path;
}

/* One mesh file, or (node_files) a comma-separated list of node files. */
static int read_meshes(const char *list, int node_files, WfScene **out)
{
  if (!node_files || !strchr(list, ','))
    return wf_mesh_read(list, out);
  char *copy = strdup(list);
  size_t n = 1;
  for (const char *c = list; *c; c++)
    n += *c == ',';
  const char **paths = calloc(n, sizeof(*paths));
  int st = WF_ERR_NOMEM;
  if (copy && paths) {
    size_t i = 0;
    char *save = NULL;
    for (char *tok = strtok_r(copy, ",", &save); tok; tok = strtok_r(NULL, ",", &save))
      paths[i++] = tok;
    st = wf_mesh_read_nodes(paths, i, out);
  } else {
    wfio_fail(st, "out of memory");
  }
  free(paths);
  free(copy);
  return st;
}

static int alloc_frames(WfSequence *s, uint32_t n)
{
  const size_t stride = 3u * (size_t)s->scene->num_vertices;
  if (stride && (size_t)n > SIZE_MAX / sizeof(float) / stride)
    return wfio_fail(WF_ERR_NOMEM, "%u frames of %u vertices do not fit in memory", n,
                     s->scene->num_vertices);
  s->frames = malloc((size_t)n * stride * sizeof(float) + 1u);
  if (!s->frames)
    return wfio_fail(WF_ERR_NOMEM, "out of memory for %u frames of %u vertices", n,
                     s->scene->num_vertices);
  s->num_frames = n;
  return WF_OK;
}

static int load_files(const WfSequenceSpec *spec, WfSequence *s, WfSequenceProgress progress,
                      void *user)
{
  const int points = (spec->flags & WF_SEQUENCE_POINTS) && !spec->mesh;
  char *mesh = NULL;
  int st = WF_OK;
  if (!spec->mesh && !points)
    st = wf_anim_mesh_path(spec->animation, &mesh);
  if (!st && !points)
    st = read_meshes(spec->mesh ? spec->mesh : mesh,
                     (spec->flags & WF_SEQUENCE_NODE_FILES) != 0, &s->owned_scene);
  free(mesh);
  if (st)
    return st;
  WfAnim *anim = NULL;
  if ((st = wf_anim_open(spec->animation, s->owned_scene, &anim)))
    return st;
  if (points) {
    /* The point cache is its own model: frame 0 the reference, no faces. */
    const uint32_t nv = wf_anim_num_vertices(anim);
    float *first = malloc(3u * (size_t)nv * sizeof(float) + 1u);
    s->owned_scene = wf_scene_new();
    if (!first || !s->owned_scene)
      st = wfio_fail(WF_ERR_NOMEM, "out of memory");
    else if (wf_anim_num_frames(anim) == 0)
      st = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s has no frames", spec->animation);
    else if (!(st = wf_anim_read(anim, 0, first)) &&
             (st = wf_scene_add_node(s->owned_scene, "mesh", nv, first, 0, NULL, NULL)))
      st = wfio_fail(st, "%s: the point cache is not a usable model: %s", spec->animation,
                     wf_meshio_strerror(st));
    free(first);
  }
  s->scene = s->owned_scene;
  if (st) {
    wf_anim_close(anim);
    return st;
  }
  uint32_t n = wf_anim_num_frames(anim);
  if (spec->frames && spec->frames < n)
    n = spec->frames;
  s->fps = spec->fps > 0 ? spec->fps : (wf_anim_fps(anim) > 0 ? wf_anim_fps(anim) : 30.0);
  st = alloc_frames(s, n);
  const size_t stride = 3u * (size_t)s->scene->num_vertices;
  for (uint32_t k = 0; k < n && !st; k++) {
    st = wf_anim_read(anim, k, s->frames + (size_t)k * stride);
    if (progress)
      progress(user, k + 1.0, n);
  }
  wf_anim_close(anim);
  if (!st)
    snprintf(s->name, sizeof(s->name), "%s", short_name(spec->animation));
  return st;
}

static int load_pattern(const WfSequenceSpec *spec, WfSequence *s)
{
  if ((unsigned)spec->pattern >= sizeof(pattern_names) / sizeof(pattern_names[0]))
    return wfio_fail(WF_ERR_BAD_ARG, "unknown pattern %d", (int)spec->pattern);
  int st = WF_OK;
  s->fps = spec->fps > 0 ? spec->fps : 30.0;
  s->synth = wf_synth_new(spec->pattern, spec->size, spec->seed, s->fps, &st);
  if (!s->synth)
    return wfio_fail(st, "cannot create the synthetic source: %s", wf_strerror(st));
  s->scene = wf_synth_scene(s->synth);
  uint32_t n = spec->frames                               ? spec->frames
               : spec->pattern == WF_PATTERN_TALKING_HEAD ? WF_TALKING_HEAD_EXTENDED
                                                          : PATTERN_FRAMES;
  if ((st = alloc_frames(s, n)))
    return st;
  const size_t stride = 3u * (size_t)s->scene->num_vertices;
  for (uint32_t k = 0; k < n; k++)
    wf_synth_frame(s->synth, k, s->frames + (size_t)k * stride);
  snprintf(s->name, sizeof(s->name), "%s", pattern_names[spec->pattern]);
  return WF_OK;
}

int wf_sequence_load(const WfSequenceSpec *spec, WfSequence *out, WfSequenceProgress progress,
                     void *user)
{
  if (!out)
    return wfio_fail(WF_ERR_BAD_ARG, "no sequence given");
  memset(out, 0, sizeof(*out));
  if (!spec)
    return wfio_fail(WF_ERR_BAD_ARG, "no sequence spec given");
  if (spec->mesh && !spec->animation)
    return wfio_fail(WF_ERR_BAD_ARG, "a mesh needs an animation");
  wfio_clear_error();
  int st = spec->animation ? load_files(spec, out, progress, user) : load_pattern(spec, out);
  if (st)
    wf_sequence_clear(out);
  return st;
}
