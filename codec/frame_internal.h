/*
 * Internal: the encoder and decoder state, the profile interface and the
 * frame-format helpers shared by the files of the frame coder. Not part of
 * the public API.
 *
 *   framing.c     frame and slice headers, their parsers, peek, the
 *                 profile registry
 *   encoder.c     the encoder object and the shared encode pass (frame
 *                 layout, slice planner loop, commit)
 *   decoder.c     the decoder object, the shared decode pass, concealment
 *   quant.c       the quantiser: tables, range modes, the NodeMask pass of
 *                 the profiles that code against a quantiser table
 *   paper.c       profile paper        (FORMAT.md "Frames")
 *   predictive.c  profile predictive   (FORMAT.md "Profile: predictive")
 *   lowdelay.c    profile low-delay    (FORMAT.md "Profile: low-delay")
 *
 * A profile is one WfProfileOps; the shared passes call only these, so a
 * further profile is a new file and a line in framing.c's registry.
 */
#ifndef WF_FRAME_INTERNAL_H
#define WF_FRAME_INTERNAL_H

#include "wireframe.h"
#include "rangecoder.h"

#define WF_FRAME_VERSION 1u
/* Version nibble of a low-delay P-frame (or slice) that carries a new step
 * (FORMAT.md "Profile: low-delay", "Step change"); every other frame is
 * version 1. */
#define WF_FRAME_VERSION_STEP 2u
#define WF_FRAME_HEADER_SIZE 6u
#define WF_FRAME_PROFILE_PAPER 0u
#define WF_FRAME_PROFILE_PREDICTIVE 1u
#define WF_FRAME_PROFILE_LOWDELAY 2u
/* Bits 1-0 of byte 0 of a slice (the unused frame type 3). */
#define WF_FRAME_TYPE_SLICE 3u

/* Decoder table families: the P-frames of a profile predict with the table
 * of the last I-frame of its family. */
#define WF_TABLE_NONE 0u
#define WF_TABLE_QUANT 1u /* per node and axis quantisers (quant.c) */
#define WF_TABLE_STEP 2u  /* one step for every sample (lowdelay.c) */

typedef struct WfLowDelay WfLowDelay;
typedef struct WfProfileOps WfProfileOps;

/* One node and axis of a quantiser table; delta == 0: the axis never moves
 * and is never coded. */
typedef struct AxisQuant {
  float delta;
  int32_t qlo, qhi;
} AxisQuant;

typedef struct QuantTable {
  uint32_t id;     /* 8 bits */
  AxisQuant *axes; /* 3 * num_nodes */
} QuantTable;

/* Predictive profile: the lower-index face neighbours of every vertex. */
typedef struct Neighbours {
  uint32_t *start; /* num_vertices + 1 entries into list, by global vertex */
  uint32_t *list;  /* node-local indices, ascending per vertex */
} Neighbours;

struct WfEncoder {
  const WfScene *scene;
  const WfProfileOps *ops; /* the profile of params.profile */
  WfEncoderParams params;
  uint32_t checksum16;
  uint32_t *offset; /* first vertex of each node, and the total */
  uint32_t max_node_vertices;
  float *ref;               /* reference frame */
  float *recon, *scratch;   /* last reconstruction, frame being coded */
  int32_t *q;               /* 3 * num_vertices symbols of the frame */
  uint8_t *node_any;        /* per node: a symbol of the node is non-zero */
  double *cost;             /* sliced: estimated bits before each vertex
                                (num_vertices + 1 prefix sums) */
  float *dmin, *dmax;       /* displacement ranges per node and axis */
  float *clip_lo, *clip_hi; /* ADAPTIVE: displacements that clipped */
  float *clip_motion;       /* ADAPTIVE: largest |P error| that clipped */
  uint8_t *clip_axis;
  QuantTable table[2]; /* current, and the next one being built */
  unsigned cur_table;
  int has_table;   /* the profile's table has been coded */
  int table_dirty; /* ranges or levels changed since the table */
  int has_ranges;
  int has_prev;
  int force_key;
  uint32_t levels; /* takes effect at the next I-frame */
  uint32_t key_int;
  uint32_t frame_counter;
  uint32_t since_key;
  uint64_t clipped;      /* samples clipped in every frame coded */
  uint32_t max_slice;    /* 0: unsliced */
  double slice_ratio[2]; /* coded / estimated body bits, I and P */
  size_t bound;
  Neighbours nb;   /* predictive profile only */
  int32_t *row;    /* predictive: per vertex of one node */
  WfLowDelay *ld;  /* low-delay profile only (lowdelay.c) */
  float max_error; /* low-delay: takes effect at the next I-frame */
  int ld_step_now; /* low-delay: max_error applies from the next
                                non-EMPTY frame, P-frames included */
  float ld_delta;  /* low-delay: the grid step of the current table */
  uint32_t ld_table_id;
  int ld_repeat;     /* low-delay: a P-frame without a new step repeats the
                    current table (version 2; set per frame by ratecontrol.c) */
  const float *log2; /* wf_rc_log2() */
};

struct WfDecoder {
  const WfScene *scene;
  uint32_t checksum16;
  uint32_t *offset;
  uint32_t max_node_vertices;
  float *ref;
  float *cur, *prev, *scratch;
  unsigned table_family; /* WF_TABLE_*: whose table the last I-frame set */
  uint32_t table_id;     /* its id */
  int has_state;
  WfConcealment conceal;
  /* quantiser tables (quant.c) */
  uint8_t *mask; /* per vertex of one node: bit i = coded on axis i */
  QuantTable table;
  AxisQuant *table_scratch;
  uint8_t *node_ok, *node_ok_scratch; /* per node: the table entry is known */
  Neighbours nb;                      /* for the predictive profile */
  int32_t *q, *row;                   /* predictive: per vertex of one node */
  WfLowDelay *ld;                     /* low-delay profile (lowdelay.c) */
  float ld_delta;                     /* low-delay: grid step of the last I-frame */
  const float *log2;                  /* wf_rc_log2() */
};

/* What the encoder decided for the frame being coded. */
typedef struct WfEncodeCtx {
  WfFrameType type;
  unsigned version; /* WF_FRAME_VERSION or WF_FRAME_VERSION_STEP */
  int table;        /* the frame carries its table */
  uint32_t table_id;
  unsigned ti; /* quantiser profiles: index into enc->table */
  float step;  /* low-delay: the grid step and its sub-grid */
  unsigned klog;
} WfEncodeCtx;

/* The frame being decoded (per call: nothing of it stays in the decoder
 * unless the frame is committed). */
typedef struct WfDecodeCtx {
  const WfProfileOps *ops;
  int dry; /* wf_decoder_check: decode, commit nothing */
  WfFrameType type;
  unsigned version;
  int table; /* the frame carries its table */
  uint32_t table_id;
  const float *base;     /* reference (I) or last output (P) */
  const AxisQuant *axes; /* quantiser profiles: the table in use */
  float step;            /* low-delay */
  unsigned klog;
} WfDecodeCtx;

/* A profile. The encoder's shared pass (encoder.c) asks prepare for the
 * frame type and table and to quantise, then lays the frame out (header,
 * table, one range-coded body; or slices chosen by plan_slice) with
 * table_size/table_write/code_range, and commits. The decoder's shared pass
 * (decoder.c) checks the reference itself, then begin, table (per frame or
 * slice), usable (per slice without a table), range and commit. */
struct WfProfileOps {
  WfProfile profile;
  unsigned id;            /* WF_FRAME_PROFILE_*, bits 3-2 of byte 0 */
  unsigned table_family;  /* WF_TABLE_* */
  int step_version;       /* its P-frames may be WF_FRAME_VERSION_STEP */
  int max_error;          /* it codes to WfEncoderParams.max_error */
  size_t slice_table_min; /* bytes every table-carrying slice holds */
  /* Worst case of the range-coded body: bits of one node's flag and of one
   * vertex (0: the shared coder's, encoder.c). */
  unsigned node_max_bits, vertex_max_bits;
  /* The profile's own state on the encoder and decoder; NULL when it has
   * none. */
  int (*enc_init)(WfEncoder *enc);
  void (*enc_free)(WfEncoder *enc);
  int (*dec_init)(WfDecoder *dec);
  void (*dec_free)(WfDecoder *dec);
  /* c->type arrives I or P (wf_encoder_next_is_key); sets c, may make it
   * EMPTY (then enc->scratch holds the unchanged reconstruction). */
  int (*prepare)(WfEncoder *enc, const float *frame, WfEncodeCtx *c, WfFrameInfo *fi);
  size_t (*table_size)(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1);
  void (*table_write)(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1,
                      uint8_t *out);
  /* End of the next slice from pos, or 0 when none fits budget. */
  uint32_t (*plan_slice)(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t pos,
                         size_t budget, double ratio);
  /* Vertices [v0, v1) (n0: the node holding v0) as one range-coder stream
   * into enc->scratch; bytes written (more than capacity: *overflow). */
  size_t (*code_range)(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint32_t n0,
                       uint32_t v0, uint32_t v1, uint8_t *out, size_t capacity, int *overflow,
                       WfFrameInfo *fi, double *node_bits);
  void (*commit)(WfEncoder *enc, const WfEncodeCtx *c);
  /* The profile's encoder state outside WfEncoder that commit changes,
   * kept and put back by wf_encoder_keep / wf_encoder_rewind; NULL when
   * it has none. */
  void (*enc_keep)(WfEncoder *enc);
  void (*enc_rewind)(WfEncoder *enc);
  int (*dec_begin)(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                   int sliced);
  /* Reads the table part of a frame or slice at *pos for nodes [n0, n1). */
  int (*dec_table)(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *p, size_t size, size_t *pos,
                   uint32_t n0, uint32_t n1);
  /* A slice without a table covering nodes [n0, n1) can be decoded. */
  int (*dec_usable)(const WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t n1);
  /* Decodes vertices [v0, v1) into dec->scratch (holding c->base there). */
  int (*dec_range)(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0, uint32_t v1,
                   const uint8_t *data, size_t size, WfFrameInfo *fi, double *node_bits);
  /* The frame decoded: its table (c->table) becomes the decoder's. */
  void (*dec_commit)(WfDecoder *dec, const WfDecodeCtx *c);
};

extern const WfProfileOps wf_profile_paper;
extern const WfProfileOps wf_profile_predictive;
extern const WfProfileOps wf_profile_lowdelay;

/* framing.c: the profile of a WfProfile or of a frame's profile bits; NULL
 * when unknown. */
const WfProfileOps *wf_profile_ops(WfProfile profile);
const WfProfileOps *wf_profile_ops_by_id(unsigned id);

/* encoder.c: the encoder's state into *kept, and back from it, so that a
 * frame can be coded again as if the first try never happened (the rate
 * control, ratecontrol.c). Between the two only wf_encoder_encode and the
 * setters of the frame's error may run. */
void wf_encoder_keep(WfEncoder *enc, WfEncoder *kept);
void wf_encoder_rewind(WfEncoder *enc, const WfEncoder *kept);

/* A parsed slice header (FORMAT.md "Slices"). */
typedef struct SliceHeader {
  WfFrameType type;
  uint32_t number, checksum16, table_id;
  uint32_t size, index, count, first, num;
  uint32_t profile;
  uint32_t version; /* WF_FRAME_VERSION, or WF_FRAME_VERSION_STEP */
} SliceHeader;

/* framing.c: the 6-byte frame header and the 19-byte slice header (its
 * count field 0, to be patched), and their parsers. */
void wf_frame_write_header(uint8_t *out, unsigned version, unsigned profile, WfFrameType type,
                           uint32_t number, uint32_t checksum16, uint32_t table_id);
void wf_frame_write_slice_header(uint8_t *p, unsigned version, unsigned profile,
                                 WfFrameType type, uint32_t number, uint32_t checksum16,
                                 uint32_t table_id, size_t size, uint32_t index,
                                 uint32_t first, uint32_t count);
/* Whether a frame's first byte names a version and profile this decoder
 * reads (FORMAT.md "Layout"; the container peeks at headers with it). */
int wf_frame_version_ok(uint8_t first_byte);
/* Pass 1 of a sliced frame, for every profile: each slice header parsed,
 * chained to the one before (FORMAT.md "Slices") and within the scene; the
 * first slice names this decoder's model (else WF_ERR_MISMATCH); slices of
 * an I-frame or a step change hold at least table_bytes after their header.
 * Gives the first header, the number of slices and the vertices covered. */
int wf_frame_slices_walk(const WfDecoder *dec, const uint8_t *data, size_t size,
                         size_t table_bytes, SliceHeader *first, uint32_t *received,
                         uint64_t *covered);
int wf_frame_slice_header_parse(const uint8_t *p, size_t left, SliceHeader *h);
/* First vertex of each node and the total (num_nodes + 1 entries); the
 * largest node's vertex count (at least 1) in *max_nv. NULL: no memory. */
uint32_t *wf_frame_node_offsets(const WfScene *scene, uint32_t *max_nv);
/* Node containing vertex v (v < num_vertices). */
uint32_t wf_frame_node_of_vertex(const uint32_t *offset, uint32_t num_nodes, uint32_t v);

/* quant.c: the quantiser. */
void wf_quant_fixed_ranges(WfEncoder *enc);
/* The NodeMask pass over the node segments of [v0, v1) of the profiles
 * that code against a quantiser table: one NodeMask bit per animated
 * segment, then node(...) codes a segment whose bit is set, with models
 * (the profile's, initialised by the caller). */
typedef void (*WfQuantEncNode)(void *models, WfRcEncoder *rc, WfEncoder *enc, uint32_t n,
                               uint32_t a, uint32_t b, unsigned anim, WfFrameInfo *fi);
typedef int (*WfQuantDecNode)(void *models, WfRcDecoder *rc, WfDecoder *dec,
                              const WfDecodeCtx *c, uint32_t n, uint32_t a, uint32_t b,
                              unsigned anim, WfFrameInfo *fi);
size_t wf_quant_code_range(WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t v0,
                           uint32_t v1, uint8_t *out, size_t capacity, int *overflow,
                           WfFrameInfo *fi, double *node_bits, WfQuantEncNode node,
                           void *models);
int wf_quant_decode_range(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0,
                          uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi,
                          double *node_bits, WfQuantDecNode node, void *models);
/* The WfProfileOps members both quantiser profiles share. */
int wf_quant_prepare(WfEncoder *enc, const float *frame, WfEncodeCtx *c, WfFrameInfo *fi);
size_t wf_quant_table_size(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0,
                           uint32_t n1);
void wf_quant_table_write(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1,
                          uint8_t *out);
uint32_t wf_quant_plan_slice(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t pos,
                             size_t budget, double ratio);
void wf_quant_commit(WfEncoder *enc, const WfEncodeCtx *c);
int wf_quant_dec_begin(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                       int sliced);
int wf_quant_dec_table(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *p, size_t size,
                       size_t *pos, uint32_t n0, uint32_t n1);
int wf_quant_dec_usable(const WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t n1);
void wf_quant_dec_commit(WfDecoder *dec, const WfDecodeCtx *c);

/* Bounds of a symbol: I-frames [qlo, qhi], P-frames +-(qhi - qlo + 1). */
static inline void wf_quant_symbol_bounds(const AxisQuant *aq, WfFrameType type, int32_t *lo,
                                          int32_t *hi)
{
  if (type == WF_FRAME_I) {
    *lo = aq->qlo;
    *hi = aq->qhi;
  } else {
    *hi = aq->qhi - aq->qlo + 1;
    *lo = -*hi;
  }
}

/* The reconstruction rule, identical in encoder and decoder: the product
 * rounded to binary32, then the sum (two statements: no fused multiply-add). */
static inline float wf_quant_reconstruct(float base, int32_t q, float delta)
{
  float step = (float)q * delta;
  return base + step;
}

/* Context of a VertexMask bit: the previous vertex's bit on the same axis,
 * and this vertex's bits on the axes coded before. */
static inline unsigned wf_quant_mask_context(unsigned axis, unsigned prev, unsigned bits)
{
  return prev | ((bits & ((1u << axis) - 1u)) << 1);
}

static inline unsigned wf_magnitude_class(uint32_t m)
{
#if defined(__GNUC__)
  return 31u - (unsigned)__builtin_clz(m);
#else
  unsigned k = 0;
  while (m >>= 1)
    k++;
  return k;
#endif
}

/* decoder.c: concealment and the state commit, shared by every profile. */
void wf_frame_conceal_range(const WfDecoder *dec, WfConcealment mode, float *dst, uint32_t v0,
                            uint32_t v1);
/* The extrapolation rule of WF_CONCEAL_EXTRAPOLATE, for samples [j0, j1):
 * dst = cur + (cur - prev), cur where that is not finite (the frame and the
 * segment decoders both conceal with it). dst may be prev or cur: each
 * sample reads only its own. */
void wf_conceal_extrapolate(const float *cur, const float *prev, float *dst, size_t j0,
                            size_t j1);

/* The frame type the next wf_encoder_encode starts from (I or P; it may
 * still come out EMPTY or, adaptive, be coded again as an I-frame). */
int wf_encoder_next_is_key(const WfEncoder *enc);
/* lowdelay.c: the smallest max_error whose grid holds the model and twice
 * its extent of motion (below it samples may clip). */
float wf_ld_min_error(const WfScene *scene);

#endif /* WF_FRAME_INTERNAL_H */
