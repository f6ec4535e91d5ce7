/*
 * gst-wireframe codec core: DPCM coding of animated wireframe meshes.
 *
 * One public header, C11, no dependency beyond libc and libm. Every symbol is
 * prefixed wf_ / Wf / WF_. Functions that can fail return a WfStatus (0 on
 * success, a negative WF_ERR_* code otherwise); wf_strerror() names it. The
 * core never prints and never aborts on bad input: every byte handed to a
 * parser or decoder is treated as untrusted.
 *
 * A frame of an animation is an array of 3 * scene->num_vertices floats: the
 * xyz of every vertex of every node, in node-table order.
 */
#ifndef WIREFRAME_H
#define WIREFRAME_H

#include <stddef.h>
#include <stdint.h>

#include "wfversion.h"

/* Exports. The shared library (libwireframe-1.0) is built with
 * -fvisibility=hidden: everything declared in this header, up to the
 * matching pop at its end, is its public ABI, and nothing else is. WF_API
 * marks a single declaration the same way where a pragma does not reach. */
#if defined(__GNUC__) || defined(__clang__)
#define WF_API __attribute__((visibility("default")))
#pragma GCC visibility push(default)
#else
#define WF_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- status */

typedef enum WfStatus {
  WF_OK = 0,
  WF_ERR_BAD_ARG = -1,          /* an argument is out of range or NULL */
  WF_ERR_BUFFER_TOO_SMALL = -2, /* the output buffer cannot hold the result */
  WF_ERR_CORRUPT = -3,          /* input is malformed, truncated or has trailing bytes */
  WF_ERR_VERSION = -4,          /* input is of an unknown bitstream version */
  WF_ERR_NOMEM = -5,            /* an allocation failed */
  WF_ERR_MISMATCH = -6,         /* a frame does not belong to this scene model */
  WF_ERR_NO_REFERENCE = -7,     /* a P-frame arrived without the state it predicts from
                                   (no I-frame or quantiser table seen yet) */
  WF_ERR_IO = -8,               /* a file could not be opened, read or written */
  WF_ERR_FORMAT = -9,           /* a file is not in the format it claims to be */
  WF_ERR_UNSUPPORTED = -10,     /* a valid request this build cannot serve */
  WF_ERR_LIMIT = -11            /* valid input beyond a receiver limit (WfLimits) */
} WfStatus;

/* A static English sentence for a status code; never NULL. */
const char *wf_strerror(int status);

/* The library's version at run time, (major << 16) | (minor << 8) | micro,
 * and as a string "major.minor.micro"; compare with WF_VERSION (the
 * header's) to detect a mismatch between headers and library. */
uint32_t wf_version(void);
const char *wf_version_string(void);

/* ----------------------------------------------------------------- scene */

/* Hard limits checked by every parser, so that a hostile header cannot make
 * the core allocate without bound. */
#define WF_MAX_NODES 1024u
#define WF_MAX_VERTICES (1u << 22) /* per scene, summed over nodes */
#define WF_MAX_FACE_INDICES (1u << 25) /* per scene */
#define WF_NAME_MAX 64u /* bytes of a node name, including the terminating NUL */

/* One IndexedFaceSet of the paper: a named vertex set with its reference
 * (neutral) positions and polygonal faces. Face f has the vertex indices
 * face_index[face_start[f] .. face_start[f+1]-1], each < num_vertices. */
typedef struct WfNode {
  char name[WF_NAME_MAX];
  uint32_t num_vertices;
  float *positions; /* 3 * num_vertices, owned by the scene */
  uint32_t num_faces;
  uint32_t *face_start; /* num_faces + 1 entries, face_start[0] == 0 */
  uint32_t *face_index; /* face_start[num_faces] entries */
} WfNode;

/* The node table. Treat as read-only; change it only through wf_scene_*. */
typedef struct WfScene {
  uint32_t num_nodes;
  WfNode *nodes;
  uint32_t num_vertices; /* sum of nodes[i].num_vertices */
  uint32_t capacity;     /* allocated entries of nodes */
} WfScene;

/* An empty scene, or NULL when out of memory. */
WfScene *wf_scene_new(void);
/* Frees the scene and everything it owns. NULL is a no-op. */
void wf_scene_free(WfScene *scene);

/* Appends a node, copying its data. name may be NULL (the node is then named
 * "node<i>") and is truncated to WF_NAME_MAX-1 bytes. face_start may be NULL
 * when every face is a triangle (then face_index holds 3 * num_faces indices).
 * Returns WF_ERR_BAD_ARG on a vertex index out of range, a face with fewer
 * than 3 vertices, non-finite positions or a limit exceeded. */
int wf_scene_add_node(WfScene *scene, const char *name, uint32_t num_vertices,
                      const float *positions, uint32_t num_faces,
                      const uint32_t *face_start, const uint32_t *face_index);

/* Index of the first vertex of node n in a frame (in vertices, not floats). */
uint32_t wf_scene_node_offset(const WfScene *scene, uint32_t node);

/* Copies the reference positions of every node into frame (3*num_vertices). */
void wf_scene_reference_frame(const WfScene *scene, float *frame);

/* Axis-aligned bounding box of the reference positions. */
void wf_scene_bounds(const WfScene *scene, float min[3], float max[3]);

/* The model: a versioned, compact, lossless binary serialisation of a
 * scene (WFM version 2: positions bit-exact, connectivity exact, range
 * coded; FORMAT.md "Model"), small enough to travel in caps and in RTP
 * config packets. wf_scene_serialized_size() is its exact size (0 only when
 * out of memory: the coder allocates temporary tables, O(vertices + face
 * indices)); wf_scene_serialize() writes it and returns
 * WF_ERR_BUFFER_TOO_SMALL when capacity is short, WF_ERR_NOMEM. */
size_t wf_scene_serialized_size(const WfScene *scene);
int wf_scene_serialize(const WfScene *scene, uint8_t *out, size_t capacity,
                       size_t *written);

/* Parses a model, version 2 or the older version 1. Every count and index
 * is validated against the limits above and the input length (no
 * allocation beyond a fixed multiple of it); trailing bytes are an error.
 * On success *out owns a new scene; on failure *out is NULL and nothing
 * leaks. Returns WF_ERR_CORRUPT, WF_ERR_VERSION or WF_ERR_NOMEM. */
int wf_scene_parse(const uint8_t *data, size_t size, WfScene **out);

/* Receiver limits: how much a sender may make a receiver allocate and
 * compute. The format's own limits (WF_MAX_*) bound what a model can be;
 * these bound what a receiver accepts, and are checked before anything is
 * allocated or looped over (docs/limits.md). A field of 0 means "the
 * format's limit" (no tighter bound). */
typedef struct WfLimits {
  uint32_t max_vertices;      /* vertices of a model, summed over nodes */
  uint32_t max_face_indices;  /* face indices of a model */
  uint32_t max_model_bytes;   /* bytes of a serialised model */
  uint32_t max_fps;           /* frames per second (fps_n / fps_d <= this) */
  uint32_t max_gap_ms;        /* longest run of lost frames concealed, in ms
                                 of stream time; longer gaps restart the
                                 timeline instead of being filled */
  uint32_t max_vertex_rate;   /* vertices decoded per second: model vertices
                                 x frame rate (what a frame rate costs) */
} WfLimits;

/* The defaults: 262144 vertices, 2097152 face indices, 8 MiB of model,
 * 240 frames per second, 10 s of gap (2400 frames at 240 fps), 4194304
 * vertices per second (the largest model at 16 fps, the talking head's 814
 * vertices at 240; about a core's worth of decoding, docs/receiver.md). */
#define WF_LIMITS_DEFAULT_VERTICES (1u << 18)
#define WF_LIMITS_DEFAULT_FACE_INDICES (1u << 21)
#define WF_LIMITS_DEFAULT_MODEL_BYTES (8u << 20)
#define WF_LIMITS_DEFAULT_FPS 240u
#define WF_LIMITS_DEFAULT_GAP_MS 10000u
#define WF_LIMITS_DEFAULT_VERTEX_RATE (1u << 22)
void wf_limits_default(WfLimits *limits);

/* WF_OK when fps_n / fps_d is a positive rate within limits->max_fps
 * (limits NULL: any positive rate), WF_ERR_LIMIT above it, WF_ERR_BAD_ARG
 * when fps_n or fps_d is 0. */
int wf_limits_check_rate(const WfLimits *limits, uint32_t fps_n,
                         uint32_t fps_d);

/* WF_OK when num_vertices at fps_n / fps_d stays within
 * limits->max_vertex_rate (and the rate within max_fps), WF_ERR_LIMIT
 * otherwise, WF_ERR_BAD_ARG for a zero rate. */
int wf_limits_check_load(const WfLimits *limits, uint32_t num_vertices,
                         uint32_t fps_n, uint32_t fps_d);

/* The most lost frames one gap may be filled with at fps_n / fps_d:
 * floor(max_gap_ms * fps / 1000), at least 1; 0 for a bad rate. Bounded by
 * max_gap_ms * max_fps / 1000 for a rate that passed wf_limits_check_rate. */
uint64_t wf_limits_gap_frames(const WfLimits *limits, uint32_t fps_n,
                              uint32_t fps_d);

/* wf_scene_parse with receiver limits (NULL: the format's only): the size
 * against max_model_bytes before reading, the declared vertex and face
 * index counts against max_vertices and max_face_indices before anything
 * of their size is allocated or decoded. WF_ERR_LIMIT for a valid-looking
 * model beyond the limits, else as wf_scene_parse. */
int wf_scene_parse_limited(const uint8_t *data, size_t size,
                           const WfLimits *limits, WfScene **out);

/* CRC-32 (IEEE) of the serialised model (what wf_scene_serialize writes,
 * whatever version the scene was parsed from); 0 when out of memory. Every
 * coded frame carries its low 16 bits so that a decoder can tell a frame of
 * another model. */
uint32_t wf_scene_checksum(const WfScene *scene);

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of a byte range. */
uint32_t wf_crc32(uint32_t crc, const uint8_t *data, size_t size);

/* ----------------------------------------------------------- frame coding */

typedef enum WfProfile {
  WF_PROFILE_PAPER = 0,     /* exactly the paper's scheme (FORMAT.md) */
  WF_PROFILE_PREDICTIVE = 1, /* the paper's signal, quantiser and error bound;
                               the symbols coded with the node's decoded face
                               neighbours: 0.55-0.9 of the paper's size
                               (FORMAT.md "Profile: predictive",
                               docs/profile-study.md) */
  WF_PROFILE_LOWDELAY = 2   /* quality-driven: one grid of step 2 * max_error
                               for every sample (levels and ranges unused),
                               space-time prediction from the previous
                               decoded frame and the frame's decoded
                               neighbours, context-modelled residuals
                               (FORMAT.md "Profile: low-delay") */
} WfProfile;

typedef enum WfRangeMode {
  /* Two-pass: ranges measured over the whole sequence before coding, as the
   * paper did (wf_encoder_set_sequence_ranges). */
  WF_RANGE_SEQUENCE = 0,
  /* Live, fixed up front: every node and axis spans [-range, +range]
   * displacement (range from the params, or 25% of the node's bounding box
   * extent on that axis when range <= 0). */
  WF_RANGE_FIXED = 1,
  /* Live, adapted: starts at [-range, +range] (range <= 0: 1/32 of the
   * scene's largest extent, for every node and axis); a frame whose samples
   * would clip widens the ranges and is coded again as an I-frame carrying
   * the new quantiser table, so no frame carries clipping error short of
   * the format's limits (FORMAT.md "Quantiser"). */
  WF_RANGE_ADAPTIVE = 2
} WfRangeMode;

typedef enum WfFrameType {
  WF_FRAME_I = 0,     /* displacements from the reference model */
  WF_FRAME_P = 1,     /* prediction error against the previous decoded frame */
  WF_FRAME_EMPTY = 2  /* nothing moved: the decoder repeats its state */
} WfFrameType;

typedef enum WfConcealment {
  WF_CONCEAL_REPEAT = 0,     /* repeat the last frame (the paper's replenishment) */
  WF_CONCEAL_EXTRAPOLATE = 1 /* continue the last frame-to-frame motion */
} WfConcealment;

#define WF_LEVELS_MIN 2u
#define WF_LEVELS_MAX 65536u

typedef struct WfEncoderParams {
  WfProfile profile;
  uint32_t levels;        /* quantiser levels per node and axis, WF_LEVELS_MIN..MAX; default 256 */
  uint32_t key_int;       /* I-frame every key_int frames; 0 = only the first frame */
  WfRangeMode range_mode; /* default WF_RANGE_SEQUENCE */
  float range;            /* for FIXED/ADAPTIVE: max |displacement| per axis; <= 0 = auto */
  /* WF_PROFILE_LOWDELAY: the largest |decoded - original| per sample, in
   * model units (plus the binary32 rounding of the output); 0 = auto,
   * 1/4096 of the model's largest bounding-box extent. 0 or
   * WF_MAX_ERROR_MIN .. WF_MAX_ERROR_MAX. Ignored by the other profiles. */
  float max_error;
} WfEncoderParams;

#define WF_MAX_ERROR_MIN 1e-30f
#define WF_MAX_ERROR_MAX 1e30f

/* Per-frame figures filled in by the encoder and the decoder. Bits are
 * attributed per axis from the adaptive models' probabilities (ideal code
 * lengths); header_bits + the sums equal 8 * the frame size up to the
 * arithmetic coder's termination (a few bits). */
typedef struct WfFrameInfo {
  WfFrameType type;
  uint32_t frame_number;   /* the 16-bit counter in the header, as coded */
  uint32_t nodes_coded;    /* nodes whose NodeMask bit is set */
  uint32_t samples[3];     /* coded (non-zero) samples per axis */
  double mask_bits[3];     /* VertexMask bits per axis */
  double value_bits[3];    /* sample bits per axis */
  uint32_t header_bits;    /* frame header, NodeMask and quantiser table */
  uint32_t clipped;        /* samples that fell outside the quantiser range */
  size_t bytes;            /* size of the coded frame */
  /* Slices (wf_encoder_set_max_slice_bytes): the frame's slice count (1 for
   * an unsliced frame, 0 for a lost one), the slices decoded (encoder: all),
   * and the vertices the decoder concealed instead of decoding. */
  uint32_t slices;
  uint32_t slices_received;
  uint32_t vertices_concealed;
  /* ADAPTIVE: times this frame was quantised again as an I-frame with wider
   * ranges because a first attempt clipped (0 otherwise). */
  uint32_t recoded;
} WfFrameInfo;

typedef struct WfEncoder WfEncoder;
typedef struct WfDecoder WfDecoder;

/* Paper defaults: profile paper, 256 levels, key_int 0, sequence ranges. */
void wf_encoder_params_default(WfEncoderParams *params);

/* Creates an encoder for a scene, which must outlive it. Allocates all that
 * coding ever needs; encoding allocates nothing. Returns NULL and sets
 * *status (if non-NULL) to WF_ERR_BAD_ARG or WF_ERR_NOMEM on failure. */
WfEncoder *wf_encoder_new(const WfScene *scene, const WfEncoderParams *params,
                          int *status);
/* NULL is a no-op. */
void wf_encoder_free(WfEncoder *enc);

/* Two-pass mode: measures per node and axis the displacement range
 * (max - min of frame - reference) over num_frames frames, as the paper did.
 * Required before the first frame in WF_RANGE_SEQUENCE mode. */
int wf_encoder_set_sequence_ranges(WfEncoder *enc, const float *frames,
                                   uint32_t num_frames);

/* Changes that can be made while coding; they take effect at the next
 * I-frame (levels) or at once (key_int). */
int wf_encoder_set_levels(WfEncoder *enc, uint32_t levels);
int wf_encoder_set_key_int(WfEncoder *enc, uint32_t key_int);
/* WF_PROFILE_LOWDELAY: a new max_error (as in WfEncoderParams); it takes
 * effect at the next I-frame (force one for at once). WF_ERR_BAD_ARG out of
 * range or for another profile. */
int wf_encoder_set_max_error(WfEncoder *enc, float max_error);
/* The next frame is coded as an I-frame. */
void wf_encoder_force_key(WfEncoder *enc);
/* Forgets the previous frame: the next frame is an I-frame numbered 0. */
void wf_encoder_reset(WfEncoder *enc);

/* Worst-case size of one coded frame, for the output buffer. It depends on
 * the slice setting: ask again after wf_encoder_set_max_slice_bytes. */
size_t wf_encoder_frame_bound(const WfEncoder *enc);

/* Slices (FORMAT.md "Slices"). With a limit of bytes > 0, every I and P
 * frame is coded as 1..WF_MAX_SLICES slices, each at most bytes long
 * (guaranteed), each covering a contiguous vertex range in node-table order
 * (whole nodes when they fit in one slice, vertex ranges of a larger node
 * otherwise) and decodable without the others: its own header, its own
 * range-coder restart and, in I-frames, the quantiser table of its nodes.
 * The coded frame is the slices concatenated (each carries its length);
 * EMPTY frames stay the 6-byte EMPTY frame. 0 (the default) codes single
 * frames exactly as without slicing. bytes is 0 or WF_SLICE_BYTES_MIN ..
 * WF_SLICE_BYTES_MAX, else WF_ERR_BAD_ARG; it applies from the next frame.
 * A frame that would need more than WF_MAX_SLICES slices fails with
 * WF_ERR_BUFFER_TOO_SMALL. */
#define WF_SLICE_HEADER_SIZE 19u
#define WF_SLICE_BYTES_MIN 128u
#define WF_SLICE_BYTES_MAX 65535u
#define WF_MAX_SLICES 65535u
int wf_encoder_set_max_slice_bytes(WfEncoder *enc, uint32_t bytes);

/* Codes one frame (3*num_vertices floats, all finite). Writes at most
 * wf_encoder_frame_bound() bytes. Returns WF_ERR_BAD_ARG for non-finite input,
 * WF_ERR_NO_REFERENCE in sequence mode without ranges,
 * WF_ERR_BUFFER_TOO_SMALL. info may be NULL. */
int wf_encoder_encode(WfEncoder *enc, const float *frame, uint8_t *out,
                      size_t capacity, size_t *written, WfFrameInfo *info);

/* The encoder's closed-loop reconstruction of the last frame coded: exactly
 * what a decoder that received every frame outputs. */
const float *wf_encoder_reconstruction(const WfEncoder *enc);

/* Samples clipped by the quantiser range since the encoder was created
 * (WfFrameInfo.clipped summed over every frame coded). A clipped sample
 * carries more error than the step allows: FIXED mode clips when the motion
 * exceeds its range (the automatic range, a quarter of the node's extent, is
 * too small for large motions), SEQUENCE mode when frames leave the measured
 * ranges. Tools and elements report a non-zero count. 0 for NULL. */
uint64_t wf_encoder_clipped(const WfEncoder *enc);

/* Creates a decoder for a scene, which must outlive it. */
WfDecoder *wf_decoder_new(const WfScene *scene, int *status);
void wf_decoder_free(WfDecoder *dec);

/* Decodes one coded frame into out (3*num_vertices floats). On any error the
 * decoder's state and out are left unchanged: a corrupt frame can be treated
 * as a lost one. Returns WF_ERR_CORRUPT, WF_ERR_VERSION, WF_ERR_MISMATCH (the
 * frame's model checksum differs) or WF_ERR_NO_REFERENCE (a P-frame before
 * any I-frame, or against a quantiser table the decoder never received).
 * Decoding allocates nothing. info may be NULL.
 *
 * A sliced frame may arrive with any subset of its slices, concatenated in
 * their order, none twice: the vertex ranges that are missing (or that a
 * P-frame slice cannot be decoded for, because the I-frame slice carrying
 * its nodes' table was lost) are concealed with the decoder's concealment
 * mode and the frame becomes the state (info->slices_received and
 * vertices_concealed say how much was decoded). Slices of different frames
 * mixed, out of order or overlapping are WF_ERR_CORRUPT; a P-frame none of
 * whose slices can be decoded is WF_ERR_NO_REFERENCE. data NULL with size 0
 * means that every slice was lost: the same as wf_decoder_lost with the
 * decoder's concealment mode. */
int wf_decoder_decode(WfDecoder *dec, const uint8_t *data, size_t size,
                      float *out, WfFrameInfo *info);

/* What wf_decoder_decode would return for this frame now, without
 * changing the decoder's state or writing any output (the frame is decoded
 * and thrown away). Whether a frame decodes depends on the quantiser tables
 * and the I-frame the decoder has, which wf_decoder_lost does not change:
 * a receiver can check a frame that follows a gap before it conceals the
 * gap, and leave its timeline alone when the frame is garbage. */
int wf_decoder_check(WfDecoder *dec, const uint8_t *data, size_t size);

/* How missing slices (and wf_decoder_decode(dec, NULL, 0, ...)) are
 * concealed; default WF_CONCEAL_REPEAT. WF_ERR_BAD_ARG on another value. */
int wf_decoder_set_concealment(WfDecoder *dec, WfConcealment mode);

/* Says that one frame was lost; writes the concealed frame to out and makes
 * it the state the next P-frame is applied to (drift until the next I-frame,
 * as in the paper). Before any frame it outputs the reference model. */
int wf_decoder_lost(WfDecoder *dec, WfConcealment mode, float *out);

/* Forgets all state: the decoder waits for an I-frame again. */
void wf_decoder_reset(WfDecoder *dec);

/* Reads the type and frame number from a coded frame's header without
 * decoding it (for depayloaders and analysers). */
int wf_frame_peek(const uint8_t *data, size_t size, WfFrameType *type,
                  uint32_t *frame_number);

/* The 16-bit model checksum a coded frame (or its first slice) carries
 * (the low 16 bits of wf_scene_checksum of the model it was coded for),
 * after the checks of wf_frame_peek; lets a receiver tell a frame of another
 * model without decoding it or touching its decoder. */
int wf_frame_model_tag(const uint8_t *data, size_t size, uint32_t *tag);

/* One slice of a coded frame, as wf_frame_slices finds it. */
typedef struct WfSlice {
  size_t offset, size;    /* bytes of the slice within the frame */
  WfFrameType type;       /* of the frame */
  uint32_t frame_number;  /* the 16-bit counter */
  uint32_t table_id;
  uint32_t index, count;  /* this slice's index among count slices */
  uint32_t first_vertex, num_vertices; /* vertex range covered */
  int sliced;             /* 0: an unsliced frame (index 0, count 1, the
                             whole frame; num_vertices 0 = every vertex) */
} WfSlice;

/* Splits a coded frame (or any in-order subset of its slices, as a decoder
 * accepts it) into its slices and checks their headers: one version and
 * profile, the same frame number, type, table id, model checksum and count,
 * strictly increasing indices, ascending non-overlapping vertex ranges,
 * lengths that add up exactly to size. An unsliced frame yields one entry
 * with sliced = 0. The bodies are not decoded. Writes at most max entries
 * (with out NULL it only counts) and the number found to *n.
 * WF_ERR_CORRUPT, WF_ERR_VERSION, WF_ERR_BUFFER_TOO_SMALL (more than max). */
int wf_frame_slices(const uint8_t *data, size_t size, WfSlice *out,
                    size_t max, size_t *n);

/* WF_PROFILE_LOWDELAY: as wf_encoder_set_max_error, but from the next frame
 * on without an I-frame: a P-frame then carries the new step (FORMAT.md
 * "Step change", a version-2 frame that decoders older than it reject with
 * WF_ERR_VERSION; nothing else in the stream changes). An EMPTY frame
 * (every sample within the new bound of the last output) keeps the old
 * step and the next coded frame carries the new one. A value whose step
 * equals the current one changes nothing. */
int wf_encoder_set_frame_max_error(WfEncoder *enc, float max_error);

/* Rate control for WF_PROFILE_LOWDELAY: a leaky bucket of params.buffer
 * seconds at the target rate chooses the error target of every frame
 * (wf_encoder_set_frame_max_error, so no I-frame is forced) and codes it.
 * The error stays within [min_error, max_error] (0: automatic; the lower
 * end is raised to the smallest error the profile's grid holds for the
 * model, so every frame keeps its bound |decoded - original| <=
 * wf_rate_error()); a target the content cannot reach within them (a
 * still scene, a ceiling set too low) is missed, never by dropping frames.
 * The encoder must outlive the controller, which owns its max_error from
 * then on; its key_int and force_key still decide the I-frames. */
#define WF_RATE_BITRATE_MIN 100.0 /* bit/s */
#define WF_RATE_BITRATE_MAX 1e10
#define WF_RATE_FPS_MAX 1000.0
#define WF_RATE_BUFFER_MIN 0.05 /* seconds */
#define WF_RATE_BUFFER_MAX 60.0

typedef struct WfRateParams {
  double bitrate;  /* target, bit/s, WF_RATE_BITRATE_MIN .. MAX */
  double fps;      /* frames per second, > 0, <= WF_RATE_FPS_MAX; default 30 */
  double buffer;   /* seconds of the target rate the bucket holds (the delay
                      it allows), WF_RATE_BUFFER_MIN .. MAX; default 1 */
  float min_error; /* bounds of the error target, model units: 0 or
                      WF_MAX_ERROR_MIN .. WF_MAX_ERROR_MAX, min <= max; */
  float max_error; /* 0 = the grid's smallest and the model's extent */
} WfRateParams;

typedef struct WfRateControl WfRateControl;

/* bitrate 0 (to be set), 30 fps, a buffer of 1 s, automatic bounds. */
void wf_rate_params_default(WfRateParams *params);
/* A controller for a low-delay encoder. NULL with *status WF_ERR_BAD_ARG
 * (NULL, another profile, a parameter out of range) or WF_ERR_NOMEM. */
WfRateControl *wf_rate_new(WfEncoder *enc, const WfRateParams *params, int *status);
/* NULL is a no-op. */
void wf_rate_free(WfRateControl *rc);
/* A new target, bit/s, from the next frame on (the bucket keeps its
 * fullness as a fraction). WF_ERR_BAD_ARG out of range. */
int wf_rate_set_bitrate(WfRateControl *rc, double bitrate);
/* Chooses the frame's error and codes it as wf_encoder_encode does (same
 * arguments, errors and bound). A frame with nothing to predict from (the
 * first, or the first after wf_encoder_reset) may be coded up to 7 times to
 * fit the bucket. On error the controller's state is unchanged. */
int wf_rate_encode(WfRateControl *rc, const float *frame, uint8_t *out, size_t capacity,
                   size_t *written, WfFrameInfo *info);
/* The error target of the last frame coded (its max_error), 0 before any. */
float wf_rate_error(const WfRateControl *rc);
/* The bucket's fullness as a fraction of its size (above 1 when a frame
 * could not be kept within it). */
double wf_rate_fullness(const WfRateControl *rc);

/* ---------------------------------------------------------------- metrics */

/* Accumulates the paper's frame PSNR, the Karni-Gotsman error and the max
 * absolute error over a sequence of (original, decoded) frame pairs given in
 * order. The paper's PMSE for one frame is the mean over the nodes that
 * changed (any vertex of the original moved since the previous original
 * frame; the first frame is compared with the reference) of the mean over
 * their changed vertices of the mean over x,y,z of the squared error,
 * divided by R^2; R is the largest |original - reference| over all samples
 * seen, so the summary's PSNR uses the R of the whole sequence. Frames where
 * nothing changed have no PSNR and are not averaged. PSNR is capped at
 * WF_PSNR_MAX when the error is zero. */
#define WF_PSNR_MAX 100.0

typedef struct WfMetrics WfMetrics;

typedef struct WfMetricsFrame {
  int has_psnr;      /* 0 when nothing changed in this frame */
  double psnr_db;    /* with R as seen so far */
  double pmse_raw;   /* PMSE * R^2 (does not depend on R) */
  double max_abs_error;
} WfMetricsFrame;

typedef struct WfMetricsSummary {
  uint32_t frames;
  uint32_t psnr_frames;   /* frames that had a PSNR */
  double peak;            /* R */
  double mean_psnr_db;    /* mean of the per-frame PSNR */
  double kg_error;        /* 100 * ||A - A'||_F / ||A - E(A)||_F, E(A) the per-frame centroid */
  double max_abs_error;
  double rms_error;       /* sqrt(mean squared error over all samples) */
} WfMetricsSummary;

/* max_frames bounds the frames the accumulator can hold (it keeps a few
 * doubles per frame and node). */
WfMetrics *wf_metrics_new(const WfScene *scene, uint32_t max_frames);
void wf_metrics_free(WfMetrics *m);
void wf_metrics_reset(WfMetrics *m);
/* Adds the next frame pair. Returns WF_ERR_BUFFER_TOO_SMALL past max_frames.
 * frame may be NULL. */
int wf_metrics_add(WfMetrics *m, const float *original, const float *decoded,
                   WfMetricsFrame *frame);
void wf_metrics_summary(const WfMetrics *m, WfMetricsSummary *out);
/* Mean PSNR of node n alone (same formula, restricted to the node), over
 * the frames where the node changed. NAN (test with isnan) when the node
 * never changed or n is out of range; any other value, negative ones
 * included, is a mean PSNR (below 0 dB when the errors exceed R). */
double wf_metrics_node_psnr(const WfMetrics *m, uint32_t node);
/* The nodes that changed, by the rule above, in some of the num_frames
 * original frames (3 * scene->num_vertices floats each, frame 0 compared
 * with the reference): moves[n] = 1 for those, 0 for the others
 * (scene->num_nodes bytes). They are the nodes wf_metrics_node_psnr gives a
 * value for once these originals were added, decided from the originals
 * alone. Returns how many nodes changed, or WF_ERR_BAD_ARG. */
int wf_metrics_changed_nodes(const WfScene *scene, const float *frames, uint32_t num_frames,
                             uint8_t *moves);

/* ------------------------------------------------------- frame container */

/* The "WFC" file of wfcodec: model + length-prefixed frames (FORMAT.md).
 * Header: magic, version, frame rate, model. */
#define WF_CONTAINER_MAGIC "WFC1"

/* Writes the container header into out; *written gets its size. */
int wf_container_write_header(const WfScene *scene, double fps, uint8_t *out,
                              size_t capacity, size_t *written);
size_t wf_container_header_size(const WfScene *scene);
/* Parses the header of a container held in data; on success *scene is a new
 * scene, *fps the frame rate and *header_size the bytes consumed. */
int wf_container_read_header(const uint8_t *data, size_t size, WfScene **scene,
                             double *fps, size_t *header_size);
/* Frame record: u32 little-endian length, then the coded frame. Returns the
 * bytes of the record at data (length + 4) in *record_size and points
 * *frame and *frame_size at the coded frame. WF_ERR_CORRUPT when truncated. */
int wf_container_next_frame(const uint8_t *data, size_t size,
                            const uint8_t **frame, size_t *frame_size,
                            size_t *record_size);

/* Bytes of a record's start that wf_container_record_info needs at most: the
 * u32 length and a slice header (WF_SLICE_HEADER_SIZE). */
#define WF_CONTAINER_RECORD_PEEK 23u

/* What a reader needs to index a record without reading all of it. */
typedef struct WfContainerRecord {
  uint32_t frame_size; /* bytes of the coded frame (the record is 4 more) */
  WfFrameType type;    /* I, P or EMPTY; a sliced frame: its frame type */
  WfProfile profile;   /* from the frame header */
} WfContainerRecord;

/* Reads the record starting at data: `size` bytes are available there and
 * `left` bytes remain in the file from data on (left >= size). size must be
 * at least min(left, WF_CONTAINER_RECORD_PEEK). WF_ERR_CORRUPT for a length
 * of 0 or beyond `left`, or a frame header that is not one; WF_ERR_VERSION
 * for an unknown frame version/profile; WF_ERR_BUFFER_TOO_SMALL when size is
 * below what is needed. */
int wf_container_record_info(const uint8_t *data, size_t size, uint64_t left,
                             WfContainerRecord *rec);

/* The seek rule of the container (FORMAT.md "Container"): the record to
 * start decoding at to show frame `target`, i.e. the last I-frame at or
 * before it. is_key[i] is nonzero for the I-frames among `count` records
 * (record i is frame i). A target past the end is the last frame. Returns
 * `count` when no I-frame precedes the target (nothing decodable). */
size_t wf_container_seek_record(const uint8_t *is_key, size_t count,
                                size_t target);

/* ------------------------------------------------------ synthetic sources */

typedef enum WfPattern {
  WF_PATTERN_TALKING_HEAD = 0, /* the paper's "Telly"-like head, 8 nodes */
  WF_PATTERN_CLOTH = 1,        /* a waving cloth grid */
  WF_PATTERN_SPHERE = 2        /* a pulsing sphere */
} WfPattern;

typedef struct WfSynth WfSynth;

/* The talking head's length: 190 frames at 30 Hz, and 764 when extended by
 * its mirror image as the paper did (190 forward, then backward, ...).
 * Frame k at 30 Hz shows frame j of the 190, j = k mod 378 folded as
 * j > 189 ? 378 - j : j (back and forth sharing the end frames; the first
 * 764 frames are the "extended" sequence, docs/talking-head.md). */
#define WF_TALKING_HEAD_FRAMES 190u
#define WF_TALKING_HEAD_EXTENDED 764u
/* The mouth starts to open only at multiples of this interval (seconds from
 * frame 0), forward, backward and in every loop, so that the openings line
 * up with `audiotestsrc wave=ticks tick-interval=300000000`. Not every
 * multiple is an onset (silence at the ends, syllables of two slots); the
 * seed varies amplitude, shape and length, never the grid. */
#define WF_SYNTH_SYLLABLE_INTERVAL 0.3

/* Creates a pattern. size is the approximate vertex count for cloth and
 * sphere (0 = a default of a few thousand; up to WF_MAX_VERTICES) and is
 * ignored by the talking head (~800 vertices). seed makes the motion
 * deterministic. fps is the frame rate the motion is sampled at. */
WfSynth *wf_synth_new(WfPattern pattern, uint32_t size, uint32_t seed,
                      double fps, int *status);
void wf_synth_free(WfSynth *s);
/* The scene (reference model); owned by the synth. */
const WfScene *wf_synth_scene(const WfSynth *s);
/* Writes frame k (3*num_vertices floats). Frames are a pure function of
 * (pattern, size, seed, fps, k); the talking head repeats its mirrored
 * extension with period 2*190-2 frames beyond 764. */
void wf_synth_frame(const WfSynth *s, uint64_t k, float *frame);
/* Talking head only: the instants (seconds from frame 0) at which the mouth
 * starts to open, for lip-sync checks against audio ticks. Writes at most
 * max entries (ascending, each a multiple of WF_SYNTH_SYLLABLE_INTERVAL up
 * to rounding) and returns how many lie in [0, duration). 0 for the other
 * patterns. */
uint32_t wf_synth_mouth_openings(const WfSynth *s, double duration,
                                 double *times, uint32_t max);

/* ------------------------------------------------------ packet-loss model */

/* The 2-state Gilbert(-Elliott) model with Linux netem "loss gemodel p r 1-h
 * 1-k" semantics: transition first, then loss with the probability of the
 * state before the transition. Deterministic from its seed. */
typedef struct WfGilbert {
  double p;           /* good -> bad */
  double r;           /* bad -> good */
  double loss_bad;    /* 1-h */
  double loss_good;   /* 1-k */
  uint64_t rng[4];    /* xoshiro256** state */
  int bad;            /* current state */
} WfGilbert;

void wf_gilbert_init(WfGilbert *g, double p, double r, double loss_bad,
                     double loss_good, uint64_t seed);
/* p and r from a loss rate L in [0,1) and mean burst length b >= 1, with
 * 1-h = 1 and 1-k = 0: r = 1/b, p = L r / (1 - L). */
int wf_gilbert_from_rate(double loss_rate, double burst_length, double *p,
                         double *r);
/* 1 when the next packet is lost. Draws two uniforms per call whatever the
 * state. With the same seed, r and loss probabilities, the losses for a
 * larger p include those for a smaller p whenever p + r <= 1. */
int wf_gilbert_next(WfGilbert *g);

/* The paper's "cumulative" loss patterns (its footnote 1): adds losses to
 * pattern (n entries, 0 = kept, 1 = lost) until exactly round(target_rate*n)
 * are lost, keeping every loss already there. The new losses come in bursts
 * of mean burst_length (>= 1) from a Gilbert chain seeded with seed. *lost
 * (may be NULL) gets the final count. WF_ERR_BAD_ARG on entries other than
 * 0/1, a rate outside [0,1] or one below the pattern's own. */
int wf_gilbert_cumulative(uint8_t *pattern, size_t n, double target_rate,
                          double burst_length, uint64_t seed, size_t *lost);

/* ------------------------------------------------------- RTP payload format */

/* Byte-level packing and parsing of the RTP payload format of
 * docs/rtp-payload.md, without the RTP fixed header (the elements add it).
 * Everything here treats its input as untrusted: every length, count and
 * index is checked, and a packet that is not exactly what its header says is
 * WF_ERR_CORRUPT. */
#define WF_RTP_ENCODING_NAME "X-WIREFRAME"
#define WF_RTP_CLOCK_RATE 90000u
#define WF_RTP_VERSION 1u
/* Largest frame or config a receiver reassembles, and most pieces of one. */
#define WF_RTP_MAX_UNIT (1u << 25)
#define WF_RTP_MAX_PIECES 65535u
/* Bytes before the data of each packet type, and per empty-run entry. */
#define WF_RTP_FRAME_HEADER 4u
#define WF_RTP_FRAGMENT_HEADER 12u
#define WF_RTP_SLICE_HEADER 16u
#define WF_RTP_RUN_HEADER 6u
#define WF_RTP_RUN_ENTRY_HEADER 6u
#define WF_RTP_CONFIG_HEADER 16u
/* Fixed part of a config record, before the model. */
#define WF_RTP_CONFIG_RECORD_HEADER 16u

typedef enum WfRtpType {
  WF_RTP_FRAME = 0,     /* one whole coded frame */
  WF_RTP_FRAGMENT = 1,  /* a byte range of a frame: useless alone */
  WF_RTP_SLICE = 2,     /* one or more consecutive whole slices of a sliced
                           frame (wf_encoder_set_max_slice_bytes): usable
                           without the frame's other packets */
  WF_RTP_EMPTY_RUN = 3, /* a group of consecutive empty frames */
  WF_RTP_CONFIG = 4     /* a piece of the config record (the scene model) */
} WfRtpType;

/* A parsed payload header. Fields a type does not carry are 0. */
typedef struct WfRtpHeader {
  WfRtpType type;
  unsigned key;          /* K: the frame is an I-frame (FRAME, FRAGMENT, SLICE) */
  uint8_t config_tag;    /* low 8 bits of the model's wf_scene_checksum */
  uint16_t number;       /* frame number (first of the run for EMPTY_RUN) */
  uint16_t index, count; /* piece index and count (FRAGMENT, CONFIG); SLICE:
                            index of the packet's first slice and the frame's
                            slice count; EMPTY_RUN: count = frames in the
                            packet */
  uint32_t total;        /* FRAGMENT, CONFIG: size of the whole unit */
  uint32_t crc;          /* CONFIG: wf_scene_checksum of the model */
  uint32_t first_vertex; /* SLICE: first vertex covered by the packet */
  uint32_t num_vertices; /* SLICE: vertices covered by the packet */
} WfRtpHeader;

/* Bytes of the header of a packet type (0 for an unknown type). */
size_t wf_rtp_header_size(WfRtpType type);

/* Writes the header of h (fields checked as the parser does, except the
 * payload length) into out. WF_ERR_BAD_ARG on an inconsistent header,
 * WF_ERR_BUFFER_TOO_SMALL when capacity is short. */
int wf_rtp_header_write(const WfRtpHeader *h, uint8_t *out, size_t capacity,
                        size_t *written);

/* Parses and validates a whole RTP payload: version, type, reserved bits,
 * counts and indices, and that the bytes after the header are exactly what
 * the header announces (FRAGMENT and CONFIG: the piece length given by
 * wf_rtp_piece_range; EMPTY_RUN: count well-formed entries and nothing
 * after; FRAME and SLICE: at least one byte). *header_size gets where the
 * data starts. WF_ERR_VERSION for another version, else WF_ERR_CORRUPT. */
int wf_rtp_header_parse(const uint8_t *payload, size_t size, WfRtpHeader *h,
                        size_t *header_size);

/* Splitting a unit (frame or config) of total bytes into pieces of at most
 * max_piece bytes: count = ceil(total / max_piece) pieces; pieces 0..count-2
 * have ceil(total / count) bytes, the last one the rest (never empty).
 * WF_ERR_BAD_ARG when total is 0 or above WF_RTP_MAX_UNIT, max_piece is 0,
 * or more than WF_RTP_MAX_PIECES pieces would be needed. */
int wf_rtp_piece_count(size_t total, size_t max_piece, uint32_t *count);
/* Offset and length of piece index of count for a unit of total bytes.
 * WF_ERR_CORRUPT when the triple is impossible (index >= count, a piece
 * would be empty, total above WF_RTP_MAX_UNIT). */
int wf_rtp_piece_range(uint32_t total, uint32_t count, uint32_t index,
                       uint32_t *offset, uint32_t *length);

/* EMPTY_RUN entries: u32 timestamp offset (90 kHz ticks after the packet's
 * RTP timestamp, 0 for the first, strictly increasing), u16 length, frame.
 * wf_rtp_run_entry_write appends one at out; wf_rtp_run_entry_next reads
 * the entry at *pos of a payload already checked by wf_rtp_header_parse and
 * advances *pos (WF_ERR_CORRUPT past the end). */
int wf_rtp_run_entry_write(uint32_t ts_offset, const uint8_t *frame,
                           size_t frame_size, uint8_t *out, size_t capacity,
                           size_t *written);
int wf_rtp_run_entry_next(const uint8_t *payload, size_t size, size_t *pos,
                          uint32_t *ts_offset, const uint8_t **frame,
                          size_t *frame_size);

/* The config record: what a receiver needs besides the frames. */
typedef struct WfRtpConfig {
  WfProfile profile;     /* the coding profile of the stream (informational:
                            every frame names its own); an unknown value is
                            WF_ERR_VERSION when parsed */
  WfRangeMode range_mode;
  uint32_t levels;
  uint32_t fps_n, fps_d; /* frame rate, both > 0 and <= INT32_MAX */
} WfRtpConfig;

/* Exact size of the record for a scene, and the writer (model serialised
 * with wf_scene_serialize after the fixed part). */
size_t wf_rtp_config_size(const WfScene *scene);
int wf_rtp_config_write(const WfScene *scene, const WfRtpConfig *cfg,
                        uint8_t *out, size_t capacity, size_t *written);
/* Parses a record; on success *scene owns a new scene. WF_ERR_CORRUPT,
 * WF_ERR_VERSION, WF_ERR_NOMEM; nothing leaks on failure. */
int wf_rtp_config_parse(const uint8_t *data, size_t size, WfRtpConfig *cfg,
                        WfScene **scene);

/* Reassembly of one FRAGMENT or CONFIG unit at a time. Allocated once; the
 * buffer grows (up to max_size) only when a unit larger than any before
 * arrives. */
typedef struct WfRtpAssembler WfRtpAssembler;

/* What the assembler knew of a unit it dropped. */
typedef struct WfRtpUnit {
  uint32_t unit_id;
  WfRtpHeader header;  /* of the unit's first packet (index aside) */
  uint32_t received;   /* pieces that arrived */
} WfRtpUnit;

typedef enum WfRtpAddResult {
  WF_RTP_INCOMPLETE = 0, /* stored; the unit still misses pieces */
  WF_RTP_COMPLETE = 1,   /* the unit is whole: wf_rtp_assembler_data */
  WF_RTP_DUPLICATE = 2   /* this piece (or the completed unit) was seen */
} WfRtpAddResult;

/* max_size <= WF_RTP_MAX_UNIT. NULL with *status set on failure. */
WfRtpAssembler *wf_rtp_assembler_new(uint32_t max_size, int *status);
void wf_rtp_assembler_free(WfRtpAssembler *a);
/* Forgets the unit in progress and the last completed one. */
void wf_rtp_assembler_reset(WfRtpAssembler *a);

/* Adds one parsed FRAGMENT or CONFIG packet (data: the bytes after the
 * header). unit_id tells units apart (the RTP timestamp). A packet of
 * another unit than the one in progress drops that one first: *dropped (may
 * be NULL) then describes it and *has_dropped is set to 1. Returns a
 * WfRtpAddResult, or WF_ERR_CORRUPT for a packet that contradicts the unit
 * of its id (other type, count, total, key, tag or crc), WF_ERR_BAD_ARG,
 * WF_ERR_BUFFER_TOO_SMALL (total above max_size), WF_ERR_NOMEM; on error
 * the unit in progress is kept. */
int wf_rtp_assembler_add(WfRtpAssembler *a, uint32_t unit_id,
                         const WfRtpHeader *h, const uint8_t *data,
                         size_t size, WfRtpUnit *dropped, int *has_dropped);
/* Drops the unit in progress; returns 1 and describes it in *unit (may be
 * NULL) if there was one, else 0. */
int wf_rtp_assembler_drop(WfRtpAssembler *a, WfRtpUnit *unit);
/* 1 and *unit when a unit is in progress, else 0. */
int wf_rtp_assembler_pending(const WfRtpAssembler *a, WfRtpUnit *unit);
/* The unit completed by the last add (valid until the next add or reset),
 * or NULL. */
const uint8_t *wf_rtp_assembler_data(const WfRtpAssembler *a, size_t *size);

/* Reassembly of sliced frames from SLICE packets, one frame at a time, its
 * packets in any order. A SLICE packet carries whole consecutive slices of
 * one frame; the frame ends when all its slices are in (complete: the coded
 * frame, bit-exact) or when the caller ends it because a packet of a later
 * frame arrived (wf_rtp_slices_finish): the slices that arrived then form a
 * partial frame, concatenated in index order as wf_decoder_decode accepts
 * it, which conceals the vertex ranges of the missing ones. Allocated once;
 * the buffers grow (up to max_size bytes of slices per frame) only when a
 * frame or packet larger than any before arrives. */
typedef struct WfRtpSliceAssembler WfRtpSliceAssembler;

/* A frame the slice assembler completed or ended. */
typedef struct WfRtpSliceFrame {
  uint32_t unit_id;
  WfRtpHeader header;  /* of the frame's first packet that arrived */
  uint32_t count;      /* slices of the frame */
  uint32_t received;   /* slices that arrived */
  uint32_t vertices;   /* vertices those slices cover */
} WfRtpSliceFrame;

/* max_size <= WF_RTP_MAX_UNIT. NULL with *status set on failure. */
WfRtpSliceAssembler *wf_rtp_slices_new(uint32_t max_size, int *status);
void wf_rtp_slices_free(WfRtpSliceAssembler *a);
/* Forgets the frame in progress and the last one completed or ended. */
void wf_rtp_slices_reset(WfRtpSliceAssembler *a);

/* Adds one parsed SLICE packet (data: the bytes after the header). The data
 * must be exactly what h announces: 1 or more whole slices of one frame
 * (wf_frame_slices), consecutive from index h->index, each naming h->count
 * slices, frame number (low 16 bits) h->number, an I-frame iff h->key,
 * covering the contiguous vertex range [h->first_vertex, h->first_vertex +
 * h->num_vertices). unit_id tells frames apart (the RTP timestamp): a
 * frame of another unit_id in progress must be ended first.
 * Returns WF_RTP_INCOMPLETE, WF_RTP_COMPLETE (every slice is in:
 * wf_rtp_slices_data gives the coded frame and *done, if non-NULL, describes
 * it), WF_RTP_DUPLICATE (these slices were stored already, or the packet
 * belongs to the frame completed or ended last), or on error, with nothing
 * changed: WF_ERR_CORRUPT (data other than announced, a packet that
 * contradicts its frame's other packets: tag, key, number, count, or slices
 * overlapping stored ones; also when the last slice completes a frame
 * whose slices do not hold together as one frame: it is then ended with no
 * data), WF_ERR_VERSION, WF_ERR_BAD_ARG (NULL, another unit in progress), WF_ERR_BUFFER_TOO_SMALL (the frame's slices would
 * exceed max_size), WF_ERR_NOMEM. */
int wf_rtp_slices_add(WfRtpSliceAssembler *a, uint32_t unit_id,
                      const WfRtpHeader *h, const uint8_t *data, size_t size,
                      WfRtpSliceFrame *done);
/* 1 and *frame (may be NULL) when a frame is in progress, else 0. */
int wf_rtp_slices_pending(const WfRtpSliceAssembler *a, WfRtpSliceFrame *frame);
/* Ends the frame in progress. Returns 0 when there was none; else 1 with
 * *frame (may be NULL) describing it and wf_rtp_slices_data giving the
 * partial frame, or WF_ERR_CORRUPT (*frame still filled, no data) when the
 * slices that arrived do not form a valid subset of one frame (packets
 * that agree in their headers but not in the slices' own, e.g. the table
 * id or model checksum). */
int wf_rtp_slices_finish(WfRtpSliceAssembler *a, WfRtpSliceFrame *frame);
/* The frame completed by the last add or ended by the last finish (valid
 * until the next add, finish or reset), or NULL. */
const uint8_t *wf_rtp_slices_data(const WfRtpSliceAssembler *a, size_t *size);

/* ------------------------------------------------------------ RTP receiver */

/* The receive side of the payload format in one object: it takes RTP
 * packets (payload, RTP timestamp, SSRC and the caller's arrival timestamp)
 * and loss notices and reports, through a callback, the configs, frames,
 * losses and key-unit needs they imply. It owns reassembly (fragments,
 * slices, empty runs, config), the end of a unit (a packet of a later
 * frame, a loss notice more than half a frame later, the end of the
 * stream), duplicates and late packets, joining mid-stream (nothing before
 * the model and an I-frame), frames of another model (the 16-bit model
 * checksum of each frame against the config: counted as foreign, not
 * output, never fatal; an in-band config of another model without a
 * restart is held and used from the first frame of its model on, so a
 * forged one does not stop the stream) and sender restarts (a new SSRC
 * or an RTP timestamp jump either way larger than the restart threshold,
 * confirmed by a second packet: followed from the new stream's first
 * I-frame, its config taken at once).
 *
 * Loss is reported by the frame counter: each FRAME event says how many
 * frames were lost just before it (16-bit counter gap), except the first
 * frame of a new stream (restart = 1). Frames lost at the end of the stream
 * (loss notices after the last frame) come as one LOST event from
 * wf_rtp_receiver_finish. Timestamps are the caller's (nanoseconds, e.g.
 * the jitterbuffer's PTS), passed through: a frame carries the timestamp of
 * its first packet that arrived. */

#define WF_RTP_TS_NONE UINT64_MAX
/* Default restart threshold: an RTP timestamp jump of more than 3 s. */
#define WF_RTP_RESTART_TICKS_DEFAULT (3u * WF_RTP_CLOCK_RATE)
/* Default limit on an empty run's entries: rtpwfpay's largest max-empty-run. */
#define WF_RTP_MAX_RUN_DEFAULT 64u

typedef struct WfRtpReceiver WfRtpReceiver;

typedef enum WfRtpEventType {
  WF_RTP_EVENT_CONFIG = 1,   /* a new config record (not a repeat) */
  WF_RTP_EVENT_FRAME = 2,    /* a coded frame, checked against the model */
  WF_RTP_EVENT_LOST = 3,     /* frames lost at the end of the stream */
  WF_RTP_EVENT_NEED_KEY = 4  /* waiting for a config or an I-frame: ask the
                                sender for a key unit (rate limit it) */
} WfRtpEventType;

typedef struct WfRtpEvent {
  WfRtpEventType type;
  const uint8_t *data;     /* CONFIG: the record; FRAME: the coded frame;
                              valid during the callback only */
  size_t size;
  uint64_t ts;             /* FRAME: timestamp of its first packet that
                              arrived (+ the entry's offset in an empty run);
                              LOST: where the lost frames start; NEED_KEY:
                              the packet's; WF_RTP_TS_NONE if unknown */
  uint32_t rtptime;        /* FRAME: its RTP timestamp */
  uint32_t run_offset;     /* FRAME of an empty run: ticks after the
                              packet's RTP timestamp (0 otherwise) */
  uint32_t number;         /* FRAME: the 16-bit frame counter */
  uint32_t lost;           /* FRAME: frames lost just before it; LOST: the
                              frames lost */
  int key;                 /* FRAME: an I-frame */
  int partial;             /* FRAME: a sliced frame missing slices */
  int discont;             /* FRAME: something was lost or dropped before */
  int restart;             /* FRAME: the first of a new stream (first frame,
                              sender restart, new model): its counter does
                              not continue the previous one */
  uint32_t crc;            /* CONFIG: wf_scene_checksum of its model */
  const WfScene *scene;    /* CONFIG: the parsed model (callback only) */
  WfRtpConfig config;      /* CONFIG: the parsed fixed part */
} WfRtpEvent;

typedef void (*WfRtpEventFunc)(const WfRtpEvent *ev, void *user);

typedef struct WfRtpReceiverStats {
  uint64_t packets;        /* packets given */
  uint64_t frames;         /* FRAME events */
  uint64_t frames_lost;    /* frames that never came out after the first
                              output: counter gaps + LOST events */
  uint64_t fragments_lost; /* missing pieces of fragmented frames dropped */
  uint64_t partial_frames; /* sliced frames output with slices missing */
  uint64_t slices_lost;    /* their missing slices */
  uint64_t configs;        /* config records completed (repeats included) */
  uint64_t bad_packets;    /* unparsable or inconsistent packets */
  uint64_t duplicates;     /* packets or frames seen already */
  uint64_t late;           /* frames older than the last one output */
  uint64_t skipped;        /* frame packets dropped while joining */
  uint64_t foreign;        /* frames whose model checksum is not the config's */
  uint64_t restarts;       /* sender restarts followed */
  uint64_t lost_notices;   /* wf_rtp_receiver_lost calls */
  uint64_t key_needed;     /* NEED_KEY events */
  uint64_t configs_held;   /* configs of another model held until a frame of
                              that model comes (not a restart) */
  uint64_t runs_refused;   /* empty runs above the run limit (bad packets) */
} WfRtpReceiverStats;

/* Creates a receiver; units (frames, configs) larger than max_unit
 * (<= WF_RTP_MAX_UNIT) are refused as bad packets. cb gets every event, on
 * the caller's thread, from within the call that caused it. NULL with
 * *status WF_ERR_BAD_ARG or WF_ERR_NOMEM. */
WfRtpReceiver *wf_rtp_receiver_new(uint32_t max_unit, WfRtpEventFunc cb,
                                   void *user, int *status);
/* NULL is a no-op. */
void wf_rtp_receiver_free(WfRtpReceiver *rx);
/* Forgets the stream (as after a flush): the config stays, the receiver
 * waits for an I-frame again. Statistics are kept. */
void wf_rtp_receiver_reset(WfRtpReceiver *rx);
/* Sets the restart threshold in RTP ticks (>= one frame: 3000 at 30 fps;
 * default WF_RTP_RESTART_TICKS_DEFAULT); WF_ERR_BAD_ARG below 1 or above
 * 2^30. */
int wf_rtp_receiver_set_restart_ticks(WfRtpReceiver *rx, uint32_t ticks);
/* Sets the largest empty run taken (entries; default WF_RTP_MAX_RUN_DEFAULT):
 * a run with more entries, or whose last entry is further after its packet
 * than the restart threshold and than entries x the frame interval, is
 * refused whole (runs_refused, bad_packets,
 * WF_ERR_CORRUPT) before any of its frames goes out. WF_ERR_BAD_ARG below 1
 * or above 65535. */
int wf_rtp_receiver_set_max_run(WfRtpReceiver *rx, uint32_t entries);
/* Takes a config record known out of band (caps, SDP); with check_crc the
 * model's checksum must be crc. Returns WF_OK (also for a repeat: no
 * event), WF_ERR_CORRUPT, WF_ERR_VERSION, WF_ERR_MISMATCH, WF_ERR_NOMEM. */
int wf_rtp_receiver_set_config(WfRtpReceiver *rx, const uint8_t *record,
                               size_t size, uint32_t crc, int check_crc);
/* Takes one RTP packet's payload. discont: the caller saw a sequence gap.
 * Returns WF_OK, or the reason the packet was refused (counted in
 * bad_packets): WF_ERR_CORRUPT, WF_ERR_VERSION, WF_ERR_MISMATCH (a config
 * whose model has another checksum), WF_ERR_BUFFER_TOO_SMALL (a unit above
 * max_unit), WF_ERR_NOMEM. */
int wf_rtp_receiver_packet(WfRtpReceiver *rx, uint32_t ssrc, uint32_t rtptime,
                           uint64_t ts, int discont, const uint8_t *payload,
                           size_t size);
/* Says that packets at ts (caller's time, e.g. a jitterbuffer lost event)
 * for duration (WF_RTP_TS_NONE: unknown) were lost. Once frames are being
 * output this also reports NEED_KEY (the loss means drift until the next
 * I-frame; ask for it while the loss lasts). */
void wf_rtp_receiver_lost(WfRtpReceiver *rx, uint64_t ts, uint64_t duration);
/* End of stream: ends the frame in progress and reports frames lost after
 * the last one output (LOST). The receiver can go on afterwards. */
void wf_rtp_receiver_finish(WfRtpReceiver *rx);
/* The frame duration in ns of the config in use (0 without a config). */
uint64_t wf_rtp_receiver_frame_duration(const WfRtpReceiver *rx);
void wf_rtp_receiver_stats(const WfRtpReceiver *rx, WfRtpReceiverStats *stats);

#ifdef __cplusplus
}
#endif

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility pop
#endif

#endif /* WIREFRAME_H */
