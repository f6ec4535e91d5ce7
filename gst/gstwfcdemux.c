/**
 * SECTION:element-wfcdemux
 * @title: wfcdemux
 *
 * Reads a `.wfc` file (written by `wfcmux` or `wfcodec encode`,
 * codec/FORMAT.md "Container") and outputs its coded frames
 * (application/x-wireframe-coded) with the model and frame rate in the caps,
 * frame k at k / fps. With random access (filesrc) it indexes the records
 * when it starts (reading 23 bytes of each), answers duration and seeking
 * queries and seeks in time: the output restarts at the last I-frame at or
 * before the target, so the decoder's first frame after a seek is an
 * I-frame's. A key-unit seek moves the segment start to that I-frame; an
 * accurate seek keeps the requested start (the frames before it are decoded
 * and clipped downstream). Without random access (a pipe) it plays the file
 * from its start and cannot seek. Reverse playback is not supported.
 *
 * A file of the segment mode (`wfcodec encode --profile segment`, or
 * `wfenc profile=segment ! wfcmux`) holds one unit per record: each basis
 * record goes out in front of the frame record after it, as one access
 * unit (codec/FORMAT.md "Segment mode"), key when its basis is a key
 * basis, so seeking starts at a key basis.
 *
 * A damaged record ends the stream there with a warning (a recording cut
 * short plays up to its last whole frame).
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 filesrc location=head.wfc ! wfcdemux ! wfdec ! wfrender ! \
 *     videoconvert ! autovideosink
 * gst-launch-1.0 filesrc location=head.wfc ! decodebin ! videoconvert ! \
 *     autovideosink
 * gst-play-1.0 head.wfc
 * ]|
 */
#include "gstwfcdemux.h"
#include "gstwfcmux.h"
#include "wfcaps.h"
#include "wfutil.h"

#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_wfc_demux_debug);
#define GST_CAT_DEFAULT gst_wfc_demux_debug

/* magic, version, fps, model length (FORMAT.md "Container") */
#define FIXED_HEADER WF_CONTAINER_FIXED_HEADER
/* A frame record is at least 4 + 6 bytes. */
#define MIN_RECORD 10u
/* Push mode has no file size to check a record length against. */
#define MAX_PUSH_FRAME (64u << 20)
/* Bytes read at a time while indexing. */
#define INDEX_CHUNK (64u << 10)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_WFC_NAME));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (WF_CAPS_CODED_TEMPLATE));

#define gst_wfc_demux_parent_class parent_class
G_DEFINE_TYPE_WITH_CODE (GstWfcDemux, gst_wfc_demux, GST_TYPE_ELEMENT,
    GST_DEBUG_CATEGORY_INIT (gst_wfc_demux_debug, "wfcdemux", 0,
        "wireframe .wfc demuxer"));
GST_ELEMENT_REGISTER_DEFINE (wfcdemux, "wfcdemux", GST_RANK_PRIMARY,
    GST_TYPE_WFC_DEMUX);

static gboolean gst_wfc_demux_activate (GstPad *pad, GstObject *parent);
static gboolean gst_wfc_demux_activate_mode (GstPad *pad, GstObject *parent,
    GstPadMode mode, gboolean active);
static void gst_wfc_demux_loop (GstPad *pad);
static GstFlowReturn gst_wfc_demux_chain (GstPad *pad, GstObject *parent,
    GstBuffer *buf);
static gboolean gst_wfc_demux_sink_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static gboolean gst_wfc_demux_src_event (GstPad *pad, GstObject *parent,
    GstEvent *event);
static gboolean gst_wfc_demux_src_query (GstPad *pad, GstObject *parent,
    GstQuery *query);
static GstStateChangeReturn gst_wfc_demux_change_state (GstElement *element,
    GstStateChange transition);

static void
gst_wfc_demux_reset (GstWfcDemux *self)
{
  wf_scene_free (self->scene);
  self->scene = NULL;
  self->fps_n = self->fps_d = 0;
  self->profile = WF_PROFILE_PAPER;
  self->size = self->header = 0;
  g_array_set_size (self->offsets, 0);
  g_array_set_size (self->lengths, 0);
  g_byte_array_set_size (self->keys, 0);
  g_array_set_size (self->bases, 0);
  gst_clear_buffer (&self->basis);
  gst_adapter_clear (self->adapter);
  self->next = 0;
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
  self->need_segment = TRUE;
  self->discont = TRUE;
  self->caps_sent = FALSE;
  self->seqnum = gst_util_seqnum_next ();
}

static void
gst_wfc_demux_finalize (GObject *object)
{
  GstWfcDemux *self = GST_WFC_DEMUX (object);

  wf_scene_free (self->scene);
  g_array_free (self->offsets, TRUE);
  g_array_free (self->lengths, TRUE);
  g_byte_array_free (self->keys, TRUE);
  g_array_free (self->bases, TRUE);
  g_object_unref (self->adapter);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_wfc_demux_class_init (GstWfcDemuxClass *klass)
{
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  G_OBJECT_CLASS (klass)->finalize = gst_wfc_demux_finalize;
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "Wireframe file demuxer", "Codec/Demuxer",
      "Reads coded wireframe animation frames from a .wfc file "
      "(the container of wfcodec), with seeking to I-frames",
      "gst-wireframe team <gst-wireframe@example.org>");
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_wfc_demux_change_state);
}

static void
gst_wfc_demux_init (GstWfcDemux *self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_activate_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_activate));
  gst_pad_set_activatemode_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_activate_mode));
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_event_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_src_event));
  gst_pad_set_query_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_wfc_demux_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->offsets = g_array_new (FALSE, FALSE, sizeof (guint64));
  self->lengths = g_array_new (FALSE, FALSE, sizeof (guint32));
  self->keys = g_byte_array_new ();
  self->bases = g_array_new (FALSE, FALSE, sizeof (guint32));
  self->adapter = gst_adapter_new ();
  gst_wfc_demux_reset (self);
}

/* ------------------------------------------------------------ header */

/* Parses the header held in data (at least self->header... bytes) into the
 * scene and frame rate. Returns FALSE after posting an error. */
static gboolean
gst_wfc_demux_parse_header (GstWfcDemux *self, const guint8 *data, gsize size)
{
  double fps = 0.0;
  size_t used = 0;
  int st = wf_container_read_header (data, size, &self->scene, &fps, &used);

  if (st != WF_OK) {
    GST_ELEMENT_ERROR (self, STREAM, DEMUX,
        ("This is not a valid .wfc file: %s.", wf_strerror (st)), (NULL));
    return FALSE;
  }
  if (!(fps > 0.0)) {
    GST_ELEMENT_ERROR (self, STREAM, DEMUX,
        ("The .wfc file does not say its frame rate; re-encode it with "
         "wfcodec --fps."),
        (NULL));
    return FALSE;
  }
  gst_util_double_to_fraction (fps, &self->fps_n, &self->fps_d);
  if (self->fps_n <= 0 || self->fps_d <= 0) {
    GST_ELEMENT_ERROR (self, STREAM, DEMUX,
        ("The .wfc file's frame rate %g is out of range.", fps), (NULL));
    return FALSE;
  }
  self->header = used;
  return TRUE;
}

/* Model length of a fixed header (FIXED_HEADER bytes); 0 when data is not
 * one, so that parsing the fixed part alone says why. */
static guint64
gst_wfc_demux_model_length (const guint8 *data)
{
  guint64 header;

  if (wf_container_peek_header (data, FIXED_HEADER, &header) != WF_OK)
    return 0;
  return header - FIXED_HEADER;
}

/* Sends stream-start (once), caps and the segment before a frame. */
static gboolean
gst_wfc_demux_send_headers (GstWfcDemux *self)
{
  if (!self->caps_sent) {
    GstCaps *caps = wf_gst_caps_new_raw (self->scene, self->fps_n, self->fps_d);
    gchar *id = gst_pad_create_stream_id (self->srcpad, GST_ELEMENT (self),
        NULL);
    GstEvent *start = gst_event_new_stream_start (id);

    g_free (id);
    gst_event_set_group_id (start, gst_util_group_id_next ());
    gst_pad_push_event (self->srcpad, start);
    if (!caps)
      return FALSE;
    caps = gst_caps_make_writable (caps);
    gst_structure_set_name (gst_caps_get_structure (caps, 0),
        WF_CAPS_CODED_NAME);
    gst_caps_set_simple (caps, "profile", G_TYPE_STRING,
        wf_gst_profile_name (self->profile), NULL);
    if (!gst_pad_push_event (self->srcpad, gst_event_new_caps (caps))) {
      gst_caps_unref (caps);
      return FALSE;
    }
    gst_caps_unref (caps);
    self->caps_sent = TRUE;
  }
  if (self->need_segment) {
    GstEvent *ev = gst_event_new_segment (&self->segment);

    gst_event_set_seqnum (ev, self->seqnum);
    gst_pad_push_event (self->srcpad, ev);
    self->need_segment = FALSE;
  }
  return TRUE;
}

/* Stamps and pushes coded frame number `index`. */
static GstFlowReturn
gst_wfc_demux_push_frame (GstWfcDemux *self, GstBuffer *frame, guint64 index,
    gboolean key)
{
  wf_gst_src_stamp (frame, index, self->fps_n, self->fps_d);
  if (key)
    GST_BUFFER_FLAG_UNSET (frame, GST_BUFFER_FLAG_DELTA_UNIT);
  else
    GST_BUFFER_FLAG_SET (frame, GST_BUFFER_FLAG_DELTA_UNIT);
  if (self->discont) {
    GST_BUFFER_FLAG_SET (frame, GST_BUFFER_FLAG_DISCONT);
    self->discont = FALSE;
  }
  self->segment.position = GST_BUFFER_PTS (frame);
  return gst_pad_push (self->srcpad, frame);
}

/* ------------------------------------------------------------ pull mode */

static GstFlowReturn
gst_wfc_demux_pull (GstWfcDemux *self, guint64 offset, guint size,
    GstBuffer **buf)
{
  GstFlowReturn ret;

  *buf = NULL;
  ret = gst_pad_pull_range (self->sinkpad, offset, size, buf);
  if (ret == GST_FLOW_OK && gst_buffer_get_size (*buf) < size) {
    gst_buffer_unref (*buf);
    *buf = NULL;
    ret = GST_FLOW_EOS;
  }
  return ret;
}

/* wf_container_record_info, and the segment mode's records, which it
 * refuses (WF_ERR_VERSION): *basis says a basis unit (rec->type I for a key
 * basis, P otherwise), a frame unit is a P-frame. */
static int
gst_wfc_demux_record_info (const guint8 *data, gsize size, guint64 left,
    WfContainerRecord *rec, gboolean *basis)
{
  WfSegmentUnit unit;
  guint32 len;
  int st = wf_container_record_info (data, size, left, rec);

  *basis = FALSE;
  if (st != WF_ERR_VERSION || size < 4u + 6u
      || ((data[4] >> 2) & 3u) != (guint) WF_PROFILE_SEGMENT)
    return st;
  len = GST_READ_UINT32_LE (data);
  if (len == 0 || len > left - 4u)
    return WF_ERR_CORRUPT;
  st = wf_segment_unit_peek (data + 4, MIN (size - 4u, len), &unit);
  if (st != WF_OK)
    return st;
  rec->frame_size = len;
  rec->profile = WF_PROFILE_SEGMENT;
  *basis = unit.type == WF_SEGMENT_UNIT_BASIS;
  rec->type = *basis && unit.key ? WF_FRAME_I : WF_FRAME_P;
  return WF_OK;
}

/* Reads the header and indexes every record (codec/container.c reads the
 * length and frame type from the first bytes of each). */
static GstFlowReturn
gst_wfc_demux_read_index (GstWfcDemux *self)
{
  GstBuffer *buf = NULL;
  GstMapInfo map;
  GstFlowReturn ret;
  guint64 model, pos, chunk_off;
  gint64 size = -1;
  gboolean ok;
  guint64 basis_pos = 0;
  guint32 basis_len = 0;
  guint8 basis_key = 0;

  if (!gst_pad_peer_query_duration (self->sinkpad, GST_FORMAT_BYTES, &size)
      || size < 0) {
    GST_ELEMENT_ERROR (self, STREAM, DEMUX,
        ("Cannot find the size of the .wfc file."), (NULL));
    return GST_FLOW_ERROR;
  }
  self->size = (guint64) size;
  if (self->size < FIXED_HEADER)
    goto too_short;
  ret = gst_wfc_demux_pull (self, 0, FIXED_HEADER, &buf);
  if (ret != GST_FLOW_OK)
    return ret == GST_FLOW_EOS ? GST_FLOW_ERROR : ret;
  gst_buffer_map (buf, &map, GST_MAP_READ);
  model = gst_wfc_demux_model_length (map.data);
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  if (model > self->size - FIXED_HEADER)
    goto too_short;
  ret = gst_wfc_demux_pull (self, 0, (guint) (FIXED_HEADER + model), &buf);
  if (ret != GST_FLOW_OK)
    return ret == GST_FLOW_EOS ? GST_FLOW_ERROR : ret;
  gst_buffer_map (buf, &map, GST_MAP_READ);
  ok = gst_wfc_demux_parse_header (self, map.data, map.size);
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  if (!ok)
    return GST_FLOW_ERROR;

  /* records are small: read the file in chunks rather than record by
   * record (30000 records: ~0.03 s instead of ~0.25 s) */
  buf = NULL;
  chunk_off = 0;
  for (pos = self->header; pos < self->size;) {
    guint64 left = self->size - pos;
    guint peek = (guint) MIN (left, WF_CONTAINER_RECORD_PEEK);
    WfContainerRecord rec;
    guint8 key;
    guint32 basis_bytes = 0;
    gboolean is_basis;
    int st;

    if (!buf || pos < chunk_off || pos + peek > chunk_off + map.size) {
      if (buf) {
        gst_buffer_unmap (buf, &map);
        gst_buffer_unref (buf);
      }
      chunk_off = pos;
      ret = gst_wfc_demux_pull (self, pos, (guint) MIN (left, INDEX_CHUNK),
          &buf);
      if (ret != GST_FLOW_OK)
        buf = NULL;
      if (ret != GST_FLOW_OK)
        return ret == GST_FLOW_EOS ? GST_FLOW_ERROR : ret;
      gst_buffer_map (buf, &map, GST_MAP_READ);
    }
    st = gst_wfc_demux_record_info (map.data + (pos - chunk_off), peek, left,
        &rec, &is_basis);
    if (st != WF_OK) {
      if (self->offsets->len == 0) {
        gst_buffer_unmap (buf, &map);
        gst_buffer_unref (buf);
        GST_ELEMENT_ERROR (self, STREAM, DEMUX,
            ("The .wfc file has no readable frame: %s at byte "
             "%" G_GUINT64_FORMAT ".",
                wf_strerror (st), pos),
            (NULL));
        return GST_FLOW_ERROR;
      }
      GST_ELEMENT_WARNING (self, STREAM, DEMUX,
          ("The .wfc file is damaged at byte %" G_GUINT64_FORMAT
           " (%s): playing the %u frames before it.",
              pos, wf_strerror (st), self->offsets->len),
          (NULL));
      break;
    }
    if (self->offsets->len == 0)
      self->profile = rec.profile;
    if (is_basis) {
      /* out with the frame record after it (a basis the file ends on, or
       * followed by another, has no frame: dropped) */
      basis_pos = pos;
      basis_len = rec.frame_size;
      basis_key = rec.type == WF_FRAME_I;
      pos += 4u + (guint64) rec.frame_size;
      continue;
    }
    key = rec.type == WF_FRAME_I;
    if (basis_len) {
      g_array_append_val (self->offsets, basis_pos);
      basis_bytes = basis_len;
      key = basis_key;
      basis_len = 0;
    } else {
      g_array_append_val (self->offsets, pos);
    }
    g_array_append_val (self->bases, basis_bytes);
    g_array_append_val (self->lengths, rec.frame_size);
    g_byte_array_append (self->keys, &key, 1);
    pos += 4u + (guint64) rec.frame_size;
  }
  if (buf) {
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
  }
  if (self->offsets->len == 0)
    goto too_short;
  GST_INFO_OBJECT (self, "%u records, %d/%d fps", self->offsets->len,
      self->fps_n, self->fps_d);
  return GST_FLOW_OK;

too_short:
  GST_ELEMENT_ERROR (self, STREAM, DEMUX,
      ("The .wfc file is too short: no header or no frame."), (NULL));
  return GST_FLOW_ERROR;
}

/* A copy of a region of buf (taken). */
static GstBuffer *
gst_wfc_demux_take_region (GstBuffer *buf, gsize offset, gsize size)
{
  GstBuffer *out = gst_buffer_copy_region (buf, GST_BUFFER_COPY_ALL, offset,
      size);

  gst_buffer_unref (buf);
  return out;
}

static void
gst_wfc_demux_loop (GstPad *pad)
{
  GstWfcDemux *self = GST_WFC_DEMUX (gst_pad_get_parent (pad));
  GstFlowReturn ret = GST_FLOW_OK;
  GstBuffer *buf = NULL;
  guint64 offset;
  guint32 length, basis;
  GstClockTime pts;

  if (!self->scene) {
    ret = gst_wfc_demux_read_index (self);
    if (ret != GST_FLOW_OK)
      goto pause;
  }
  if (!gst_wfc_demux_send_headers (self)) {
    ret = GST_FLOW_NOT_NEGOTIATED;
    goto pause;
  }
  pts = wf_gst_frame_time (self->fps_n, self->fps_d, self->next);
  if (self->next >= self->offsets->len
      || (GST_CLOCK_TIME_IS_VALID (self->segment.stop)
          && pts >= self->segment.stop)) {
    ret = GST_FLOW_EOS;
    goto pause;
  }
  offset = g_array_index (self->offsets, guint64, self->next);
  length = g_array_index (self->lengths, guint32, self->next);
  basis = g_array_index (self->bases, guint32, self->next);
  if (basis) {
    /* the basis record, then the frame record: one access unit */
    ret = gst_wfc_demux_pull (self, offset + 4, basis + 4 + length, &buf);
    if (ret != GST_FLOW_OK)
      goto pause;
    {
      GstBuffer *head = gst_buffer_copy_region (buf, GST_BUFFER_COPY_ALL, 0,
          basis);

      buf = gst_buffer_append (head,
          gst_wfc_demux_take_region (buf, basis + 4, length));
    }
  } else {
    ret = gst_wfc_demux_pull (self, offset + 4, length, &buf);
  }
  if (ret != GST_FLOW_OK)
    goto pause;
  ret = gst_wfc_demux_push_frame (self, buf, self->next,
      self->keys->data[self->next]);
  self->next++;
  if (ret != GST_FLOW_OK)
    goto pause;
  gst_object_unref (self);
  return;

pause:
  GST_DEBUG_OBJECT (self, "pausing: %s", gst_flow_get_name (ret));
  gst_pad_pause_task (pad);
  if (ret == GST_FLOW_EOS) {
    GstEvent *eos = gst_event_new_eos ();

    if (self->scene)
      gst_event_set_seqnum (eos, self->seqnum);
    gst_pad_push_event (self->srcpad, eos);
  } else if (ret == GST_FLOW_NOT_LINKED || ret < GST_FLOW_EOS) {
    if (ret != GST_FLOW_ERROR)
      GST_ELEMENT_FLOW_ERROR (self, ret);
    gst_pad_push_event (self->srcpad, gst_event_new_eos ());
  }
  gst_object_unref (self);
}

/* Seeks in time (pull mode only): see the element documentation. */
static gboolean
gst_wfc_demux_seek (GstWfcDemux *self, GstEvent *event)
{
  GstFormat format;
  GstSeekFlags flags;
  GstSeekType start_type, stop_type;
  gint64 start, stop;
  gdouble rate;
  gboolean flush, update;
  GstSegment seg;
  guint64 frame;
  size_t rec;

  gst_event_parse_seek (event, &rate, &format, &flags, &start_type, &start,
      &stop_type, &stop);
  if (!self->pull || format != GST_FORMAT_TIME || rate <= 0.0) {
    GST_DEBUG_OBJECT (self, "refusing a seek (pull %d, format %s, rate %g)",
        self->pull, gst_format_get_name (format), rate);
    return FALSE;
  }
  flush = (flags & GST_SEEK_FLAG_FLUSH) != 0;
  if (flush)
    gst_pad_push_event (self->srcpad, gst_event_new_flush_start ());
  else
    gst_pad_pause_task (self->sinkpad);
  GST_PAD_STREAM_LOCK (self->sinkpad);

  if (!self->scene && gst_wfc_demux_read_index (self) != GST_FLOW_OK) {
    /* the error is posted; the loop stops on it again */
    wf_scene_free (self->scene);
    self->scene = NULL;
    g_array_set_size (self->offsets, 0);
    g_array_set_size (self->lengths, 0);
    g_byte_array_set_size (self->keys, 0);
    if (flush)
      gst_pad_push_event (self->srcpad, gst_event_new_flush_stop (TRUE));
    gst_pad_start_task (self->sinkpad, (GstTaskFunction) gst_wfc_demux_loop,
        self->sinkpad, NULL);
    GST_PAD_STREAM_UNLOCK (self->sinkpad);
    return FALSE;
  }
  seg = self->segment;
  gst_segment_do_seek (&seg, rate, format, flags, start_type, start, stop_type,
      stop, &update);
  frame = wf_gst_frame_at (self->fps_n, self->fps_d, seg.start);
  rec = wf_container_seek_record (self->keys->data, self->keys->len,
      (size_t) MIN (frame, (guint64) G_MAXSIZE));
  if (rec >= self->keys->len)
    rec = 0;
  if (flags & (GST_SEEK_FLAG_KEY_UNIT | GST_SEEK_FLAG_SNAP_BEFORE)) {
    GstClockTime t = wf_gst_frame_time (self->fps_n, self->fps_d, rec);

    seg.start = seg.time = seg.position = t;
  }
  GST_DEBUG_OBJECT (self,
      "seek to %" GST_TIME_FORMAT ": frame %" G_GUINT64_FORMAT
      ", from the I-frame %" G_GSIZE_FORMAT,
      GST_TIME_ARGS (start), frame, rec);
  self->segment = seg;
  self->next = rec;
  self->need_segment = TRUE;
  self->discont = TRUE;
  self->seqnum = gst_event_get_seqnum (event);
  if (flush) {
    GstEvent *ev = gst_event_new_flush_stop (TRUE);

    gst_event_set_seqnum (ev, self->seqnum);
    gst_pad_push_event (self->srcpad, ev);
  }
  gst_pad_start_task (self->sinkpad, (GstTaskFunction) gst_wfc_demux_loop,
      self->sinkpad, NULL);
  GST_PAD_STREAM_UNLOCK (self->sinkpad);
  return TRUE;
}

/* ------------------------------------------------------------ push mode */

static GstFlowReturn
gst_wfc_demux_chain (GstPad *pad, GstObject *parent, GstBuffer *buf)
{
  GstWfcDemux *self = GST_WFC_DEMUX (parent);
  GstFlowReturn ret = GST_FLOW_OK;

  gst_adapter_push (self->adapter, buf);
  if (!self->scene) {
    gsize avail = gst_adapter_available (self->adapter);
    const guint8 *data;
    guint64 model;
    gboolean ok;

    if (avail < FIXED_HEADER)
      return GST_FLOW_OK;
    data = gst_adapter_map (self->adapter, FIXED_HEADER);
    model = gst_wfc_demux_model_length (data);
    gst_adapter_unmap (self->adapter);
    if (model > G_MAXUINT32 - FIXED_HEADER || model > (64u << 20)) {
      GST_ELEMENT_ERROR (self, STREAM, DEMUX,
          ("This is not a valid .wfc file: its model is too large."), (NULL));
      return GST_FLOW_ERROR;
    }
    if (avail < FIXED_HEADER + model)
      return GST_FLOW_OK;
    data = gst_adapter_map (self->adapter, FIXED_HEADER + model);
    ok = gst_wfc_demux_parse_header (self, data, FIXED_HEADER + model);
    gst_adapter_unmap (self->adapter);
    if (!ok)
      return GST_FLOW_ERROR;
    gst_adapter_flush (self->adapter, self->header);
  }
  while (ret == GST_FLOW_OK) {
    gsize avail = gst_adapter_available (self->adapter);
    guint peek = (guint) MIN (avail, WF_CONTAINER_RECORD_PEEK);
    WfContainerRecord rec;
    const guint8 *data;
    GstBuffer *frame;
    gboolean is_basis, key;
    int st;

    if (avail < WF_CONTAINER_RECORD_PEEK && avail < 4u + 6u)
      break;
    data = gst_adapter_map (self->adapter, peek);
    /* the bytes still to come are unknown: allow the largest frame */
    st = gst_wfc_demux_record_info (data, peek, 4u + MAX_PUSH_FRAME, &rec,
        &is_basis);
    gst_adapter_unmap (self->adapter);
    if (st == WF_ERR_BUFFER_TOO_SMALL)
      break;
    if (st != WF_OK) {
      GST_ELEMENT_ERROR (self, STREAM, DEMUX,
          ("The .wfc stream is damaged after frame %" G_GUINT64_FORMAT ": %s.",
              self->next, wf_strerror (st)),
          (NULL));
      return GST_FLOW_ERROR;
    }
    if (avail < 4u + (gsize) rec.frame_size)
      break;
    if (self->next == 0)
      self->profile = rec.profile;
    if (!gst_wfc_demux_send_headers (self))
      return GST_FLOW_NOT_NEGOTIATED;
    gst_adapter_flush (self->adapter, 4);
    frame = gst_adapter_take_buffer (self->adapter, rec.frame_size);
    if (is_basis) {
      /* out in front of the frame record after it */
      gst_clear_buffer (&self->basis);
      self->basis = frame;
      self->basis_key = rec.type == WF_FRAME_I;
      continue;
    }
    key = rec.type == WF_FRAME_I;
    if (self->basis) {
      frame = gst_buffer_append (self->basis, frame);
      self->basis = NULL;
      key = self->basis_key;
    }
    ret = gst_wfc_demux_push_frame (self, frame, self->next, key);
    self->next++;
  }
  return ret;
}

static gboolean
gst_wfc_demux_sink_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfcDemux *self = GST_WFC_DEMUX (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:
    case GST_EVENT_SEGMENT:
      /* ours are sent with the first frame */
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_EOS:
      if (!self->scene)
        GST_ELEMENT_ERROR (self, STREAM, DEMUX,
            ("The .wfc stream ended before its header was complete."), (NULL));
      else if (gst_adapter_available (self->adapter) > 0)
        GST_ELEMENT_WARNING (self, STREAM, DEMUX,
            ("The .wfc stream ends inside a frame record: %" G_GSIZE_FORMAT
             " bytes ignored.",
                gst_adapter_available (self->adapter)),
            (NULL));
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_adapter_clear (self->adapter);
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

/* ------------------------------------------------------------ activation */

static gboolean
gst_wfc_demux_activate (GstPad *pad, GstObject *parent)
{
  GstQuery *query = gst_query_new_scheduling ();
  gboolean pull;

  if (!gst_pad_peer_query (pad, query)) {
    gst_query_unref (query);
    return gst_pad_activate_mode (pad, GST_PAD_MODE_PUSH, TRUE);
  }
  pull = gst_query_has_scheduling_mode_with_flags (query, GST_PAD_MODE_PULL,
      GST_SCHEDULING_FLAG_SEEKABLE);
  gst_query_unref (query);
  return gst_pad_activate_mode (pad,
      pull ? GST_PAD_MODE_PULL : GST_PAD_MODE_PUSH, TRUE);
}

static gboolean
gst_wfc_demux_activate_mode (GstPad *pad, GstObject *parent, GstPadMode mode,
    gboolean active)
{
  GstWfcDemux *self = GST_WFC_DEMUX (parent);

  switch (mode) {
    case GST_PAD_MODE_PUSH:
      self->pull = FALSE;
      return TRUE;
    case GST_PAD_MODE_PULL:
      if (active) {
        self->pull = TRUE;
        return gst_pad_start_task (pad, (GstTaskFunction) gst_wfc_demux_loop,
            pad, NULL);
      }
      return gst_pad_stop_task (pad);
    default:
      return FALSE;
  }
}

/* ------------------------------------------------------------ src pad */

static gboolean
gst_wfc_demux_src_event (GstPad *pad, GstObject *parent, GstEvent *event)
{
  GstWfcDemux *self = GST_WFC_DEMUX (parent);
  gboolean ret;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_SEEK:
      ret = gst_wfc_demux_seek (self, event);
      gst_event_unref (event);
      return ret;
    default:
      return gst_pad_event_default (pad, parent, event);
  }
}

static gboolean
gst_wfc_demux_src_query (GstPad *pad, GstObject *parent, GstQuery *query)
{
  GstWfcDemux *self = GST_WFC_DEMUX (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_DURATION: {
      GstFormat format;

      gst_query_parse_duration (query, &format, NULL);
      if (format != GST_FORMAT_TIME || !self->pull || !self->scene)
        return FALSE;
      gst_query_set_duration (query, GST_FORMAT_TIME,
          wf_gst_frame_time (self->fps_n, self->fps_d, self->offsets->len));
      return TRUE;
    }
    case GST_QUERY_SEEKING: {
      GstFormat format;

      gst_query_parse_seeking (query, &format, NULL, NULL, NULL);
      if (format != GST_FORMAT_TIME)
        return FALSE;
      if (self->pull && self->scene)
        gst_query_set_seeking (query, GST_FORMAT_TIME, TRUE, 0,
            wf_gst_frame_time (self->fps_n, self->fps_d, self->offsets->len));
      else
        gst_query_set_seeking (query, GST_FORMAT_TIME, FALSE, 0, -1);
      return TRUE;
    }
    case GST_QUERY_POSITION: {
      GstFormat format;

      gst_query_parse_position (query, &format, NULL);
      if (format != GST_FORMAT_TIME)
        return FALSE;
      gst_query_set_position (query, GST_FORMAT_TIME, self->segment.position);
      return TRUE;
    }
    default:
      return gst_pad_query_default (pad, parent, query);
  }
}

static GstStateChangeReturn
gst_wfc_demux_change_state (GstElement *element, GstStateChange transition)
{
  GstWfcDemux *self = GST_WFC_DEMUX (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    gst_wfc_demux_reset (self);
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_wfc_demux_reset (self);
  return ret;
}
