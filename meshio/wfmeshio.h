/*
 * gst-wireframe mesh and animation files.
 *
 * A C interface over the file readers and writers used by the tools and the
 * elements. Reference meshes come from OBJ (own reader, so that vertex order
 * and o/g groups are exactly the file's), OFF, PLY, STL and OM (through
 * OpenMesh), and glTF 2.0 (.gltf, .glb), FBX and Collada (.dae) through
 * assimp; neither library appears in this header. Animations come from point
 * caches (PC2, MDD), from one mesh file per frame, or from the animation of
 * a glTF/FBX/Collada file baked to per-frame positions.
 *
 * Every function returns 0 (WF_OK) or a negative status: meshio's own
 * WF_MESHIO_ERR_IO and WF_MESHIO_ERR_FORMAT below, or one of the codec's
 * WfStatus values (wireframe.h) WF_ERR_BAD_ARG, WF_ERR_NOMEM,
 * WF_ERR_MISMATCH, WF_ERR_UNSUPPORTED; wf_meshio_strerror() names any of
 * them. On failure, wf_meshio_last_error() holds a sentence naming the file
 * and what is wrong; the message is per thread and stays valid until the
 * next meshio call of that thread.
 *
 * Vertex order: a frame is 3 * scene->num_vertices floats in node-table
 * order, and node vertices are always contiguous ranges of the file's vertex
 * order, so a point cache made for the file indexes the scene directly.
 * OBJ groups (docs: the "OBJ groups" comment of wf_mesh_read) follow that.
 */
#ifndef WFMESHIO_H
#define WFMESHIO_H

#include <stddef.h>
#include <stdint.h>

#include "wireframe.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Statuses of file access, beside the codec's WfStatus values. The I/O
 * error keeps the number the codec's enum carried for it before meshio had
 * its own (the codec leaves -8 unused); a file in the wrong format is the
 * codec's WF_ERR_FORMAT, which the codec's container also returns. */
typedef enum WfMeshioStatus {
  WF_MESHIO_ERR_IO = -8,               /* a file could not be opened, read or written */
  WF_MESHIO_ERR_FORMAT = WF_ERR_FORMAT /* a file is not in the format it claims to be */
} WfMeshioStatus;

/* A static English sentence for a meshio status or a codec WfStatus. */
const char *wf_meshio_strerror(int status);

/* The message of the last failed meshio call of this thread ("" if none). */
const char *wf_meshio_last_error(void);

/* ------------------------------------------------------- reference meshes */

/* Reads a reference mesh; the format is chosen by extension (case
 * insensitive): .obj (own reader), .off .ply .stl .om (OpenMesh), .gltf .glb
 * .fbx .dae (assimp; see "Scene files" below).
 *
 * OBJ groups: `o` and `g` statements name groups. When at least two groups
 * hold faces, the file becomes one node per group, provided the groups own
 * contiguous vertex ranges in file order, decided by the first rule that
 * fits:
 *  (a) declaration: a vertex belongs to the group active at its `v` line
 *      (the layout Blender and wf_objseq_writer write), each group's vertices
 *      are one run, and every face uses only vertices of its own group;
 *  (b) use: groups in order of their first face; group i starts at the
 *      smallest vertex its faces use (group 0 at vertex 0) and ends before
 *      group i+1 starts; every face stays inside its group's range.
 * Otherwise, and for a file with one group, the mesh is a single node named
 * after its group (or the file's base name when unnamed). Faces accept
 * v, v/vt, v/vt/vn and v//vn, and negative (relative) indices.
 *
 * Returns WF_MESHIO_ERR_IO (cannot open/read), WF_MESHIO_ERR_FORMAT (malformed file, index
 * out of range, face with < 3 vertices, non-finite coordinate, limit of
 * wireframe.h exceeded), WF_ERR_UNSUPPORTED (unknown extension), or
 * WF_ERR_NOMEM. On success *out owns a new scene. */
int wf_mesh_read(const char *path, WfScene **out);

/* Reads any supported file through OpenMesh (including .obj, merged into one
 * node). Vertex order is OpenMesh's; tests use it to check that OpenMesh and
 * the own OBJ reader agree. */
int wf_mesh_read_openmesh(const char *path, WfScene **out);

/* Reads n files, one node each (all groups of a file merged), named after the
 * file's base name without extension, in the given order. */
int wf_mesh_read_nodes(const char *const *paths, size_t n, WfScene **out);

/* Writes one frame of a scene (frame may be NULL: the reference positions)
 * as an OBJ: per node an `o name` line, its `v` lines and its `f` lines with
 * 1-based file-global indices, so wf_mesh_read gives the same node table. */
int wf_mesh_write_obj(const char *path, const WfScene *scene, const float *frame);

/* Scene files (glTF 2.0, FBX, Collada, through assimp): every mesh
 * primitive instanced by a node is one node of the scene (named after the
 * node, "-k" added when the node holds several primitives), in the file's
 * node order, depth first; glTF vertices keep the primitive's order, FBX and
 * Collada vertices are joined on position (assimp gives one per face
 * corner). Positions are in world space: the reference is the rest pose
 * (static node transforms, the mesh's default morph weights, skins in their
 * joints' static pose). A path may end in `#animation`, an animation's name
 * or index (wf_anim_open uses it, wf_mesh_read ignores it). */

/* ------------------------------------------------------------- animations */

typedef struct WfAnim WfAnim;

/* The file to read the mesh from when only an animation is given: a scene
 * file itself (with its `#animation`), or the first frame file of a frame
 * pattern. *out is a new string for free(). WF_ERR_UNSUPPORTED for a point
 * cache (it has no faces), else the errors of wf_anim_open. */
int wf_anim_mesh_path(const char *path_or_pattern, char **out);

/* Opens an animation for random access:
 *  - a path containing '%' is a per-frame pattern with one printf-style
 *    integer conversion (%d, %u, %i with optional 0 flag and width, e.g.
 *    frames/%04d.obj; %% is a literal '%'). The folder is listed: frame 0 is
 *    the file with the smallest number (any start, as Blender writes from
 *    its start frame), and every number up to the largest must have its
 *    file (a gap is WF_MESHIO_ERR_FORMAT naming the missing file). Each file's
 *    vertex count must equal the scene's. .obj frames are read without
 *    allocating; other formats go through OpenMesh.
 *  - .gltf .glb .fbx .dae, optionally with `#name` or `#index`: the file's
 *    animation of that name or index (default: the first), baked: morph
 *    target weights, skins (sum of weight x joint matrix x inverse bind
 *    matrix) and node transforms, keys interpolated linearly (rotations by
 *    slerp). The frame rate is the animation's own: 1 / the smallest gap
 *    between its key times, snapped to a whole number within 1e-3; frame 0
 *    is at the first key, the last at the last key. A file without
 *    animation is one frame (the rest pose) with fps 0. An unknown name or
 *    index is WF_ERR_BAD_ARG, the message listing what the file has.
 *  - .pc2: Point Cache 2, little-endian (shared/data/README.md).
 *  - .mdd: big-endian int32 frames, int32 points, float32 times[frames],
 *    then xyz per frame per point.
 * Headers are checked against the file size; the point count must equal
 * scene->num_vertices (scene may be NULL to skip that check).
 * Returns WF_MESHIO_ERR_IO, WF_MESHIO_ERR_FORMAT, WF_ERR_MISMATCH (vertex count differs
 * from the scene), WF_ERR_UNSUPPORTED, WF_ERR_BAD_ARG (bad pattern) or
 * WF_ERR_NOMEM. */
int wf_anim_open(const char *path_or_pattern, const WfScene *scene, WfAnim **out);

uint32_t wf_anim_num_frames(const WfAnim *anim);
uint32_t wf_anim_num_vertices(const WfAnim *anim);
/* Frames per second when the file says, else 0. For MDD: (frames - 1) over
 * the span of the time stamps, snapped to a whole number within 1e-3. */
double wf_anim_fps(const WfAnim *anim);

/* Reads frame k (0-based) into frame (3 * num_vertices floats). Allocates
 * nothing (except through OpenMesh for non-OBJ frame files). Returns
 * WF_ERR_BAD_ARG for k out of range, WF_MESHIO_ERR_IO, or WF_MESHIO_ERR_FORMAT (short or
 * malformed frame, non-finite value, vertex count changed). */
int wf_anim_read(WfAnim *anim, uint32_t k, float *frame);

/* NULL is a no-op. */
void wf_anim_close(WfAnim *anim);

/* -------------------------------------------------------------- sequences */

/* What wf_sequence_load reads: the input options of the tools (wfcodec
 * --mesh, --animation, --pattern, --size, --seed, --frames, --fps). Zeroed,
 * it is the talking head, 764 frames at 30 Hz. */
typedef struct WfSequenceSpec {
  const char *mesh;      /* reference mesh (wf_mesh_read); NULL with an animation:
                            the one wf_anim_mesh_path names */
  const char *animation; /* anything wf_anim_open takes; NULL: the pattern below */
  WfPattern pattern;     /* without animation: wf_synth_new(pattern, size, seed, fps) */
  uint32_t size;
  uint32_t seed;
  uint32_t frames; /* files: the first frames (0 = all); a pattern: this
                            many (0 = 764 for the talking head, else 300) */
  double fps;      /* > 0: this rate; 0: the animation's own
                            (wf_anim_fps), else 30 */
  unsigned flags;  /* WF_SEQUENCE_* */
} WfSequenceSpec;

/* mesh may be a comma-separated list of node files (wf_mesh_read_nodes). */
#define WF_SEQUENCE_NODE_FILES 1u
/* Without mesh, the animation (a point cache) is its own model: one node
 * named "mesh" without faces, its frame 0 the reference positions. */
#define WF_SEQUENCE_POINTS 2u

/* A whole sequence in memory. Read the first five fields; free with
 * wf_sequence_clear. */
typedef struct WfSequence {
  const WfScene *scene;
  float *frames; /* num_frames frames of 3 * scene->num_vertices floats */
  uint32_t num_frames;
  double fps;
  char name[128];       /* the animation's last two path components
                          ("horse-gallop/anim.pc2"), or the pattern's name */
  WfScene *owned_scene; /* private */
  WfSynth *synth;       /* private */
} WfSequence;

/* Called after each frame read from a file (done of total frames). */
typedef void (*WfSequenceProgress)(void *user, double done, double total);

/* Loads a sequence: the mesh, then every frame of the animation (or of the
 * pattern) into out->frames. progress may be NULL. On failure out is
 * cleared and the status is one of wf_mesh_read, wf_mesh_read_nodes,
 * wf_anim_open and wf_anim_read, or WF_ERR_BAD_ARG (a mesh without an
 * animation, an unknown pattern), or WF_ERR_NOMEM (the frames do not fit),
 * with wf_meshio_last_error() saying which. */
int wf_sequence_load(const WfSequenceSpec *spec, WfSequence *out, WfSequenceProgress progress,
                     void *user);

/* Frees what wf_sequence_load allocated and zeroes seq; NULL is a no-op. */
void wf_sequence_clear(WfSequence *seq);

/* ------------------------------------------------------------ whole files */

/* Reads a whole file (any content) into *data, a new buffer for free(), of
 * *size bytes. WF_MESHIO_ERR_IO (cannot open or read) or WF_ERR_NOMEM. */
int wf_meshio_read_file(const char *path, uint8_t **data, size_t *size);

/* ---------------------------------------------------------------- writers */

typedef struct WfPc2Writer WfPc2Writer;

/* Creates a PC2 file for num_points points (start frame 0, sample rate 1);
 * the sample count is patched in at close. */
int wf_pc2_writer_open(const char *path, uint32_t num_points, WfPc2Writer **out);
/* Appends one frame of 3 * num_points floats. Allocates nothing. */
int wf_pc2_writer_write(WfPc2Writer *w, const float *frame);
/* Patches the sample count, closes and frees; returns WF_MESHIO_ERR_IO if any write
 * failed. NULL is a no-op returning WF_OK. */
int wf_pc2_writer_close(WfPc2Writer *w);

typedef struct WfMddWriter WfMddWriter;

/* Creates an MDD file (the layout wf_anim_open reads) for num_points points
 * at fps (> 0): frame k is stamped k / fps seconds. The header holds the
 * frame count and the time stamps come before the frames, so frames wait in
 * a temporary file until close writes the file. */
int wf_mdd_writer_open(const char *path, uint32_t num_points, double fps, WfMddWriter **out);
/* Appends one frame of 3 * num_points floats. Allocates nothing. */
int wf_mdd_writer_write(WfMddWriter *w, const float *frame);
/* Writes header, time stamps and frames, closes and frees; WF_MESHIO_ERR_IO if any
 * write failed. NULL is a no-op returning WF_OK. */
int wf_mdd_writer_close(WfMddWriter *w);

typedef struct WfObjSeqWriter WfObjSeqWriter;

/* Writes one OBJ per frame (wf_mesh_write_obj) to pattern (same syntax as
 * wf_anim_open), numbering files from first_index. The scene must outlive
 * the writer. */
int wf_objseq_writer_open(const char *pattern, const WfScene *scene, uint32_t first_index,
                          WfObjSeqWriter **out);
int wf_objseq_writer_write(WfObjSeqWriter *w, const float *frame);
/* Frees the writer; NULL is a no-op. */
void wf_objseq_writer_close(WfObjSeqWriter *w);

typedef struct WfGltfWriter WfGltfWriter;

/* Writes an animation as glTF 2.0: path ending in .gltf (JSON, with the
 * binary buffer beside it in a file of the same name ending .bin, where
 * characters other than letters, digits and -._~ become _, as the buffer's
 * URI holds it) or .glb (one binary file). Each node of the scene is a glTF node with one mesh of
 * one triangle primitive (polygons split into fans from their first vertex;
 * the vertex order is the scene's) at the reference positions; frame k is
 * morph target k of every mesh (frame minus reference), and the animation
 * "frames" sets weight 1 on target k and 0 on the others at k / fps seconds,
 * STEP interpolated, so a reader gives back frame k at that time (within one
 * float rounding of reference + delta). Frames wait in a temporary file
 * until close writes the file; the scene is copied at open. fps is in
 * (0, 1000]. A file beyond 4 GiB (the GLB limit, applied to both) is refused:
 * by open when the model alone is too large, by write for the frame that
 * would cross it (WF_MESHIO_ERR_FORMAT, naming the frame). A node without faces is
 * WF_MESHIO_ERR_FORMAT. */
int wf_gltf_writer_open(const char *path, const WfScene *scene, double fps,
                        WfGltfWriter **out);
/* Appends one frame of 3 * num_vertices floats (finite). Allocates only to
 * grow the per-frame bounds table. */
int wf_gltf_writer_write(WfGltfWriter *w, const float *frame);
/* Writes the file, closes and frees; WF_MESHIO_ERR_IO if any write failed. NULL is
 * a no-op returning WF_OK. */
int wf_gltf_writer_close(WfGltfWriter *w);

#ifdef __cplusplus
}
#endif

#endif /* WFMESHIO_H */
