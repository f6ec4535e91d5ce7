/* Helpers shared by several wireframe elements; see wfutil.h. */
#include "wfutil.h"
#include <gst/video/video.h>

GstClockTime
wf_gst_frame_time (gint fps_n, gint fps_d, guint64 frame)
{
  return gst_util_uint64_scale (frame, (guint64) fps_d * GST_SECOND,
      (guint64) fps_n);
}

guint64
wf_gst_frame_at (gint fps_n, gint fps_d, GstClockTime t)
{
  guint64 k = gst_util_uint64_scale (t, (guint64) fps_n,
      (guint64) fps_d * GST_SECOND);

  /* Frame start times are rounded down to nanoseconds, so a frame's own
   * start time can scale to the frame before. */
  if (wf_gst_frame_time (fps_n, fps_d, k + 1) <= t)
    k++;
  return k;
}

void
wf_gst_src_seek (GstSegment *segment, GstClockTime start, gint fps_n,
    gint fps_d, guint64 *frame)
{
  if (!GST_CLOCK_TIME_IS_VALID (start))
    start = 0;
  *frame = wf_gst_frame_at (fps_n, fps_d, start);
  segment->time = segment->start;
  segment->position = wf_gst_frame_time (fps_n, fps_d, *frame);
}

gboolean
wf_gst_src_seek_segment (GstSegment *segment, gint fps_n, gint fps_d,
    guint64 frames, guint64 *frame)
{
  GstClockTime stop = segment->stop;

  if (segment->rate >= 0) {
    wf_gst_src_seek (segment, segment->start, fps_n, fps_d, frame);
    return TRUE;
  }
  if (!GST_CLOCK_TIME_IS_VALID (stop)) {
    if (frames == WF_GST_NO_FRAME)
      return FALSE;
    stop = wf_gst_frame_time (fps_n, fps_d, frames);
  }
  *frame = stop > 0 ? wf_gst_frame_at (fps_n, fps_d, stop - 1) : 0;
  if (frames != WF_GST_NO_FRAME && frames > 0 && *frame >= frames)
    *frame = frames - 1;
  segment->time = segment->start;
  segment->position = wf_gst_frame_time (fps_n, fps_d, *frame);
  return TRUE;
}

void
wf_gst_src_advance (const GstSegment *segment, guint64 *frame)
{
  if (segment->rate >= 0)
    (*frame)++;
  else
    *frame = *frame > 0 ? *frame - 1 : WF_GST_NO_FRAME;
}

GstBuffer *
wf_gst_frame_buffer_new (gsize bytes, GstMapInfo *map)
{
  GstBuffer *buf = gst_buffer_new_allocate (NULL, bytes, NULL);

  if (buf && !gst_buffer_map (buf, map, GST_MAP_WRITE)) {
    gst_buffer_unref (buf);
    buf = NULL;
  }
  return buf;
}

void
wf_gst_src_stamp (GstBuffer *buf, guint64 frame, gint fps_n, gint fps_d)
{
  GstClockTime pts = wf_gst_frame_time (fps_n, fps_d, frame);

  GST_BUFFER_PTS (buf) = pts;
  GST_BUFFER_DTS (buf) = pts;
  GST_BUFFER_DURATION (buf) = wf_gst_frame_time (fps_n, fps_d, frame + 1) - pts;
  GST_BUFFER_OFFSET (buf) = frame;
  GST_BUFFER_OFFSET_END (buf) = frame + 1;
}

gboolean
wf_gst_key_request_due (GstClockTime *last, GstClockTime pts,
    GstClockTime interval)
{
  if (GST_CLOCK_TIME_IS_VALID (*last)) {
    if (!GST_CLOCK_TIME_IS_VALID (pts)
        || (pts >= *last && pts - *last < interval))
      return FALSE;
  }
  *last = GST_CLOCK_TIME_IS_VALID (pts) ? pts : 0;
  return TRUE;
}

gboolean
wf_gst_push_key_request (GstPad *sinkpad, guint *count)
{
  return gst_pad_push_event (sinkpad,
      gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE, TRUE,
          ++*count));
}

void
wf_gst_out_pool_clear (WfGstOutPool *p)
{
  if (p->pool) {
    gst_buffer_pool_set_active (p->pool, FALSE);
    gst_object_unref (p->pool);
    p->pool = NULL;
  }
  p->size = 0;
}

GstBuffer *
wf_gst_out_pool_acquire (WfGstOutPool *p, gsize size, GstMapInfo *map)
{
  GstBuffer *buf = NULL;

  if (!p->pool || p->size != size) {
    GstStructure *config;

    wf_gst_out_pool_clear (p);
    p->pool = gst_buffer_pool_new ();
    config = gst_buffer_pool_get_config (p->pool);
    /* at least two (one downstream, one being filled), no upper bound:
     * acquiring never waits for downstream */
    gst_buffer_pool_config_set_params (config, NULL, (guint) size, 2, 0);
    if (size > G_MAXUINT || !gst_buffer_pool_set_config (p->pool, config)
        || !gst_buffer_pool_set_active (p->pool, TRUE)) {
      wf_gst_out_pool_clear (p);
      return NULL;
    }
    p->size = size;
  }
  if (gst_buffer_pool_acquire_buffer (p->pool, &buf, NULL) != GST_FLOW_OK)
    return NULL;
  if (!gst_buffer_map (buf, map, GST_MAP_WRITE)) {
    gst_buffer_unref (buf);
    return NULL;
  }
  return buf;
}
