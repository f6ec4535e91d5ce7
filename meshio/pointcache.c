/* Animations: PC2 and MDD point caches, per-frame mesh files; the PC2 writer. */
#include "meshio_private.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#define PC2_HEADER 32
#define PC2_SIGNATURE "POINTCACHE2" /* 12 bytes with its NUL */

typedef enum AnimKind {
  ANIM_PC2,
  ANIM_MDD,
  ANIM_PATTERN,
  ANIM_SCENE
} AnimKind;

struct WfAnim {
  AnimKind kind;
  uint32_t num_frames;
  uint32_t num_vertices;
  double fps;
  /* point caches */
  FILE *fp;
  off_t data_offset;
  int big_endian;
  char *name; /* for messages */
  /* patterns */
  WfioPattern pat;
  uint32_t first;
  int obj;
  char *path;
  char *line;
  size_t line_cap;
  /* scene files (glTF, FBX, Collada) */
  WfioSceneAnim *baker;
};

static int host_big_endian(void)
{
  const uint16_t one = 1;
  uint8_t b;
  memcpy(&b, &one, 1);
  return b == 0;
}

static uint32_t load_u32(const uint8_t *p, int big)
{
  return big ? (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]
             : (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static float load_f32(const uint8_t *p, int big)
{
  uint32_t u = load_u32(p, big);
  float f;
  memcpy(&f, &u, 4);
  return f;
}

static void swap_words(void *data, size_t n)
{
  uint8_t *b = data;
  for (size_t i = 0; i < n; i++, b += 4) {
    uint8_t t = b[0];
    b[0] = b[3];
    b[3] = t;
    t = b[1];
    b[1] = b[2];
    b[2] = t;
  }
}

void wf_anim_close(WfAnim *a)
{
  if (!a)
    return;
  if (a->fp)
    fclose(a->fp);
  free(a->name);
  wfio_pattern_clear(&a->pat);
  free(a->path);
  free(a->line);
  wfio_scene_anim_close(a->baker);
  free(a);
}

static int file_size(FILE *fp, const char *path, uint64_t *size)
{
  if (fseeko(fp, 0, SEEK_END) != 0)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot seek: %s", path, strerror(errno));
  off_t end = ftello(fp);
  if (end < 0 || fseeko(fp, 0, SEEK_SET) != 0)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot seek: %s", path, strerror(errno));
  *size = (uint64_t)end;
  return WF_OK;
}

static int check_vertices(const char *path, uint32_t points, const WfScene *scene)
{
  if (points == 0 || points > WF_MAX_VERTICES)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: bad point count %u", path, points);
  if (scene && points != scene->num_vertices)
    return wfio_fail(WF_ERR_MISMATCH, "%s: %u points, the mesh has %u vertices", path, points,
                     scene->num_vertices);
  return WF_OK;
}

static int check_size(const char *path, uint64_t expect, uint64_t size)
{
  if (size < expect)
    return wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: truncated: the header needs %llu bytes, the file has %llu", path,
                     (unsigned long long)expect, (unsigned long long)size);
  if (size > expect)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %llu bytes after the last frame", path,
                     (unsigned long long)(size - expect));
  return WF_OK;
}

static int open_pc2(WfAnim *a, const char *path, const WfScene *scene)
{
  uint8_t h[PC2_HEADER];
  uint64_t size;
  int rc = file_size(a->fp, path, &size);
  if (rc)
    return rc;
  if (size < PC2_HEADER || fread(h, 1, PC2_HEADER, a->fp) != PC2_HEADER)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: too short for a PC2 header", path);
  if (memcmp(h, PC2_SIGNATURE, 12) != 0)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: not a PC2 file (no POINTCACHE2 signature)",
                     path);
  uint32_t version = load_u32(h + 12, 0);
  if (version != 1)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: PC2 version %u, only 1 is known", path,
                     version);
  uint32_t points = load_u32(h + 16, 0);
  uint32_t samples = load_u32(h + 28, 0);
  float rate = load_f32(h + 24, 0);
  if ((rc = check_vertices(path, points, scene)))
    return rc;
  if (samples > INT32_MAX)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: bad sample count %u", path, samples);
  if (!isfinite(rate) || rate <= 0.0f)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: bad sample rate", path);
  if ((rc = check_size(path, PC2_HEADER + (uint64_t)samples * points * 12u, size)))
    return rc;
  a->num_vertices = points;
  a->num_frames = samples;
  a->data_offset = PC2_HEADER;
  a->big_endian = 0;
  a->fps = 0.0; /* PC2 carries no frame rate */
  return WF_OK;
}

static int open_mdd(WfAnim *a, const char *path, const WfScene *scene)
{
  uint8_t h[8];
  uint64_t size;
  int rc = file_size(a->fp, path, &size);
  if (rc)
    return rc;
  if (size < 8 || fread(h, 1, 8, a->fp) != 8)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: too short for an MDD header", path);
  uint32_t frames = load_u32(h, 1), points = load_u32(h + 4, 1);
  if (frames == 0 || frames > INT32_MAX)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: bad MDD frame count %u", path, frames);
  if ((rc = check_vertices(path, points, scene)))
    return rc;
  if ((rc = check_size(path, 8u + 4u * (uint64_t)frames + (uint64_t)frames * points * 12u,
                       size)))
    return rc;
  /* Frame rate from the first and last time stamps (seconds). */
  a->fps = 0.0;
  if (frames >= 2) {
    uint8_t t[4];
    float t0, t1;
    if (fread(t, 1, 4, a->fp) != 4)
      return wfio_fail(WF_MESHIO_ERR_IO, "%s: read error", path);
    t0 = load_f32(t, 1);
    if (fseeko(a->fp, 8 + 4 * (off_t)(frames - 1), SEEK_SET) != 0 ||
        fread(t, 1, 4, a->fp) != 4)
      return wfio_fail(WF_MESHIO_ERR_IO, "%s: read error", path);
    t1 = load_f32(t, 1);
    double dt = ((double)t1 - (double)t0) / (frames - 1);
    if (isfinite(dt) && dt > 0.0) {
      double fps = 1.0 / dt;
      /* float time stamps of 30 Hz give 29.99998: snap to a whole rate */
      if (fabs(fps - round(fps)) < 1e-3)
        fps = round(fps);
      a->fps = fps;
    }
  }
  a->num_vertices = points;
  a->num_frames = frames;
  a->data_offset = 8 + 4 * (off_t)frames;
  a->big_endian = 1;
  return WF_OK;
}

static int open_pattern(WfAnim *a, const char *pattern, const WfScene *scene)
{
  int rc = wfio_pattern_parse(pattern, &a->pat);
  if (rc)
    return rc;
  a->path = malloc(a->pat.path_cap);
  if (!a->path)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  uint32_t n = 0;
  if ((rc = wfio_pattern_range(&a->pat, pattern, &a->first, &n)))
    return rc;
  wfio_pattern_format(&a->pat, a->first, a->path);
  a->obj = wfio_has_ext(a->pat.suffix, ".obj");
  if (!a->obj &&
      !(wfio_has_ext(a->pat.suffix, ".off") || wfio_has_ext(a->pat.suffix, ".ply") ||
        wfio_has_ext(a->pat.suffix, ".stl") || wfio_has_ext(a->pat.suffix, ".om")))
    return wfio_fail(WF_ERR_UNSUPPORTED, "%s: unknown frame file format", pattern);
  uint32_t count = 0;
  rc = a->obj ? wfio_obj_positions(a->path, NULL, 0, &count, &a->line, &a->line_cap)
              : wfio_openmesh_positions(a->path, NULL, 0, &count);
  if (rc)
    return rc;
  if ((rc = check_vertices(a->path, count, scene)))
    return rc;
  a->num_vertices = count;
  a->num_frames = n;
  a->fps = 0.0;
  return WF_OK;
}

int wf_anim_open(const char *path, const WfScene *scene, WfAnim **out)
{
  if (!out || !path)
    return wfio_fail(WF_ERR_BAD_ARG, "no animation path given");
  *out = NULL;
  wfio_clear_error();
  WfAnim *a = calloc(1, sizeof(*a));
  if (!a)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  int rc;
  if (wfio_scene_file(path)) {
    a->kind = ANIM_SCENE;
    rc = wfio_scene_anim_open(path, scene, &a->baker, &a->num_frames, &a->num_vertices,
                              &a->fps);
  } else if (strchr(path, '%')) {
    a->kind = ANIM_PATTERN;
    rc = open_pattern(a, path, scene);
  } else if (wfio_has_ext(path, ".pc2") || wfio_has_ext(path, ".mdd")) {
    a->kind = wfio_has_ext(path, ".pc2") ? ANIM_PC2 : ANIM_MDD;
    a->name = malloc(strlen(path) + 1);
    a->fp = fopen(path, "rb");
    if (!a->name)
      rc = wfio_fail(WF_ERR_NOMEM, "out of memory");
    else if (!a->fp)
      rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    else {
      strcpy(a->name, path);
      rc = a->kind == ANIM_PC2 ? open_pc2(a, path, scene) : open_mdd(a, path, scene);
    }
  } else {
    rc =
        wfio_fail(WF_ERR_UNSUPPORTED,
                  "%s: unknown animation format (use .pc2, .mdd, .gltf, .glb, .fbx, .dae or a "
                  "frame pattern like frames/%%04d.obj)",
                  path);
  }
  if (rc) {
    wf_anim_close(a);
    return rc;
  }
  *out = a;
  return WF_OK;
}

int wf_anim_mesh_path(const char *path, char **out)
{
  if (!out || !path)
    return wfio_fail(WF_ERR_BAD_ARG, "no animation path given");
  *out = NULL;
  wfio_clear_error();
  if (wfio_scene_file(path)) {
    *out = malloc(strlen(path) + 1);
    if (!*out)
      return wfio_fail(WF_ERR_NOMEM, "out of memory");
    strcpy(*out, path);
    return WF_OK;
  }
  if (!strchr(path, '%'))
    return wfio_fail(WF_ERR_UNSUPPORTED,
                     "%s: a point cache has no faces: give the mesh file as well", path);
  WfioPattern pat;
  uint32_t first = 0, n = 0;
  int rc = wfio_pattern_parse(path, &pat);
  if (rc)
    return rc;
  rc = wfio_pattern_range(&pat, path, &first, &n);
  if (!rc) {
    *out = malloc(pat.path_cap);
    if (*out)
      wfio_pattern_format(&pat, first, *out);
    else
      rc = wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  wfio_pattern_clear(&pat);
  return rc;
}

uint32_t wf_anim_num_frames(const WfAnim *a)
{
  return a ? a->num_frames : 0;
}

uint32_t wf_anim_num_vertices(const WfAnim *a)
{
  return a ? a->num_vertices : 0;
}

double wf_anim_fps(const WfAnim *a)
{
  return a ? a->fps : 0.0;
}

int wf_anim_read(WfAnim *a, uint32_t k, float *frame)
{
  if (!a || !frame)
    return wfio_fail(WF_ERR_BAD_ARG, "no animation or frame buffer given");
  if (k >= a->num_frames)
    return wfio_fail(WF_ERR_BAD_ARG, "frame %u out of range (%u frames)", k, a->num_frames);
  if (a->kind == ANIM_SCENE)
    return wfio_scene_anim_read(a->baker, k, frame);
  if (a->kind == ANIM_PATTERN) {
    wfio_pattern_format(&a->pat, a->first + k, a->path);
    return a->obj ? wfio_obj_positions(a->path, frame, a->num_vertices, NULL, &a->line,
                                       &a->line_cap)
                  : wfio_openmesh_positions(a->path, frame, a->num_vertices, NULL);
  }
  const size_t n = 3u * (size_t)a->num_vertices;
  off_t off = a->data_offset + (off_t)k * (off_t)(n * 4u);
  if (fseeko(a->fp, off, SEEK_SET) != 0)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot seek to frame %u", a->name, k);
  if (fread(frame, 4, n, a->fp) != n)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: short read at frame %u", a->name, k);
  if (a->big_endian != host_big_endian())
    swap_words(frame, n);
  for (size_t i = 0; i < n; i++)
    if (!isfinite(frame[i]))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: frame %u, vertex %zu is not finite", a->name,
                       k, i / 3u);
  return WF_OK;
}

/* ------------------------------------------------------------ PC2 writer */

struct WfPc2Writer {
  FILE *fp;
  char *path;
  uint32_t num_points;
  uint32_t samples;
  int failed;
  uint8_t *buf; /* one frame, little-endian */
};

static void store_u32le(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
  p[2] = (uint8_t)(v >> 16);
  p[3] = (uint8_t)(v >> 24);
}

static void pc2_free(WfPc2Writer *w)
{
  if (w->fp)
    fclose(w->fp);
  free(w->path);
  free(w->buf);
  free(w);
}

int wf_pc2_writer_open(const char *path, uint32_t num_points, WfPc2Writer **out)
{
  if (!out || !path || num_points == 0 || num_points > WF_MAX_VERTICES)
    return wfio_fail(WF_ERR_BAD_ARG, "bad PC2 writer arguments");
  *out = NULL;
  wfio_clear_error();
  WfPc2Writer *w = calloc(1, sizeof(*w));
  if (!w)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  w->path = malloc(strlen(path) + 1);
  w->buf = malloc(12u * (size_t)num_points);
  if (!w->path || !w->buf) {
    pc2_free(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  strcpy(w->path, path);
  w->num_points = num_points;
  w->fp = fopen(path, "wb");
  if (!w->fp) {
    int rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    pc2_free(w);
    return rc;
  }
  uint8_t h[PC2_HEADER];
  const float start = 0.0f, rate = 1.0f;
  uint32_t u;
  memcpy(h, PC2_SIGNATURE, 12);
  store_u32le(h + 12, 1);
  store_u32le(h + 16, num_points);
  memcpy(&u, &start, 4);
  store_u32le(h + 20, u);
  memcpy(&u, &rate, 4);
  store_u32le(h + 24, u);
  store_u32le(h + 28, 0);
  if (fwrite(h, 1, PC2_HEADER, w->fp) != PC2_HEADER) {
    int rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: write error", path);
    pc2_free(w);
    return rc;
  }
  *out = w;
  return WF_OK;
}

int wf_pc2_writer_write(WfPc2Writer *w, const float *frame)
{
  if (!w || !frame)
    return wfio_fail(WF_ERR_BAD_ARG, "no writer or frame given");
  if (w->samples == INT32_MAX)
    return wfio_fail(WF_ERR_BAD_ARG, "%s: too many frames for PC2", w->path);
  const size_t n = 3u * (size_t)w->num_points;
  for (size_t i = 0; i < n; i++) {
    uint32_t u;
    memcpy(&u, &frame[i], 4);
    store_u32le(w->buf + 4u * i, u);
  }
  if (fwrite(w->buf, 4, n, w->fp) != n) {
    w->failed = 1;
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: write error", w->path);
  }
  w->samples++;
  return WF_OK;
}

int wf_pc2_writer_close(WfPc2Writer *w)
{
  if (!w)
    return WF_OK;
  uint8_t c[4];
  store_u32le(c, w->samples);
  int bad = w->failed;
  bad |= fseeko(w->fp, 28, SEEK_SET) != 0;
  bad |= !bad && fwrite(c, 1, 4, w->fp) != 4;
  bad |= fclose(w->fp) != 0;
  w->fp = NULL;
  int rc = bad ? wfio_fail(WF_MESHIO_ERR_IO, "%s: write error", w->path) : WF_OK;
  pc2_free(w);
  return rc;
}

/* ------------------------------------------------------------ MDD writer */

/* The frame count comes first and the time stamps before the frames, so the
 * frames wait in a temporary file until close. */
struct WfMddWriter {
  FILE *fp;  /* the MDD file, written at close */
  FILE *tmp; /* the frames, big-endian */
  char *path;
  uint32_t num_points;
  uint32_t frames;
  double fps;
  int failed;
  uint8_t *buf; /* one frame */
};

static void store_u32be(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)(v >> 24);
  p[1] = (uint8_t)(v >> 16);
  p[2] = (uint8_t)(v >> 8);
  p[3] = (uint8_t)v;
}

static void mdd_free(WfMddWriter *w)
{
  if (w->fp)
    fclose(w->fp);
  if (w->tmp)
    fclose(w->tmp);
  free(w->path);
  free(w->buf);
  free(w);
}

int wf_mdd_writer_open(const char *path, uint32_t num_points, double fps, WfMddWriter **out)
{
  if (!out || !path || num_points == 0 || num_points > WF_MAX_VERTICES || !isfinite(fps) ||
      fps <= 0.0)
    return wfio_fail(WF_ERR_BAD_ARG, "bad MDD writer arguments");
  *out = NULL;
  wfio_clear_error();
  WfMddWriter *w = calloc(1, sizeof(*w));
  if (!w)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  w->path = malloc(strlen(path) + 1);
  w->buf = malloc(12u * (size_t)num_points);
  if (!w->path || !w->buf) {
    mdd_free(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  strcpy(w->path, path);
  w->num_points = num_points;
  w->fps = fps;
  w->fp = fopen(path, "wb");
  if (!w->fp) {
    int rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    mdd_free(w);
    return rc;
  }
  w->tmp = tmpfile();
  if (!w->tmp) {
    int rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot create a temporary file: %s", path,
                       strerror(errno));
    mdd_free(w);
    return rc;
  }
  *out = w;
  return WF_OK;
}

int wf_mdd_writer_write(WfMddWriter *w, const float *frame)
{
  if (!w || !frame)
    return wfio_fail(WF_ERR_BAD_ARG, "no writer or frame given");
  if (w->frames == INT32_MAX)
    return wfio_fail(WF_ERR_BAD_ARG, "%s: too many frames for MDD", w->path);
  const size_t n = 3u * (size_t)w->num_points;
  for (size_t i = 0; i < n; i++) {
    uint32_t u;
    memcpy(&u, &frame[i], 4);
    store_u32be(w->buf + 4u * i, u);
  }
  if (fwrite(w->buf, 4, n, w->tmp) != n) {
    w->failed = 1;
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: write error (temporary file)", w->path);
  }
  w->frames++;
  return WF_OK;
}

int wf_mdd_writer_close(WfMddWriter *w)
{
  if (!w)
    return WF_OK;
  int bad = w->failed;
  uint8_t h[8];
  store_u32be(h, w->frames);
  store_u32be(h + 4, w->num_points);
  bad |= fwrite(h, 1, 8, w->fp) != 8;
  for (uint32_t k = 0; !bad && k < w->frames; k++) {
    float t = (float)(k / w->fps);
    uint32_t u;
    memcpy(&u, &t, 4);
    store_u32be(h, u);
    bad |= fwrite(h, 1, 4, w->fp) != 4;
  }
  const size_t frame = 12u * (size_t)w->num_points;
  bad |= fflush(w->tmp) != 0 || fseeko(w->tmp, 0, SEEK_SET) != 0;
  for (uint32_t k = 0; !bad && k < w->frames; k++)
    bad |=
        fread(w->buf, 1, frame, w->tmp) != frame || fwrite(w->buf, 1, frame, w->fp) != frame;
  bad |= fclose(w->fp) != 0;
  w->fp = NULL;
  int rc = bad ? wfio_fail(WF_MESHIO_ERR_IO, "%s: write error", w->path) : WF_OK;
  mdd_free(w);
  return rc;
}
