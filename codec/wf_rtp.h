/*
 * gst-wireframe codec core, part of <wireframe.h>: the RTP payload format
 * (docs/rtp-payload.md) and the RTP receiver. Include <wireframe.h>.
 */
#ifndef WF_RTP_H
#define WF_RTP_H

#include "wf_codec.h"

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility push(default)
#endif

#ifdef __cplusplus
extern "C" {
#endif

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
/* Fixed part of a config record (version 2), before the model. */
#define WF_RTP_CONFIG_RECORD_HEADER 12u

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
int wf_rtp_header_write(const WfRtpHeader *h, uint8_t *out, size_t capacity, size_t *written);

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
int wf_rtp_piece_range(uint32_t total, uint32_t count, uint32_t index, uint32_t *offset,
                       uint32_t *length);

/* EMPTY_RUN entries: u32 timestamp offset (90 kHz ticks after the packet's
 * RTP timestamp, 0 for the first, strictly increasing), u16 length, frame.
 * wf_rtp_run_entry_write appends one at out; wf_rtp_run_entry_next reads
 * the entry at *pos of a payload already checked by wf_rtp_header_parse and
 * advances *pos (WF_ERR_CORRUPT past the end). */
int wf_rtp_run_entry_write(uint32_t ts_offset, const uint8_t *frame, size_t frame_size,
                           uint8_t *out, size_t capacity, size_t *written);
int wf_rtp_run_entry_next(const uint8_t *payload, size_t size, size_t *pos,
                          uint32_t *ts_offset, const uint8_t **frame, size_t *frame_size);

/* The config record: what a receiver needs besides the frames, and nothing
 * else, so that a sender re-sends it only when a receiver must know (the
 * encoder's levels and range mode travel in the frames: I-frames carry the
 * quantiser table). */
typedef struct WfRtpConfig {
  WfProfile profile;     /* the coding profile of the stream (the profile
                            caps field; every frame also names its own); an
                            unknown value is WF_ERR_VERSION when parsed */
  uint32_t fps_n, fps_d; /* frame rate, both > 0 and <= INT32_MAX */
} WfRtpConfig;

/* Exact size of the record for a scene, and the writer (version 2: the
 * fixed part, then the model serialised with wf_scene_serialize). */
size_t wf_rtp_config_size(const WfScene *scene);
int wf_rtp_config_write(const WfScene *scene, const WfRtpConfig *cfg, uint8_t *out,
                        size_t capacity, size_t *written);
/* Parses a record of version 2 or 1 (docs/rtp-payload.md 3.7; version 1's
 * range mode and levels are checked and dropped); on success *scene owns a
 * new scene. WF_ERR_CORRUPT, WF_ERR_VERSION (another version, an unknown
 * profile), WF_ERR_NOMEM; nothing leaks on failure. */
int wf_rtp_config_parse(const uint8_t *data, size_t size, WfRtpConfig *cfg, WfScene **scene);

/* Reassembly of one FRAGMENT or CONFIG unit at a time. Allocated once; the
 * buffer grows (up to max_size) only when a unit larger than any before
 * arrives. */
typedef struct WfRtpAssembler WfRtpAssembler;

/* What the assembler knew of a unit it dropped. */
typedef struct WfRtpUnit {
  uint32_t unit_id;
  WfRtpHeader header; /* of the unit's first packet (index aside) */
  uint32_t received;  /* pieces that arrived */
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
int wf_rtp_assembler_add(WfRtpAssembler *a, uint32_t unit_id, const WfRtpHeader *h,
                         const uint8_t *data, size_t size, WfRtpUnit *dropped,
                         int *has_dropped);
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
  WfRtpHeader header; /* of the frame's first packet that arrived */
  uint32_t count;     /* slices of the frame */
  uint32_t received;  /* slices that arrived */
  uint32_t vertices;  /* vertices those slices cover */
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
int wf_rtp_slices_add(WfRtpSliceAssembler *a, uint32_t unit_id, const WfRtpHeader *h,
                      const uint8_t *data, size_t size, WfRtpSliceFrame *done);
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
  WF_RTP_EVENT_CONFIG = 1,  /* a new config record (not a repeat) */
  WF_RTP_EVENT_FRAME = 2,   /* a coded frame, checked against the model */
  WF_RTP_EVENT_LOST = 3,    /* frames lost at the end of the stream */
  WF_RTP_EVENT_NEED_KEY = 4 /* waiting for a config or an I-frame: ask the
                                sender for a key unit (rate limit it) */
} WfRtpEventType;

typedef struct WfRtpEvent {
  WfRtpEventType type;
  const uint8_t *data; /* CONFIG: the record; FRAME: the coded frame;
                              valid during the callback only */
  size_t size;
  uint64_t ts;          /* FRAME: timestamp of its first packet that
                              arrived (+ the entry's offset in an empty run);
                              LOST: where the lost frames start; NEED_KEY:
                              the packet's; WF_RTP_TS_NONE if unknown */
  uint32_t rtptime;     /* FRAME: its RTP timestamp */
  uint32_t run_offset;  /* FRAME of an empty run: ticks after the
                              packet's RTP timestamp (0 otherwise) */
  uint32_t number;      /* FRAME: the 16-bit frame counter */
  uint32_t lost;        /* FRAME: frames lost just before it; LOST: the
                              frames lost */
  int key;              /* FRAME: an I-frame */
  int partial;          /* FRAME: a sliced frame missing slices */
  int discont;          /* FRAME: something was lost or dropped before */
  int restart;          /* FRAME: the first of a new stream (first frame,
                              sender restart, new model): its counter does
                              not continue the previous one */
  uint32_t crc;         /* CONFIG: wf_scene_checksum of its model */
  const WfScene *scene; /* CONFIG: the parsed model (callback only) */
  WfRtpConfig config;   /* CONFIG: the parsed fixed part */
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
WfRtpReceiver *wf_rtp_receiver_new(uint32_t max_unit, WfRtpEventFunc cb, void *user,
                                   int *status);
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
int wf_rtp_receiver_set_config(WfRtpReceiver *rx, const uint8_t *record, size_t size,
                               uint32_t crc, int check_crc);
/* Takes one RTP packet's payload. discont: the caller saw a sequence gap.
 * Returns WF_OK, or the reason the packet was refused (counted in
 * bad_packets): WF_ERR_CORRUPT, WF_ERR_VERSION, WF_ERR_MISMATCH (a config
 * whose model has another checksum), WF_ERR_BUFFER_TOO_SMALL (a unit above
 * max_unit), WF_ERR_NOMEM. */
int wf_rtp_receiver_packet(WfRtpReceiver *rx, uint32_t ssrc, uint32_t rtptime, uint64_t ts,
                           int discont, const uint8_t *payload, size_t size);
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

#endif /* WF_RTP_H */
