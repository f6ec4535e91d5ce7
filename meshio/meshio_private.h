/* Internal glue between the meshio sources; not installed, not public.
 *
 * Who calls whom (no cycles): common.c is the leaf every other source uses;
 * pattern.c uses common.c; openmesh_io.cpp, assimp_io.cpp and gltf_writer.c
 * use only common.c; sequence.c (OBJ, dispatch) uses common.c, pattern.c,
 * openmesh_io.cpp and assimp_io.cpp; pointcache.c (animations) uses those
 * and sequence.c's OBJ positions; load.c (whole sequences) uses the public
 * functions. */
#ifndef WF_MESHIO_PRIVATE_H
#define WF_MESHIO_PRIVATE_H

#include <stddef.h>
#include <stdint.h>

#include "wfmeshio.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------ common.c */

/* Records the message returned by wf_meshio_last_error() and returns status. */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
int wfio_fail(int status, const char *fmt, ...);
void wfio_clear_error(void);

/* Case-insensitive test of a path's extension (ext with the dot). */
int wfio_has_ext(const char *path, const char *ext);

/* The file's base name without directory and extension, truncated to fit. */
void wfio_base_name(const char *path, char *out, size_t cap);

/* A single mesh with file-global indices, as read from one file. */
typedef struct WfioMesh {
  uint32_t num_vertices;
  float *positions;
  uint32_t num_faces;
  uint32_t *face_start; /* num_faces + 1 */
  uint32_t *face_index;
} WfioMesh;

void wfio_mesh_clear(WfioMesh *m);

/* The whole file into a new buffer for free(), NUL-terminated after *size
 * bytes. WF_MESHIO_ERR_IO (cannot open or read) or WF_ERR_NOMEM, with the message
 * naming the file. */
int wfio_read_file(const char *path, char **out, size_t *size);

/* ------------------------------------------------------- openmesh_io.cpp */

/* OpenMesh readers (openmesh_io.cpp); they never throw. */
int wfio_openmesh_read(const char *path, WfioMesh *out);
/* Reads only the positions into frame, which holds num_vertices vertices;
 * a different vertex count is WF_MESHIO_ERR_FORMAT. With frame NULL, only counts:
 * *count gets the file's vertex count. */
int wfio_openmesh_positions(const char *path, float *frame, uint32_t num_vertices,
                            uint32_t *count);

/* ----------------------------------------------------------- sequence.c */

/* Positions of an OBJ's `v` lines into frame (same contract as above).
 * *line / *line_cap is a getline buffer kept by the caller, so that reading
 * frame after frame does not allocate. */
int wfio_obj_positions(const char *path, float *frame, uint32_t num_vertices, uint32_t *count,
                       char **line, size_t *line_cap);

/* --------------------------------------------------------- assimp_io.cpp */

/* Scene files through assimp (assimp_io.cpp): .gltf .glb .fbx .dae, the
 * path optionally followed by `#animation` (a name or an index). */
int wfio_scene_file(const char *path);
int wfio_scene_read(const char *path, WfScene **out);
typedef struct WfioSceneAnim WfioSceneAnim;
int wfio_scene_anim_open(const char *path, const WfScene *scene, WfioSceneAnim **out,
                         uint32_t *frames, uint32_t *vertices, double *fps);
int wfio_scene_anim_read(WfioSceneAnim *a, uint32_t k, float *frame);
void wfio_scene_anim_close(WfioSceneAnim *a);

/* --------------------------------------------------------- gltf_writer.c */

/* The largest glTF file wf_gltf_writer_* writes (GLB lengths are uint32);
 * tests lower it to check the refusal without writing gigabytes. */
extern uint64_t wfio_gltf_max_bytes;

/* ------------------------------------------------------------ pattern.c */

/* A printf-like frame file pattern with exactly one integer conversion. */
typedef struct WfioPattern {
  char *prefix; /* %% already unescaped */
  char *suffix;
  int width;
  int zero;
  size_t path_cap; /* enough for any uint32 index */
} WfioPattern;

int wfio_pattern_parse(const char *pattern, WfioPattern *out);
/* The frame files of a pattern on disk (the folder is listed): *first the
 * smallest number, *count the files from there to the largest, which must
 * all exist (else WF_MESHIO_ERR_FORMAT naming the first missing file); WF_MESHIO_ERR_IO
 * when none matches. Only the pattern's own spelling of a number counts. */
int wfio_pattern_range(const WfioPattern *p, const char *pattern, uint32_t *first,
                       uint32_t *count);
void wfio_pattern_format(const WfioPattern *p, uint32_t index, char *buf);
void wfio_pattern_clear(WfioPattern *p);

#ifdef __cplusplus
}
#endif

#endif
