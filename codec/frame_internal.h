/*
 * Internal: the encoder and decoder state shared by frame.c (the frame
 * format, the paper and predictive profiles) and the files of further
 * profiles (lowdelay.c), and the frame-format helpers they share. Not part
 * of the public API.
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

typedef struct WfLowDelay WfLowDelay;

/* One node and axis of a quantiser table; delta == 0: the axis never moves
 * and is never coded. */
typedef struct AxisQuant {
  float delta;
  int32_t qlo, qhi;
} AxisQuant;

typedef struct QuantTable {
  uint32_t id; /* 8 bits */
  AxisQuant *axes; /* 3 * num_nodes */
} QuantTable;

/* Predictive profile: the lower-index face neighbours of every vertex. */
typedef struct Neighbours {
  uint32_t *start; /* num_vertices + 1 entries into list, by global vertex */
  uint32_t *list;  /* node-local indices, ascending per vertex */
} Neighbours;

struct WfEncoder {
  const WfScene *scene;
  WfEncoderParams params;
  uint32_t checksum16;
  uint32_t *offset;          /* first vertex of each node, and the total */
  uint32_t max_node_vertices;
  float *ref;                /* reference frame */
  float *recon, *scratch;    /* last reconstruction, frame being coded */
  int32_t *q;                /* 3 * num_vertices symbols of the frame */
  uint8_t *node_any;         /* per node: a symbol of the node is non-zero */
  double *cost;              /* sliced: estimated bits before each vertex
                                (num_vertices + 1 prefix sums) */
  float *dmin, *dmax;        /* displacement ranges per node and axis */
  float *clip_lo, *clip_hi;  /* ADAPTIVE: displacements that clipped */
  float *clip_motion;        /* ADAPTIVE: largest |P error| that clipped */
  uint8_t *clip_axis;
  QuantTable table[2];       /* current, and the next one being built */
  unsigned cur_table;
  int has_table;
  int table_dirty;           /* ranges or levels changed since the table */
  int has_ranges;
  int has_prev;
  int force_key;
  uint32_t levels;           /* takes effect at the next I-frame */
  uint32_t key_int;
  uint32_t frame_counter;
  uint32_t since_key;
  uint64_t clipped;          /* samples clipped in every frame coded */
  uint32_t max_slice;        /* 0: unsliced */
  double slice_ratio[2];     /* coded / estimated body bits, I and P */
  size_t bound;
  Neighbours nb;             /* predictive profile only */
  int32_t *row;              /* predictive: per vertex of one node */
  WfLowDelay *ld;            /* low-delay profile only (lowdelay.c) */
  float max_error;           /* low-delay: takes effect at the next I-frame */
  int ld_step_now;           /* low-delay: max_error applies from the next
                                non-EMPTY frame, P-frames included */
  float ld_delta;            /* low-delay: the grid step of the current table */
  uint32_t ld_table_id;
  int ld_has_table;
  float log2[WF_RC_LOG2_SIZE];
};

struct WfDecoder {
  const WfScene *scene;
  uint32_t checksum16;
  uint32_t *offset;
  uint32_t max_node_vertices;
  float *ref;
  float *cur, *prev, *scratch;
  uint8_t *mask;             /* per vertex of one node: bit i = coded on axis i */
  QuantTable table;
  AxisQuant *table_scratch;
  uint8_t *node_ok, *node_ok_scratch; /* per node: the table entry is known */
  int has_table;
  int has_state;
  int dry;                   /* wf_decoder_check: decode, commit nothing */
  WfConcealment conceal;
  unsigned profile;          /* of the frame being decoded */
  Neighbours nb;             /* for the predictive profile */
  int32_t *q, *row;          /* predictive: per vertex of one node */
  WfLowDelay *ld;            /* low-delay profile (lowdelay.c) */
  float ld_delta;            /* low-delay: grid step of the last I-frame */
  uint32_t ld_table_id;
  int ld_has_table;
  float log2[WF_RC_LOG2_SIZE];
};


/* A parsed slice header (FORMAT.md "Slices"). */
typedef struct SliceHeader {
  WfFrameType type;
  uint32_t number, checksum16, table_id;
  uint32_t size, index, count, first, num;
  uint32_t profile;
  uint32_t version; /* WF_FRAME_VERSION, or WF_FRAME_VERSION_STEP */
} SliceHeader;

/* frame.c: the 6-byte frame header and the 19-byte slice header (its count
 * field 0, to be patched), their parsers and the decoder's state commit and
 * concealment, shared by every profile. */
void wf_frame_write_header(uint8_t *out, unsigned profile, WfFrameType type,
                           uint32_t number, uint32_t checksum16, uint32_t table_id);
void wf_frame_write_slice_header(uint8_t *p, unsigned profile, WfFrameType type,
                                 uint32_t number, uint32_t checksum16,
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
void wf_frame_conceal_range(const WfDecoder *dec, WfConcealment mode, float *dst,
                            uint32_t v0, uint32_t v1);
void wf_frame_commit_frame(WfDecoder *dec);

/* lowdelay.c (FORMAT.md "Profile: low-delay"). wf_ld_new builds the
 * predictor tables of a scene (NULL when out of memory). wf_ld_encode codes
 * one frame for an encoder whose profile is WF_PROFILE_LOWDELAY (the frame
 * checked finite, capacity >= the header); wf_ld_decode decodes one frame of
 * that profile (header checked, fi holding type, number and size). */
/* The frame type the next wf_encoder_encode starts from (I or P; it may
 * still come out EMPTY or, adaptive, be coded again as an I-frame). */
int wf_encoder_next_is_key(const WfEncoder *enc);
/* The smallest max_error whose grid holds the model and twice its extent of
 * motion (below it samples may clip). */
float wf_ld_min_error(const WfScene *scene);
WfLowDelay *wf_ld_new(const WfScene *scene, const uint32_t *offset);
void wf_ld_free(WfLowDelay *ld);
int wf_ld_encode(WfEncoder *enc, const float *frame, uint8_t *out, size_t capacity,
                 size_t *written, WfFrameInfo *fi);
int wf_ld_decode(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                 WfFrameInfo *fi);

#endif /* WF_FRAME_INTERNAL_H */
