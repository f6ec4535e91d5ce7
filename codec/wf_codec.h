/*
 * gst-wireframe codec core, part of <wireframe.h>: status codes, the scene
 * model, frame coding and rate control, metrics and the frame container.
 * Include <wireframe.h>.
 */
#ifndef WF_CODEC_H
#define WF_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "wfversion.h"

/* Exports. The shared library (libwireframe-1.0) is built with
 * -fvisibility=hidden: everything declared in the public headers, between
 * each one's push and its matching pop, is its public ABI, and nothing
 * else is. WF_API marks a single declaration the same way where a pragma
 * does not reach. */
#if defined(__GNUC__) || defined(__clang__)
#define WF_API __attribute__((visibility("default")))
#else
#define WF_API
#endif

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility push(default)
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
  /* -8 was a file error: file I/O is meshio's (WF_MESHIO_ERR_IO) */
  WF_ERR_FORMAT = -9,       /* data is not in the format it claims to be (the
                                   container's magic; meshio's files too) */
  WF_ERR_UNSUPPORTED = -10, /* a valid request this build cannot serve */
  WF_ERR_LIMIT = -11        /* valid input beyond a receiver limit (WfLimits) */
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
#define WF_MAX_VERTICES (1u << 22)     /* per scene, summed over nodes */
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
                      const float *positions, uint32_t num_faces, const uint32_t *face_start,
                      const uint32_t *face_index);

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
int wf_scene_serialize(const WfScene *scene, uint8_t *out, size_t capacity, size_t *written);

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
  uint32_t max_vertices;     /* vertices of a model, summed over nodes */
  uint32_t max_face_indices; /* face indices of a model */
  uint32_t max_model_bytes;  /* bytes of a serialised model */
  uint32_t max_fps;          /* frames per second (fps_n / fps_d <= this) */
  uint32_t max_gap_ms;       /* longest run of lost frames concealed, in ms
                                 of stream time; longer gaps restart the
                                 timeline instead of being filled */
  uint32_t max_vertex_rate;  /* vertices decoded per second: model vertices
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
int wf_limits_check_rate(const WfLimits *limits, uint32_t fps_n, uint32_t fps_d);

/* WF_OK when num_vertices at fps_n / fps_d stays within
 * limits->max_vertex_rate (and the rate within max_fps), WF_ERR_LIMIT
 * otherwise, WF_ERR_BAD_ARG for a zero rate. */
int wf_limits_check_load(const WfLimits *limits, uint32_t num_vertices, uint32_t fps_n,
                         uint32_t fps_d);

/* The most lost frames one gap may be filled with at fps_n / fps_d:
 * floor(max_gap_ms * fps / 1000), at least 1; 0 for a bad rate. Bounded by
 * max_gap_ms * max_fps / 1000 for a rate that passed wf_limits_check_rate. */
uint64_t wf_limits_gap_frames(const WfLimits *limits, uint32_t fps_n, uint32_t fps_d);

/* wf_scene_parse with receiver limits (NULL: the format's only): the size
 * against max_model_bytes before reading, the declared vertex and face
 * index counts against max_vertices and max_face_indices before anything
 * of their size is allocated or decoded. WF_ERR_LIMIT for a valid-looking
 * model beyond the limits, else as wf_scene_parse. */
int wf_scene_parse_limited(const uint8_t *data, size_t size, const WfLimits *limits,
                           WfScene **out);

/* CRC-32 (IEEE) of the serialised model (what wf_scene_serialize writes,
 * whatever version the scene was parsed from); 0 when out of memory. Every
 * coded frame carries its low 16 bits so that a decoder can tell a frame of
 * another model. */
uint32_t wf_scene_checksum(const WfScene *scene);

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of a byte range. */
uint32_t wf_crc32(uint32_t crc, const uint8_t *data, size_t size);

/* ----------------------------------------------------------- frame coding */

typedef enum WfProfile {
  WF_PROFILE_PAPER = 0,      /* exactly the paper's scheme (FORMAT.md) */
  WF_PROFILE_PREDICTIVE = 1, /* the paper's signal, quantiser and error bound;
                               the symbols coded with the node's decoded face
                               neighbours: 0.55-0.9 of the paper's size
                               (FORMAT.md "Profile: predictive",
                               docs/profile-study.md) */
  WF_PROFILE_LOWDELAY = 2,   /* quality-driven: one grid of step 1.6 * max_error
                               for every sample (levels and ranges unused),
                               space-time prediction from the previous
                               decoded frame and the frame's decoded
                               neighbours, context-modelled residuals
                               (FORMAT.md "Profile: low-delay") */
  WF_PROFILE_SEGMENT = 3     /* the segment mode (FORMAT.md "Segment mode"):
                               coded by WfSegmentEncoder, not WfEncoder (whose
                               wf_encoder_new refuses it); named by the RTP
                               config record and the caps */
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
  WF_FRAME_I = 0,    /* displacements from the reference model */
  WF_FRAME_P = 1,    /* prediction error against the previous decoded frame */
  WF_FRAME_EMPTY = 2 /* nothing moved: the decoder repeats its state */
} WfFrameType;

typedef enum WfConcealment {
  WF_CONCEAL_REPEAT = 0,     /* repeat the last frame (the paper's replenishment) */
  WF_CONCEAL_EXTRAPOLATE = 1 /* continue the last frame-to-frame motion */
} WfConcealment;

#define WF_LEVELS_MIN 2u
#define WF_LEVELS_MAX 65536u

typedef struct WfEncoderParams {
  WfProfile profile;
  uint32_t levels;  /* quantiser levels per node and axis, WF_LEVELS_MIN..MAX; default 256 */
  uint32_t key_int; /* I-frame every key_int frames; 0 = only the first frame */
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
  uint32_t frame_number; /* the 16-bit counter in the header, as coded */
  uint32_t nodes_coded;  /* nodes whose NodeMask bit is set */
  uint32_t samples[3];   /* coded (non-zero) samples per axis */
  double mask_bits[3];   /* VertexMask bits per axis */
  double value_bits[3];  /* sample bits per axis */
  uint32_t header_bits;  /* frame header, NodeMask and quantiser table */
  uint32_t clipped;      /* samples that fell outside the quantiser range */
  size_t bytes;          /* size of the coded frame */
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
WfEncoder *wf_encoder_new(const WfScene *scene, const WfEncoderParams *params, int *status);
/* NULL is a no-op. */
void wf_encoder_free(WfEncoder *enc);

/* Two-pass mode: measures per node and axis the displacement range
 * (max - min of frame - reference) over num_frames frames, as the paper did.
 * Required before the first frame in WF_RANGE_SEQUENCE mode. */
int wf_encoder_set_sequence_ranges(WfEncoder *enc, const float *frames, uint32_t num_frames);

/* Changes that can be made while coding; they take effect at the next
 * I-frame (levels) or at once (key_int). */
int wf_encoder_set_levels(WfEncoder *enc, uint32_t levels);
int wf_encoder_set_key_int(WfEncoder *enc, uint32_t key_int);
/* WF_PROFILE_LOWDELAY: a new max_error (as in WfEncoderParams); it takes
 * effect at the next I-frame (force one for at once). WF_ERR_BAD_ARG out of
 * range or for another profile. */
int wf_encoder_set_max_error(WfEncoder *enc, float max_error);
/* A live change of levels: as wf_encoder_set_levels, and when levels differ
 * from the current setting the next frame is an I-frame that carries the
 * new quantiser table (in every profile), so that the change takes effect
 * at once. Equal levels change nothing. WF_ERR_BAD_ARG out of range. */
int wf_encoder_set_levels_now(WfEncoder *enc, uint32_t levels);
/* The encoder's current settings: params as given to wf_encoder_new with
 * the changes made since: levels and key_int as last set, whether or not
 * an I-frame has applied the levels yet; in the low-delay profile
 * max_error as last set (also by a WfRateControl). WF_ERR_BAD_ARG for
 * NULL. */
int wf_encoder_get_params(const WfEncoder *enc, WfEncoderParams *params);
/* The slice limit last set with wf_encoder_set_max_slice_bytes (0:
 * unsliced, also for NULL). */
uint32_t wf_encoder_get_max_slice_bytes(const WfEncoder *enc);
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
int wf_encoder_encode(WfEncoder *enc, const float *frame, uint8_t *out, size_t capacity,
                      size_t *written, WfFrameInfo *info);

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
int wf_decoder_decode(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                      WfFrameInfo *info);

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
int wf_frame_peek(const uint8_t *data, size_t size, WfFrameType *type, uint32_t *frame_number);

/* The 16-bit model checksum a coded frame (or its first slice) carries
 * (the low 16 bits of wf_scene_checksum of the model it was coded for),
 * after the checks of wf_frame_peek; lets a receiver tell a frame of another
 * model without decoding it or touching its decoder. */
int wf_frame_model_tag(const uint8_t *data, size_t size, uint32_t *tag);

/* One slice of a coded frame, as wf_frame_slices finds it. */
typedef struct WfSlice {
  size_t offset, size;   /* bytes of the slice within the frame */
  WfFrameType type;      /* of the frame */
  uint32_t frame_number; /* the 16-bit counter */
  uint32_t table_id;
  uint32_t index, count;               /* this slice's index among count slices */
  uint32_t first_vertex, num_vertices; /* vertex range covered */
  int sliced;                          /* 0: an unsliced frame (index 0, count 1, the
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
int wf_frame_slices(const uint8_t *data, size_t size, WfSlice *out, size_t max, size_t *n);

/* WF_PROFILE_LOWDELAY: as wf_encoder_set_max_error, but from the next frame
 * on without an I-frame: a P-frame then carries the new step (FORMAT.md
 * "Step change", a version-2 frame that decoders older than it reject with
 * WF_ERR_VERSION; nothing else in the stream changes). An EMPTY frame
 * (every sample within the new bound of the last output) keeps the old
 * step and the next coded frame carries the new one. A value whose step
 * equals the current one changes nothing. */
int wf_encoder_set_frame_max_error(WfEncoder *enc, float max_error);

/* Rate control for WF_PROFILE_LOWDELAY (docs/ratecontrol.md): a leaky
 * bucket of params.buffer seconds at the target rate chooses the error
 * target of every frame (wf_encoder_set_frame_max_error, so no I-frame is
 * forced) and codes it; a frame whose size would take the bucket out of
 * its band (+-4 % of the bucket around a set point, at least half a
 * frame's budget) or overflow it is coded again at a corrected error. With
 * a 1 s buffer every 1 s window then keeps within about +-10 % of the
 * target wherever the content can use the bits. After a step change the
 * next params.table_repeats coded P-frames repeat the step, so that losing
 * the change costs only the frames until the next one that carries it.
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
#define WF_RATE_TABLE_REPEATS 2
#define WF_RATE_TABLE_REPEATS_MAX 8

typedef struct WfRateParams {
  double bitrate;  /* target, bit/s, WF_RATE_BITRATE_MIN .. MAX */
  double fps;      /* frames per second, > 0, <= WF_RATE_FPS_MAX; default 30 */
  double buffer;   /* seconds of the target rate the bucket holds (the delay
                      it allows), WF_RATE_BUFFER_MIN .. MAX; default 1 */
  float min_error; /* bounds of the error target, model units: 0 or
                      WF_MAX_ERROR_MIN .. WF_MAX_ERROR_MAX, min <= max; */
  float max_error; /* 0 = the grid's smallest and the model's extent */
  /* The coded P-frames after a step change that repeat its step (FORMAT.md
   * "Step change"), 0 .. WF_RATE_TABLE_REPEATS_MAX; default
   * WF_RATE_TABLE_REPEATS. */
  uint32_t table_repeats;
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
 * arguments, errors and bound). A frame may be coded up to 4 times (7 with
 * nothing to predict from: the first, or the first after
 * wf_encoder_reset), more only to keep the bucket from overflowing; the
 * encoder's state is restored between the tries, and out holds the frame
 * kept. On error the controller's and the encoder's state are unchanged. */
int wf_rate_encode(WfRateControl *rc, const float *frame, uint8_t *out, size_t capacity,
                   size_t *written, WfFrameInfo *info);
/* The error target of the last frame coded (its max_error), 0 before any. */
float wf_rate_error(const WfRateControl *rc);
/* The bucket's fullness as a fraction of its size (above 1 when a frame
 * could not be kept within it). */
double wf_rate_fullness(const WfRateControl *rc);
/* Frames coded again (beyond the first try each) since creation; 0 for
 * NULL. */
uint64_t wf_rate_recoded(const WfRateControl *rc);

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
  int has_psnr;    /* 0 when nothing changed in this frame */
  double psnr_db;  /* with R as seen so far */
  double pmse_raw; /* PMSE * R^2 (does not depend on R) */
  double max_abs_error;
} WfMetricsFrame;

typedef struct WfMetricsSummary {
  uint32_t frames;
  uint32_t psnr_frames; /* frames that had a PSNR */
  double peak;          /* R */
  double mean_psnr_db;  /* mean of the per-frame PSNR */
  double kg_error;      /* 100 * ||A - A'||_F / ||A - E(A)||_F, E(A) the per-frame centroid */
  double max_abs_error;
  double rms_error; /* sqrt(mean squared error over all samples) */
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
int wf_container_write_header(const WfScene *scene, double fps, uint8_t *out, size_t capacity,
                              size_t *written);
size_t wf_container_header_size(const WfScene *scene);
/* Bytes of a container's fixed header part (magic, version, rate, model
 * length), which wf_container_peek_header needs. */
#define WF_CONTAINER_FIXED_HEADER 17u
/* The whole header's size (fixed part + model) from its first
 * WF_CONTAINER_FIXED_HEADER bytes, to know how much to read before
 * wf_container_read_header. WF_ERR_CORRUPT when size is short,
 * WF_ERR_FORMAT without the magic, WF_ERR_VERSION for another version. */
int wf_container_peek_header(const uint8_t *data, size_t size, uint64_t *header_size);
/* Parses the header of a container held in data; on success *scene is a new
 * scene, *fps the frame rate and *header_size the bytes consumed. */
int wf_container_read_header(const uint8_t *data, size_t size, WfScene **scene, double *fps,
                             size_t *header_size);
/* Frame record: u32 little-endian length, then the coded frame. Returns the
 * bytes of the record at data (length + 4) in *record_size and points
 * *frame and *frame_size at the coded frame. WF_ERR_CORRUPT when truncated. */
int wf_container_next_frame(const uint8_t *data, size_t size, const uint8_t **frame,
                            size_t *frame_size, size_t *record_size);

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
size_t wf_container_seek_record(const uint8_t *is_key, size_t count, size_t target);

/* ---------------------------------------------------------- segment mode */

/* The segment mode (FORMAT.md "Segment mode", docs/segment-mode.md): for
 * on-demand and RTSP streams that can wait one segment. The encoder holds
 * a segment's frames, fits a basis to them (PCA of their displacements,
 * carried over from segment to segment: only new components travel) and
 * codes a basis access unit, then one access unit per frame with the
 * frame's basis coefficients and the residual, coded by the low-delay
 * profile to max_error. Every decoded sample is within max_error of the
 * original (plus the binary32 rounding of the output), as in the low-delay
 * profile. Its units are frames of profile 3 in the frame header, which
 * wf_decoder_decode, wf_frame_peek and wf_container_record_info reject
 * with WF_ERR_VERSION. */
#define WF_SEGMENT_MAX_FRAMES 256u
#define WF_SEGMENT_MAX_COMPONENTS 64u

typedef struct WfSegmentParams {
  uint32_t frames;         /* frames per segment, 1..WF_SEGMENT_MAX_FRAMES; default 30 */
  float max_error;         /* as WfEncoderParams.max_error (0 = auto) */
  uint32_t max_components; /* basis size, 0..WF_SEGMENT_MAX_COMPONENTS (0: the low-delay
                              coder alone); default 32 */
  uint32_t key_segments;   /* a full basis (a key unit) every N segments; 0 = the first
                              only; default 10 */
} WfSegmentParams;

typedef enum WfSegmentUnitType {
  WF_SEGMENT_UNIT_BASIS = 0, /* starts a segment: the basis changes */
  WF_SEGMENT_UNIT_FRAME = 1  /* one frame: coefficients and residual */
} WfSegmentUnitType;

/* What an access unit is (wf_segment_unit_peek, the encoder and the
 * decoder fill it in). */
typedef struct WfSegmentUnit {
  WfSegmentUnitType type;
  int key;              /* a basis unit that needs no earlier unit (a full basis) */
  uint32_t number;      /* 16-bit frame counter; a basis unit: its segment's first frame */
  uint32_t basis_id;    /* 8-bit id of the basis (of its segment) */
  uint32_t components;  /* basis size (after a basis unit) */
  uint32_t updated;     /* basis unit: components it carries */
  uint32_t frames;      /* basis unit: frames of its segment */
  int residual_missing; /* decoder, frame unit: the residual stream could not be
                           decoded (its segment's first frame unit was lost): the
                           output is the basis prediction alone */
  size_t bytes;
} WfSegmentUnit;

typedef struct WfSegmentEncoder WfSegmentEncoder;
typedef struct WfSegmentDecoder WfSegmentDecoder;

void wf_segment_params_default(WfSegmentParams *params);

/* An encoder for a scene, which must outlive it. NULL with *status
 * WF_ERR_BAD_ARG (a parameter out of range) or WF_ERR_NOMEM. Memory: about
 * 2 * frames + 3 * max_components frames of the model, max_components
 * coded shapes and two segments' units. Coding a segment estimates up to
 * 20 ways of coding it on 9 of its frames and codes one or two in full
 * (docs/segment-mode.md): about 10 times the low-delay profile's encoding
 * time. */
WfSegmentEncoder *wf_segment_encoder_new(const WfScene *scene, const WfSegmentParams *params,
                                         int *status);
/* NULL is a no-op. */
void wf_segment_encoder_free(WfSegmentEncoder *enc);
/* Adds a frame (3 * num_vertices finite floats). The frame that completes
 * a segment codes it: its units are then pending (one basis unit, then one
 * unit per frame, in order) and must be taken with wf_segment_encoder_next
 * before the next push, which returns WF_ERR_BAD_ARG while any is pending
 * (also for non-finite input). WF_ERR_NOMEM. */
int wf_segment_encoder_push(WfSegmentEncoder *enc, const float *frame);
/* Codes the frames held (fewer than a segment; none: nothing) as a shorter
 * segment, at the end of the input. Same errors as push. */
int wf_segment_encoder_flush(WfSegmentEncoder *enc);
/* Units coded and not yet taken. */
size_t wf_segment_encoder_pending(const WfSegmentEncoder *enc);
/* Bytes of the largest pending unit (0 when none): the capacity next needs. */
size_t wf_segment_encoder_next_size(const WfSegmentEncoder *enc);
/* Copies the next pending unit to out. WF_ERR_BAD_ARG when none is pending,
 * WF_ERR_BUFFER_TOO_SMALL (the unit stays pending). unit may be NULL. */
int wf_segment_encoder_next(WfSegmentEncoder *enc, uint8_t *out, size_t capacity,
                            size_t *written, WfSegmentUnit *unit);

/* A decoder for a scene, which must outlive it. NULL with *status. */
WfSegmentDecoder *wf_segment_decoder_new(const WfScene *scene, int *status);
void wf_segment_decoder_free(WfSegmentDecoder *dec);
/* Decodes one unit. A basis unit changes the basis and writes nothing to
 * out; a frame unit writes the frame (3 * num_vertices floats). On any
 * error the decoder's state and out are unchanged, and the caller conceals
 * (wf_segment_decoder_lost for a frame): WF_ERR_CORRUPT, WF_ERR_VERSION,
 * WF_ERR_MISMATCH (another model), WF_ERR_NO_REFERENCE (a frame unit whose
 * basis unit was not received, a delta basis unit without the basis it
 * updates: the decoder waits for the next key unit), WF_ERR_NOMEM (the
 * basis slots are allocated when first used). unit may be NULL. */
int wf_segment_decoder_decode(WfSegmentDecoder *dec, const uint8_t *data, size_t size,
                              float *out, WfSegmentUnit *unit);
/* A frame unit was lost: out gets the last output again (the reference
 * model before any); wf_segment_decoder_conceal with WF_CONCEAL_REPEAT. */
int wf_segment_decoder_lost(WfSegmentDecoder *dec, float *out);
/* Forgets all state: the decoder waits for a key unit. */
void wf_segment_decoder_reset(WfSegmentDecoder *dec);
/* Type, key flag, numbers and (basis) counts of a unit from its fixed
 * fields, without decoding it. WF_ERR_CORRUPT, WF_ERR_VERSION (not a
 * segment-mode unit). */
int wf_segment_unit_peek(const uint8_t *data, size_t size, WfSegmentUnit *unit);

/* Access units (FORMAT.md "Segment mode", "Carriage"): what RTP and the
 * GStreamer elements carry, one per frame and timestamp. An access unit is
 * one frame unit, or the basis unit of a segment immediately followed by
 * the frame unit of that segment's first frame (same number, basis id,
 * model checksum and K), so that a segment of F frames is F access units
 * and the basis never needs a timestamp of its own. The access unit is a
 * key unit when its basis unit is. */
typedef struct WfSegmentAccess {
  int key;           /* a key basis unit leads */
  size_t basis_size; /* bytes of the leading basis unit, 0 when none */
  uint32_t number;   /* the frame's 16-bit counter */
  uint32_t basis_id; /* of the frame unit */
  uint32_t tag;      /* low 16 bits of the model checksum */
} WfSegmentAccess;

/* Splits and checks an access unit from its fixed fields and lengths
 * (every length walked, both units consumed exactly, the two units' header
 * fields agreeing), without decoding it. WF_ERR_CORRUPT (a basis unit
 * alone, trailing or missing bytes, fields that disagree), WF_ERR_VERSION
 * (not a segment-mode unit). au may be NULL. */
int wf_segment_access_peek(const uint8_t *data, size_t size, WfSegmentAccess *au);

/* The next segment coded (the one being held, if any) starts with a key
 * basis unit: a receiver that joins or lost a basis unit recovers there. */
void wf_segment_encoder_force_key(WfSegmentEncoder *enc);
/* Frames held for the segment being collected (0 .. frames - 1). */
uint32_t wf_segment_encoder_held(const WfSegmentEncoder *enc);
/* Bytes of the next access unit (0 when no frame unit is pending). */
size_t wf_segment_encoder_access_size(const WfSegmentEncoder *enc);
/* Takes the next pending frame unit, with its basis unit before it when
 * that is pending first, as one access unit into out. WF_ERR_BAD_ARG when
 * none is pending, WF_ERR_BUFFER_TOO_SMALL (nothing taken). au may be
 * NULL. */
int wf_segment_encoder_next_access(WfSegmentEncoder *enc, uint8_t *out, size_t capacity,
                                   size_t *written, WfSegmentAccess *au);

/* Decodes an access unit: its basis unit (when one leads), then its frame
 * unit into out. Errors as wf_segment_decoder_decode; on an error of the
 * basis unit nothing changes; a basis unit that decodes is kept when its
 * frame unit does not (the caller conceals that frame, the segment's other
 * frames decode without their residual's I-frame, `residual_missing`).
 * au and unit (the frame unit's) may be NULL. */
int wf_segment_decoder_decode_access(WfSegmentDecoder *dec, const uint8_t *data, size_t size,
                                     float *out, WfSegmentAccess *au, WfSegmentUnit *unit);
/* What decode_access would return from the access unit's fixed fields and
 * the decoder's basis, without changing anything or decoding the bodies:
 * WF_ERR_CORRUPT / WF_ERR_VERSION (wf_segment_access_peek, or a K that is
 * not the decoder's), WF_ERR_MISMATCH, WF_ERR_NO_REFERENCE (a frame unit
 * of another basis, a delta basis unit without the basis it updates). */
int wf_segment_decoder_check(const WfSegmentDecoder *dec, const uint8_t *data, size_t size);

/* Rate control of the segment mode (docs/ratecontrol.md "Segment mode").
 *
 * A new max_error (as WfSegmentParams.max_error, 0 = auto) for the next
 * segment coded: the segment being held takes it when it is coded (the
 * push that completes it, or flush). The units already coded keep theirs.
 * WF_ERR_BAD_ARG out of range. */
int wf_segment_encoder_set_max_error(WfSegmentEncoder *enc, float max_error);
/* The max_error the next segment is coded to (auto and the smallest the
 * grid holds resolved); 0 for NULL. */
float wf_segment_encoder_get_max_error(const WfSegmentEncoder *enc);
/* Bytes of the units pending (0 when none). */
size_t wf_segment_encoder_pending_bytes(const WfSegmentEncoder *enc);
/* Codes the segment whose units are pending again, at the max_error set
 * now, in their place: only while none of them was taken, right after the
 * push or flush that coded it (else WF_ERR_BAD_ARG). The encoder's state
 * is as if that segment had been coded this way the first time (a key
 * unit requested since is taken by it). On another error the segment is
 * dropped: nothing is pending and no frame held. */
int wf_segment_encoder_recode(WfSegmentEncoder *enc);

/* A rate controller (WfRateParams, wf_rate_* above) for a segment encoder
 * of scene, which must outlive it: the same bucket and rules with one
 * error per segment, chosen before the segment is coded and measured
 * after; a segment whose size leaves the bucket outside its band is coded
 * again (wf_segment_encoder_recode; up to 3 codings, 6 for the first
 * segment). The error stays within [min_error, max_error] as for the
 * low-delay profile, and every decoded sample within the error of its
 * segment (wf_rate_error after the push that coded it). The controller
 * owns the encoder's max_error; it goes on from the error the encoder has
 * (a controller started on a stream under way). NULL with *status
 * WF_ERR_BAD_ARG or WF_ERR_NOMEM. wf_rate_encode refuses it. */
WfRateControl *wf_rate_new_segment(WfSegmentEncoder *enc, const WfScene *scene,
                                   const WfRateParams *params, int *status);
/* wf_segment_encoder_push and _flush through the controller (same
 * arguments and errors; WF_ERR_BAD_ARG for a controller of the low-delay
 * profile). A new bitrate (wf_rate_set_bitrate) applies to the next
 * segment coded, the one being held. */
int wf_rate_push(WfRateControl *rc, const float *frame);
int wf_rate_flush(WfRateControl *rc);

/* ---------------------------------------------------------- access units */

/* One layer over both kinds of access unit a receiver gets, one per frame
 * and timestamp: a coded frame of the profiles paper, predictive and
 * low-delay (sliced or not; WfDecoder) or a segment-mode access unit
 * (WfSegmentDecoder). Receivers (the RTP receiver, wfdec, the tools) peek
 * and decode through it, so that which decoder a unit goes to is decided
 * here only. */
typedef struct WfAccessInfo {
  WfProfile profile; /* from the header; WF_PROFILE_SEGMENT: a segment-mode unit */
  WfFrameType type;  /* I, P or EMPTY; a segment-mode unit: I when a key basis
                        unit leads, else P */
  uint32_t number;   /* the 16-bit frame counter */
  uint32_t tag;      /* low 16 bits of the model checksum */
} WfAccessInfo;

/* Reads any access unit's header without decoding it: the profile bits of
 * byte 0 choose the checks of wf_frame_peek (a coded frame, its slices'
 * headers walked) or of wf_segment_access_peek (both units' lengths walked
 * and their fields agreeing). WF_ERR_BAD_ARG (data NULL), WF_ERR_CORRUPT,
 * WF_ERR_VERSION. info may be NULL. */
int wf_access_peek(const uint8_t *data, size_t size, WfAccessInfo *info);

typedef struct WfAccessDecoder WfAccessDecoder;

/* A decoder for the access units of a stream whose config (or caps) names
 * profile: WF_PROFILE_SEGMENT takes segment-mode access units, any other
 * profile coded frames (each of which names its own profile). The scene
 * must outlive it. NULL with *status WF_ERR_BAD_ARG (no scene, a profile
 * out of range) or WF_ERR_NOMEM. */
WfAccessDecoder *wf_access_decoder_new(const WfScene *scene, WfProfile profile, int *status);
/* NULL is a no-op. */
void wf_access_decoder_free(WfAccessDecoder *dec);
/* 1 when the decoder takes segment-mode access units, else 0. */
int wf_access_decoder_is_segment(const WfAccessDecoder *dec);
/* The peek of the decoder's kind (wf_frame_peek's checks, or
 * wf_segment_access_peek's), with the status its decode returns first: a
 * unit of the other kind, well-formed or not, is WF_ERR_VERSION (a
 * segment-mode unit to a frame decoder, a coded frame to a segment one)
 * once it holds a frame header (6 bytes; fewer are WF_ERR_CORRUPT). */
int wf_access_decoder_peek(const WfAccessDecoder *dec, const uint8_t *data, size_t size,
                           WfAccessInfo *info);
/* What wf_access_decoder_decode would return now, changing nothing
 * (wf_decoder_check, wf_segment_decoder_check; the latter from the fixed
 * fields only). */
int wf_access_decoder_check(WfAccessDecoder *dec, const uint8_t *data, size_t size);
/* Decodes one access unit into out (3 * num_vertices floats); on an error
 * the decoder and out are as wf_decoder_decode and
 * wf_segment_decoder_decode_access leave them, and the caller conceals
 * (wf_access_decoder_lost). info (may be NULL) is filled for both kinds; a
 * segment-mode unit gives its type (as wf_access_peek), frame_number, bytes
 * and slices = slices_received = 1, the other fields 0 except
 * vertices_concealed: every vertex when the frame is the basis prediction
 * alone (WfSegmentUnit.residual_missing: no error bound, a frame to treat as
 * drifting, like one decoded on a concealed state). data NULL with size 0
 * is a frame all of whose slices were lost: wf_access_decoder_lost with
 * the concealment mode set, info type EMPTY and every vertex concealed. */
int wf_access_decoder_decode(WfAccessDecoder *dec, const uint8_t *data, size_t size,
                             float *out, WfFrameInfo *info);
/* The mode missing slices and decode(NULL, 0) are concealed with
 * (wf_decoder_set_concealment); default WF_CONCEAL_REPEAT. WF_ERR_BAD_ARG. */
int wf_access_decoder_set_concealment(WfAccessDecoder *dec, WfConcealment mode);
/* One frame was lost: out gets the concealed frame, which becomes the state
 * (wf_decoder_lost, wf_segment_decoder_conceal). WF_ERR_BAD_ARG. */
int wf_access_decoder_lost(WfAccessDecoder *dec, WfConcealment mode, float *out);
/* Forgets all state: the decoder waits for an I-frame (a key unit). */
void wf_access_decoder_reset(WfAccessDecoder *dec);

/* The segment decoder's lost frame with a concealment mode (what
 * wf_segment_decoder_lost does with WF_CONCEAL_REPEAT): out gets the last
 * output again (REPEAT) or the last output plus its motion since the one
 * before (EXTRAPOLATE, the rule of wf_decoder_lost; no motion until two
 * frames were output, a sample that would not be finite repeated), the
 * reference model before any frame; it becomes the last output. The
 * residual stream is told of the loss and drifts until the next segment.
 * WF_ERR_BAD_ARG. */
int wf_segment_decoder_conceal(WfSegmentDecoder *dec, WfConcealment mode, float *out);

#ifdef __cplusplus
}
#endif

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility pop
#endif

#endif /* WF_CODEC_H */
