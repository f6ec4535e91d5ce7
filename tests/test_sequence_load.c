/* wf_sequence_load (meshio/load.c): the tools' input in memory. Patterns
 * with their default lengths, mesh + point cache, --frames and --fps,
 * node file lists, a point cache as its own model, the mesh taken from a
 * frame pattern, and every failure leaving the sequence empty with a
 * message; wf_meshio_read_file and wf_meshio_strerror. */
#include "wfmeshio.h"
#include "wftest.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[256];

/* A path in the test folder; each call has its own buffer (the test makes
 * fewer than 64 calls), so specs can hold them. */
static const char *tmp(const char *name)
{
  static char buf[64][512];
  static int next;
  if (next == 64) {
    fprintf(stderr, "tmp(): more than 64 paths\n");
    exit(1);
  }
  char *b = buf[next++];
  snprintf(b, sizeof(buf[0]), "%s/%s", dir, name);
  return b;
}

static WfScene *quad_scene(const char *name, float x)
{
  WfScene *s = wf_scene_new();
  const float p[12] = {x, 0, 0, x + 1, 0, 0, x + 1, 1, 0, x, 1, 0};
  const uint32_t idx[4] = {0, 1, 2, 3}, starts[2] = {0, 4};
  CHECK_OK(wf_scene_add_node(s, name, 4, p, 1, starts, idx));
  return s;
}

/* Frame k of an animation of nv vertices: every coordinate moves. */
static void make_frame(uint32_t nv, uint32_t k, float *f)
{
  for (uint32_t j = 0; j < 3 * nv; j++)
    f[j] = (float)j * 0.25f + (float)k * 0.5f + (j % 3 == 2 ? 0.125f * (float)k : 0.0f);
}

static void write_pc2(const char *path, uint32_t nv, uint32_t frames)
{
  WfPc2Writer *w = NULL;
  float f[48];
  CHECK_OK(wf_pc2_writer_open(path, nv, &w));
  for (uint32_t k = 0; k < frames; k++) {
    make_frame(nv, k, f);
    CHECK_OK(wf_pc2_writer_write(w, f));
  }
  CHECK_OK(wf_pc2_writer_close(w));
}

static int is_empty(const WfSequence *s)
{
  return !s->scene && !s->frames && !s->num_frames && !s->owned_scene && !s->synth;
}

typedef struct Calls {
  uint32_t n;
  int ordered;
  double total;
} Calls;

static void count_progress(void *user, double done, double total)
{
  Calls *c = user;
  c->n++;
  c->ordered &= done == (double)c->n;
  c->total = total;
}

static void patterns(void)
{
  WfSequenceSpec spec;
  WfSequence seq;
  memset(&spec, 0, sizeof(spec));
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == WF_TALKING_HEAD_EXTENDED && seq.fps == 30.0);
  CHECK(!strcmp(seq.name, "talking-head"));
  int st = 0;
  WfSynth *ref = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, 30.0, &st);
  CHECK(ref && seq.scene->num_vertices == wf_synth_scene(ref)->num_vertices);
  const size_t stride = 3u * (size_t)seq.scene->num_vertices;
  float *f = malloc(stride * sizeof(float));
  for (uint32_t k = 0; f && ref && k < seq.num_frames; k += 97) {
    wf_synth_frame(ref, k, f);
    CHECK_MSG(!memcmp(f, seq.frames + k * stride, stride * sizeof(float)), "frame %u", k);
  }
  free(f);
  wf_synth_free(ref);
  wf_sequence_clear(&seq);
  CHECK(is_empty(&seq));

  /* other patterns: 300 frames by default, any number on request */
  spec.pattern = WF_PATTERN_CLOTH;
  spec.size = 200;
  spec.seed = 3;
  spec.fps = 25;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 300 && seq.fps == 25.0 && !strcmp(seq.name, "cloth"));
  wf_sequence_clear(&seq);
  spec.frames = 1000;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 1000);
  wf_sequence_clear(&seq);

  spec.pattern = (WfPattern)7;
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_ERR_BAD_ARG && is_empty(&seq));
  CHECK(strstr(wf_meshio_last_error(), "pattern") != NULL);
  CHECK(wf_sequence_load(NULL, &seq, NULL, NULL) == WF_ERR_BAD_ARG && is_empty(&seq));
  CHECK(wf_sequence_load(&spec, NULL, NULL, NULL) == WF_ERR_BAD_ARG);
  wf_sequence_clear(NULL);
}

static void files(void)
{
  WfScene *quad = quad_scene("quad", 0);
  CHECK_OK(wf_mesh_write_obj(tmp("quad.obj"), quad, NULL));
  write_pc2(tmp("anim.pc2"), 4, 5);
  write_pc2(tmp("anim8.pc2"), 8, 6);

  WfSequenceSpec spec;
  WfSequence seq;
  memset(&spec, 0, sizeof(spec));
  spec.mesh = tmp("quad.obj");
  spec.animation = tmp("anim.pc2");
  Calls calls = {0, 1, 0};
  CHECK_OK(wf_sequence_load(&spec, &seq, count_progress, &calls));
  CHECK(seq.num_frames == 5 && seq.scene->num_nodes == 1 && seq.scene->num_vertices == 4);
  CHECK(calls.n == 5 && calls.ordered && calls.total == 5.0);
  float f[48];
  for (uint32_t k = 0; k < seq.num_frames; k++) {
    make_frame(4, k, f);
    CHECK_MSG(!memcmp(f, seq.frames + 12u * k, 12 * sizeof(float)), "frame %u", k);
  }
  /* the name: the last two path components */
  const char *slash = strrchr(dir, '/');
  char want[300];
  snprintf(want, sizeof(want), "%s/anim.pc2", slash ? slash + 1 : dir);
  CHECK_MSG(!strcmp(seq.name, want), "%s", seq.name);
  /* the file's rate, else 30 (as wf_anim_fps says) */
  WfAnim *a = NULL;
  CHECK_OK(wf_anim_open(tmp("anim.pc2"), NULL, &a));
  double file_fps = wf_anim_fps(a);
  wf_anim_close(a);
  CHECK(seq.fps == (file_fps > 0 ? file_fps : 30.0));
  wf_sequence_clear(&seq);

  /* --frames cuts, never extends; --fps wins */
  spec.frames = 3;
  spec.fps = 12.5;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 3 && seq.fps == 12.5);
  wf_sequence_clear(&seq);
  spec.frames = 50;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 5);
  wf_sequence_clear(&seq);
  spec.frames = 0;
  spec.fps = 0;

  /* failures leave the sequence empty, with the file named */
  spec.animation = tmp("none.pc2");
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_MESHIO_ERR_IO && is_empty(&seq));
  CHECK(strstr(wf_meshio_last_error(), "none.pc2") != NULL);
  spec.animation = tmp("anim8.pc2");
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_ERR_MISMATCH && is_empty(&seq));
  spec.animation = NULL;
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_ERR_BAD_ARG && is_empty(&seq));

  /* a point cache has no faces: the mesh must be given, unless it is its
   * own model (bench_frames) */
  spec.mesh = NULL;
  spec.animation = tmp("anim.pc2");
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_ERR_UNSUPPORTED && is_empty(&seq));
  spec.flags = WF_SEQUENCE_POINTS;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 5 && seq.scene->num_nodes == 1 && seq.scene->num_vertices == 4);
  CHECK(!strcmp(seq.scene->nodes[0].name, "mesh") && seq.scene->nodes[0].num_faces == 0);
  make_frame(4, 0, f);
  CHECK(!memcmp(seq.scene->nodes[0].positions, f, 12 * sizeof(float)));
  wf_sequence_clear(&seq);
  /* with a mesh, the flag changes nothing */
  spec.mesh = tmp("quad.obj");
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(!strcmp(seq.scene->nodes[0].name, "quad") && seq.scene->nodes[0].num_faces == 1);
  wf_sequence_clear(&seq);

  /* node files: a comma-separated list only with the flag */
  WfScene *left = quad_scene("l", 0), *right = quad_scene("r", 5);
  CHECK_OK(wf_mesh_write_obj(tmp("left.obj"), left, NULL));
  CHECK_OK(wf_mesh_write_obj(tmp("right.obj"), right, NULL));
  char list[1100];
  snprintf(list, sizeof(list), "%s,%s", tmp("left.obj"), tmp("right.obj"));
  spec.mesh = list;
  spec.animation = tmp("anim8.pc2");
  spec.flags = WF_SEQUENCE_NODE_FILES;
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 6 && seq.scene->num_nodes == 2 && seq.scene->num_vertices == 8);
  CHECK(seq.scene->num_nodes == 2 && !strcmp(seq.scene->nodes[0].name, "left") &&
        !strcmp(seq.scene->nodes[1].name, "right"));
  wf_sequence_clear(&seq);
  spec.flags = 0;
  CHECK(wf_sequence_load(&spec, &seq, NULL, NULL) == WF_MESHIO_ERR_IO && is_empty(&seq));
  wf_scene_free(left);
  wf_scene_free(right);

  /* a frame pattern: the mesh is its first file */
  WfObjSeqWriter *w = NULL;
  CHECK_OK(wf_objseq_writer_open(tmp("walk_%03d.obj"), quad, 7, &w));
  for (uint32_t k = 0; k < 4; k++) {
    make_frame(4, k, f);
    CHECK_OK(wf_objseq_writer_write(w, f));
  }
  wf_objseq_writer_close(w);
  memset(&spec, 0, sizeof(spec));
  spec.animation = tmp("walk_%03d.obj");
  CHECK_OK(wf_sequence_load(&spec, &seq, NULL, NULL));
  CHECK(seq.num_frames == 4 && seq.scene->num_vertices == 4 && seq.fps == 30.0);
  make_frame(4, 3, f);
  CHECK(seq.frames && !memcmp(seq.frames + 36, f, 12 * sizeof(float)));
  make_frame(4, 0, f);
  CHECK(!memcmp(seq.scene->nodes[0].positions, f, 12 * sizeof(float)));
  wf_sequence_clear(&seq);
  wf_scene_free(quad);
}

static void whole_files(void)
{
  FILE *fp = fopen(tmp("bytes.bin"), "wb");
  CHECK(fp != NULL);
  uint8_t bytes[70000];
  for (size_t i = 0; i < sizeof(bytes); i++)
    bytes[i] = (uint8_t)(i * 7u + (i >> 9));
  if (fp) {
    CHECK(fwrite(bytes, 1, sizeof(bytes), fp) == sizeof(bytes));
    CHECK(fclose(fp) == 0);
  }
  uint8_t *data = NULL;
  size_t size = 0;
  CHECK_OK(wf_meshio_read_file(tmp("bytes.bin"), &data, &size));
  CHECK(data && size == sizeof(bytes) && !memcmp(data, bytes, size));
  free(data);
  fp = fopen(tmp("empty.bin"), "wb");
  if (fp)
    fclose(fp);
  CHECK_OK(wf_meshio_read_file(tmp("empty.bin"), &data, &size));
  CHECK(data && size == 0);
  free(data);
  CHECK(wf_meshio_read_file(tmp("nothing.bin"), &data, &size) == WF_MESHIO_ERR_IO);
  CHECK(data == NULL && size == 0 && strstr(wf_meshio_last_error(), "nothing.bin"));
  CHECK(wf_meshio_read_file(NULL, &data, &size) == WF_ERR_BAD_ARG);

  /* meshio's statuses have their own sentences; the codec's pass through */
  CHECK(strlen(wf_meshio_strerror(WF_MESHIO_ERR_IO)) > 10);
  CHECK(strlen(wf_meshio_strerror(WF_MESHIO_ERR_FORMAT)) > 10);
  CHECK(
      strcmp(wf_meshio_strerror(WF_MESHIO_ERR_IO), wf_meshio_strerror(WF_MESHIO_ERR_FORMAT)));
  CHECK(!strcmp(wf_meshio_strerror(WF_ERR_NOMEM), wf_strerror(WF_ERR_NOMEM)));
  CHECK(!strcmp(wf_meshio_strerror(WF_ERR_MISMATCH), wf_strerror(WF_ERR_MISMATCH)));
}

int main(void)
{
  snprintf(dir, sizeof(dir), "%s/wfseqload-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
           (int)getpid());
  char cmd[600];
  snprintf(cmd, sizeof(cmd), "mkdir -p '%s'", dir);
  CHECK(system(cmd) == 0);
  patterns();
  files();
  whole_files();
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
  if (!wftest_failures)
    CHECK(system(cmd) == 0);
  return WFTEST_RESULT();
}
