/* Small helpers shared by several wireframe elements: frame timing of the
 * sources and the rate limit of upstream key unit requests. */
#ifndef WFUTIL_H
#define WFUTIL_H

#include <gst/gst.h>

G_BEGIN_DECLS

/* Start time of frame number `frame` at fps_n/fps_d (both > 0), counted
 * from 0. */
GstClockTime wf_gst_frame_time (gint fps_n, gint fps_d, guint64 frame);

/* The frame whose interval [frame_time(k), frame_time(k + 1)) holds t. */
guint64 wf_gst_frame_at (gint fps_n, gint fps_d, GstClockTime t);

/* Seeks a frame source: *frame becomes the first frame whose interval
 * contains `start` (GST_CLOCK_TIME_NONE = 0); the segment's time is its start
 * and its position the start time of that frame. */
void wf_gst_src_seek (GstSegment *segment, GstClockTime start, gint fps_n,
    gint fps_d, guint64 *frame);

/* *frame after the last one of reverse playback (wf_gst_src_advance). */
#define WF_GST_NO_FRAME G_MAXUINT64

/* Seeks a frame source in the segment's direction: forward as
 * wf_gst_src_seek from segment->start; reverse (rate < 0) *frame is the
 * frame holding the instant before segment->stop, or the last of `frames`
 * when there is no stop (frames = WF_GST_NO_FRAME: an endless source, which
 * cannot then play backwards: FALSE). */
gboolean wf_gst_src_seek_segment (GstSegment *segment, gint fps_n, gint fps_d,
    guint64 frames, guint64 *frame);

/* Moves *frame one frame in the segment's direction; after frame 0 of
 * reverse playback it becomes WF_GST_NO_FRAME (the source then ends). */
void wf_gst_src_advance (const GstSegment *segment, guint64 *frame);

/* A new frame buffer of `bytes` bytes mapped for writing into *map, or NULL
 * when it cannot be allocated or mapped. */
GstBuffer *wf_gst_frame_buffer_new (gsize bytes, GstMapInfo *map);

/* An element's output buffers of one size, recycled once downstream drops
 * them (nothing allocated per frame once the pool holds enough). */
typedef struct
{
  GstBufferPool *pool;
  gsize size;
} WfGstOutPool;

/* A buffer of `size` bytes from the pool, mapped for writing into *map; the
 * pool is replaced when the size changes. NULL when it cannot be had. */
GstBuffer *wf_gst_out_pool_acquire (WfGstOutPool *p, gsize size,
    GstMapInfo *map);

/* Releases the pool (READY, or a new size). */
void wf_gst_out_pool_clear (WfGstOutPool *p);

/* Sets PTS = DTS, DURATION (up to the next frame's start), OFFSET and
 * OFFSET_END of frame number `frame` of a source at fps_n/fps_d. */
void wf_gst_src_stamp (GstBuffer *buf, guint64 frame, gint fps_n, gint fps_d);

/* Whether an upstream key unit request at `pts` is due: none yet (*last is
 * GST_CLOCK_TIME_NONE), pts before *last, or at least `interval` after it.
 * A request with an unknown pts is due only when none was sent yet. When it
 * is due, *last becomes pts (0 for an unknown pts). */
gboolean wf_gst_key_request_due (GstClockTime *last, GstClockTime pts,
    GstClockTime interval);

/* Pushes a force-key-unit request (all headers, count ++*count) upstream out
 * of sinkpad. */
gboolean wf_gst_push_key_request (GstPad *sinkpad, guint *count);

G_END_DECLS

#endif
