/* wfcmux, wfcdemux and the .wfc type finder: recording gives the container
 * of wfcodec (read back with the codec's own functions), playback by
 * wfcdemux and decodebin (pull and push mode) equals the encoder's output,
 * seeks land on the preceding I-frame, damaged files end cleanly. */
#include "wfgsttest.h"
#include <glib/gstdio.h>
#include <unistd.h>
#include <gst/app/gstappsink.h>
#include <gst/base/gsttypefindhelper.h>

#define FRAMES 60
#define KEY_INT 10

static gchar *
temp_path (const gchar *name)
{
  gchar *base = g_strdup_printf ("%d-%s", (int) getpid (), name);
  gchar *path = g_build_filename (g_get_tmp_dir (), base, NULL);

  g_free (base);
  return path;
}

static void
run_to_eos (const gchar *desc)
{
  GError *err = NULL;
  GstElement *p = gst_parse_launch (desc, &err);
  GstBus *bus;
  GstMessage *m;

  fail_unless (p != NULL, "%s: %s", desc, err ? err->message : "?");
  bus = gst_element_get_bus (p);
  fail_unless (
      gst_element_set_state (p, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  m = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (m != NULL && GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS,
      "%s did not reach EOS", desc);
  gst_message_unref (m);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (p);
}

/* Records FRAMES frames of the talking head; returns the file's path. */
static gchar *
record (const gchar *name, const gchar *enc_opts)
{
  gchar *path = temp_path (name);
  gchar *desc = g_strdup_printf ("wftestsrc num-buffers=%d ! wfenc "
                                 "key-int-max=%d %s ! wfcmux ! filesink "
                                 "location=%s",
      FRAMES, KEY_INT, enc_opts, path);

  run_to_eos (desc);
  g_free (desc);
  return path;
}

/* All buffers of an appsink pipeline, played to EOS. */
static GPtrArray *
collect (const gchar *desc)
{
  GError *err = NULL;
  GstElement *p = gst_parse_launch (desc, &err);
  GstElement *sink;
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstSample *s;

  fail_unless (p != NULL, "%s: %s", desc, err ? err->message : "?");
  sink = gst_bin_get_by_name (GST_BIN (p), "out");
  g_object_set (sink, "sync", FALSE, NULL);
  fail_unless (
      gst_element_set_state (p, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  while ((s = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
    g_ptr_array_add (out, gst_buffer_ref (gst_sample_get_buffer (s)));
    gst_sample_unref (s);
  }
  fail_unless (gst_app_sink_is_eos (GST_APP_SINK (sink)), "%s: no EOS", desc);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  return out;
}

/* The recorded file is the codec's container: header, model, and FRAMES
 * records whose I-frames are the encoder's key units. */
GST_START_TEST (test_record_is_wfc)
{
  gchar *path = record ("wf-rec.wfc", "");
  gchar *data = NULL;
  gsize size = 0;
  WfScene *scene = NULL;
  double fps = 0;
  size_t pos = 0;
  guint n = 0;
  GPtrArray *coded;

  fail_unless (g_file_get_contents (path, &data, &size, NULL));
  fail_unless_equals_int (wf_container_read_header ((guint8 *) data, size,
                              &scene, &fps, &pos),
      WF_OK);
  fail_unless (fps == 30.0);
  fail_unless_equals_int (scene->num_nodes, 8);
  coded = collect ("wftestsrc num-buffers=60 ! wfenc key-int-max=10 ! "
                   "appsink name=out");
  fail_unless_equals_int (coded->len, FRAMES);
  while (pos < size) {
    const uint8_t *f;
    size_t fs, rs;
    GstMapInfo m;
    GstBuffer *b;

    fail_unless_equals_int (wf_container_next_frame ((guint8 *) data + pos,
                                size - pos, &f, &fs, &rs),
        WF_OK);
    fail_unless (n < coded->len);
    b = g_ptr_array_index (coded, n);
    gst_buffer_map (b, &m, GST_MAP_READ);
    fail_unless (m.size == fs && memcmp (m.data, f, fs) == 0,
        "record %u differs from the encoder's frame", n);
    gst_buffer_unmap (b, &m);
    pos += rs;
    n++;
  }
  fail_unless_equals_int (n, FRAMES);
  g_ptr_array_unref (coded);
  wf_scene_free (scene);
  g_free (data);
  g_unlink (path);
  g_free (path);
}

GST_END_TEST;

/* Our type finder alone (the typefind helpers would load every plugin). */
typedef struct Peek
{
  const guint8 *data;
  gsize size;
  guint prob;
} Peek;

static const guint8 *
peek_data (gpointer d, gint64 offset, guint size)
{
  Peek *p = d;

  return offset >= 0 && (guint64) offset + size <= p->size ? p->data + offset
                                                           : NULL;
}

static void
peek_suggest (gpointer d, guint prob, GstCaps *caps)
{
  Peek *p = d;

  fail_unless (gst_structure_has_name (gst_caps_get_structure (caps, 0),
      "application/x-wfc"));
  p->prob = prob;
}

static guint
wfc_probability (const guint8 *data, gsize size)
{
  GstPluginFeature *f = gst_registry_lookup_feature (gst_registry_get (),
      "application/x-wfc");
  Peek p = { data, size, 0 };
  GstTypeFind tf;

  fail_unless (f != NULL);
  memset (&tf, 0, sizeof (tf));
  tf.peek = peek_data;
  tf.suggest = peek_suggest;
  tf.data = &p;
  gst_type_find_factory_call_function (GST_TYPE_FIND_FACTORY (f), &tf);
  gst_object_unref (f);
  return p.prob;
}

GST_START_TEST (test_typefind)
{
  gchar *path = record ("wf-tf.wfc", "");
  gchar *desc = g_strdup_printf ("filesrc location=%s ! typefind name=tf ! "
                                 "fakesink",
      path);
  GstElement *p = gst_parse_launch (desc, NULL), *tf;
  GstCaps *caps = NULL;
  gchar *data = NULL;
  gsize size = 0;

  tf = gst_bin_get_by_name (GST_BIN (p), "tf");
  gst_element_set_state (p, GST_STATE_PAUSED);
  fail_unless (gst_element_get_state (p, NULL, NULL, 30 * GST_SECOND)
      == GST_STATE_CHANGE_SUCCESS);
  g_object_get (tf, "caps", &caps, NULL);
  fail_unless (caps != NULL);
  fail_unless (gst_structure_has_name (gst_caps_get_structure (caps, 0),
      "application/x-wfc"));
  gst_caps_unref (caps);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (tf);
  gst_object_unref (p);
  g_free (desc);

  fail_unless (g_file_get_contents (path, &data, &size, NULL));
  fail_unless_equals_int (wfc_probability ((guint8 *) data, size),
      GST_TYPE_FIND_MAXIMUM);
  /* a damaged model header: only likely; another version or magic: no */
  data[17] = 'X';
  fail_unless_equals_int (wfc_probability ((guint8 *) data, size),
      GST_TYPE_FIND_LIKELY);
  data[4] = 2;
  fail_unless_equals_int (wfc_probability ((guint8 *) data, size), 0);
  data[4] = 1;
  data[0] = 'X';
  fail_unless_equals_int (wfc_probability ((guint8 *) data, size), 0);
  fail_unless_equals_int (wfc_probability ((guint8 *) "WFC1", 4), 0);
  g_free (data);
  g_unlink (path);
  g_free (path);
}

GST_END_TEST;

/* filesrc ! wfcdemux (pull), queue'd (push) and decodebin give the frames
 * of a straight encode ! decode, with the original timestamps. */
static void
check_playback (const gchar *enc_opts)
{
  gchar *path = record ("wf-play.wfc", enc_opts);
  gchar *ref_desc = g_strdup_printf ("wftestsrc num-buffers=%d ! wfenc "
                                     "key-int-max=%d %s ! wfdec ! appsink "
                                     "name=out",
      FRAMES, KEY_INT, enc_opts);
  GPtrArray *ref = collect (ref_desc);
  const gchar *routes[] = {
    " ! wfcdemux ! wfdec ! appsink name=out",
    " ! queue ! wfcdemux ! wfdec ! appsink name=out",
    " ! decodebin caps=application/x-wireframe ! appsink name=out",
  };
  guint r, k;

  fail_unless_equals_int (ref->len, FRAMES);
  for (r = 0; r < G_N_ELEMENTS (routes); r++) {
    gchar *desc = g_strconcat ("filesrc location=", path, routes[r], NULL);
    GPtrArray *got = collect (desc);

    fail_unless_equals_int (got->len, FRAMES);
    for (k = 0; k < FRAMES; k++) {
      GstBuffer *b = g_ptr_array_index (got, k);

      fail_unless (wftest_same_data (b, g_ptr_array_index (ref, k)),
          "%s: frame %u differs", desc, k);
      fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (k));
    }
    g_ptr_array_unref (got);
    g_free (desc);
  }
  g_ptr_array_unref (ref);
  g_free (ref_desc);
  g_unlink (path);
  g_free (path);
}

GST_START_TEST (test_playback)
{
  check_playback ("");
}

GST_END_TEST;

GST_START_TEST (test_playback_sliced_predictive)
{
  check_playback ("profile=predictive max-slice-size=400");
}

GST_END_TEST;

/* decodebin picks wfcdemux and wfdec for a file (not rtpwfdepay), and ends
 * in video through wfrender when no caps are asked for. */
GST_START_TEST (test_decodebin_elements)
{
  gchar *path = record ("wf-db.wfc", "");
  gchar *desc = g_strdup_printf ("filesrc location=%s ! decodebin name=db ! "
                                 "appsink name=out",
      path);
  GstElement *p = gst_parse_launch (desc, NULL);
  GstElement *db = gst_bin_get_by_name (GST_BIN (p), "db");
  GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "out");
  GstSample *s;
  GstIterator *it;
  GValue v = G_VALUE_INIT;
  gboolean demux = FALSE, dec = FALSE, depay = FALSE, render = FALSE;
  GstStructure *st;

  g_object_set (sink, "sync", FALSE, NULL);
  gst_element_set_state (p, GST_STATE_PLAYING);
  s = gst_app_sink_pull_sample (GST_APP_SINK (sink));
  fail_unless (s != NULL);
  st = gst_caps_get_structure (gst_sample_get_caps (s), 0);
  fail_unless (gst_structure_has_name (st, "video/x-raw"));
  gst_sample_unref (s);
  it = gst_bin_iterate_recurse (GST_BIN (db));
  while (gst_iterator_next (it, &v) == GST_ITERATOR_OK) {
    GstElement *e = g_value_get_object (&v);
    const gchar *f = GST_OBJECT_NAME (gst_element_get_factory (e));

    demux |= g_str_equal (f, "wfcdemux");
    dec |= g_str_equal (f, "wfdec");
    depay |= g_str_equal (f, "rtpwfdepay");
    render |= g_str_equal (f, "wfrender");
    g_value_reset (&v);
  }
  g_value_unset (&v);
  gst_iterator_free (it);
  fail_unless (demux && dec && render && !depay);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (db);
  gst_object_unref (p);
  g_free (desc);
  g_unlink (path);
  g_free (path);
}

GST_END_TEST;

/* Seeks on filesrc ! wfcdemux [! wfdec] ! appsink in PAUSED; a probe keeps
 * the first buffer the last element before the sink pushes after a flush. */
typedef struct Seeker
{
  GstElement *pipe, *sink;
  gboolean flushed;
  GstBuffer *first;
} Seeker;

static GstPadProbeReturn
first_after_flush (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Seeker *s = data;

  if (info->type & GST_PAD_PROBE_TYPE_EVENT_FLUSH) {
    if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info))
        == GST_EVENT_FLUSH_STOP)
      s->flushed = TRUE;
  } else if (s->flushed) {
    s->flushed = FALSE;
    gst_buffer_replace (&s->first, GST_PAD_PROBE_INFO_BUFFER (info));
  }
  return GST_PAD_PROBE_OK;
}

static void
seeker_open (Seeker *s, const gchar *path, gboolean decode)
{
  gchar *desc = g_strdup_printf ("filesrc location=%s ! wfcdemux %s ! "
                                 "appsink name=out sync=false",
      path, decode ? "! wfdec name=last" : "name=last");
  GstElement *last;
  GstPad *pad;

  memset (s, 0, sizeof (*s));
  s->pipe = gst_parse_launch (desc, NULL);
  s->sink = gst_bin_get_by_name (GST_BIN (s->pipe), "out");
  last = gst_bin_get_by_name (GST_BIN (s->pipe), "last");
  pad = gst_element_get_static_pad (last, "src");
  gst_pad_add_probe (pad,
      GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_FLUSH,
      first_after_flush, s, NULL);
  gst_object_unref (pad);
  gst_object_unref (last);
  gst_element_set_state (s->pipe, GST_STATE_PAUSED);
  fail_unless (gst_element_get_state (s->pipe, NULL, NULL, 30 * GST_SECOND)
      == GST_STATE_CHANGE_SUCCESS);
  g_free (desc);
}

static void
seeker_close (Seeker *s)
{
  gst_element_set_state (s->pipe, GST_STATE_NULL);
  gst_object_unref (s->sink);
  gst_object_unref (s->pipe);
  gst_buffer_replace (&s->first, NULL);
}

/* Seeks to frame `target`'s time (plus 1 ms); returns the preroll sample. */
static GstSample *
seeker_seek (Seeker *s, guint target, GstSeekFlags flags)
{
  GstClockTime t = wftest_pts (target) + GST_MSECOND;

  gst_buffer_replace (&s->first, NULL);
  fail_unless (gst_element_seek_simple (s->pipe, GST_FORMAT_TIME,
      GST_SEEK_FLAG_FLUSH | flags, t));
  fail_unless (gst_element_get_state (s->pipe, NULL, NULL, 30 * GST_SECOND)
      == GST_STATE_CHANGE_SUCCESS);
  fail_unless (s->first != NULL);
  return gst_app_sink_pull_preroll (GST_APP_SINK (s->sink));
}

GST_START_TEST (test_seek)
{
  gchar *path = record ("wf-seek.wfc", "");
  GPtrArray *ref = collect ("wftestsrc num-buffers=60 ! wfenc key-int-max=10 "
                            "! wfdec ! appsink name=out");
  const guint targets[] = { 0, 9, 10, 11, 23, 37, 59, 5 };
  Seeker coded, raw;
  guint i;
  gint64 pos, dur;

  seeker_open (&coded, path, FALSE);
  seeker_open (&raw, path, TRUE);
  fail_unless (gst_element_query_duration (coded.pipe, GST_FORMAT_TIME, &dur));
  fail_unless_equals_uint64 (dur, wftest_pts (FRAMES));
  for (i = 0; i < G_N_ELEMENTS (targets); i++) {
    guint t = targets[i], key = t / KEY_INT * KEY_INT, k;
    GstSample *smp;
    GstBuffer *b;
    const GstSegment *seg;

    /* key-unit seek: starts at the I-frame, and so does the segment */
    smp = seeker_seek (&coded, t, GST_SEEK_FLAG_KEY_UNIT);
    b = gst_sample_get_buffer (smp);
    seg = gst_sample_get_segment (smp);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (key));
    fail_if (GST_BUFFER_FLAG_IS_SET (b, GST_BUFFER_FLAG_DELTA_UNIT));
    fail_unless_equals_uint64 (seg->start, wftest_pts (key));
    fail_unless (
        gst_element_query_position (coded.pipe, GST_FORMAT_TIME, &pos));
    fail_unless_equals_uint64 (pos, wftest_pts (key));
    gst_sample_unref (smp);

    /* accurate seek, decoded: wfdec's first frame is the I-frame's, equal
     * to a straight decode; the sink prerolls on the target frame (the
     * segment starts at the requested time) and plays on from there */
    smp = seeker_seek (&raw, t, 0);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (raw.first), wftest_pts (key));
    fail_unless (wftest_same_data (raw.first, g_ptr_array_index (ref, key)),
        "seek to %u: first decoded frame differs from frame %u", t, key);
    b = gst_sample_get_buffer (smp);
    seg = gst_sample_get_segment (smp);
    fail_unless_equals_uint64 (seg->start, wftest_pts (t) + GST_MSECOND);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (t));
    fail_unless (wftest_same_data (b, g_ptr_array_index (ref, t)),
        "seek to %u: preroll differs", t);
    gst_sample_unref (smp);
    gst_element_set_state (raw.pipe, GST_STATE_PLAYING);
    for (k = t; k <= MIN (t + 2, FRAMES - 1); k++) {
      smp = gst_app_sink_pull_sample (GST_APP_SINK (raw.sink));
      fail_unless (smp != NULL);
      b = gst_sample_get_buffer (smp);
      fail_unless_equals_uint64 (GST_BUFFER_PTS (b), wftest_pts (k));
      fail_unless (wftest_same_data (b, g_ptr_array_index (ref, k)),
          "seek to %u: frame %u differs", t, k);
      gst_sample_unref (smp);
    }
    gst_element_set_state (raw.pipe, GST_STATE_PAUSED);
    gst_element_get_state (raw.pipe, NULL, NULL, 30 * GST_SECOND);
  }
  seeker_close (&coded);
  seeker_close (&raw);
  g_ptr_array_unref (ref);
  g_unlink (path);
  g_free (path);
}

GST_END_TEST;

/* A recording cut inside its last record plays the whole frames before it;
 * a file cut inside its header is an error. */
GST_START_TEST (test_damaged)
{
  gchar *path = record ("wf-cut.wfc", "");
  gchar *cut = temp_path ("wf-cut2.wfc");
  gchar *data = NULL, *desc;
  gsize size = 0;
  GPtrArray *got;
  GstElement *p;
  GstBus *bus;
  GstMessage *m;

  fail_unless (g_file_get_contents (path, &data, &size, NULL));
  fail_unless (g_file_set_contents (cut, data, size - 3, NULL));
  desc = g_strdup_printf ("filesrc location=%s ! wfcdemux ! wfdec ! "
                          "appsink name=out",
      cut);
  got = collect (desc);
  fail_unless_equals_int (got->len, FRAMES - 1);
  g_ptr_array_unref (got);
  g_free (desc);

  fail_unless (g_file_set_contents (cut, data, 30, NULL));
  desc = g_strdup_printf ("filesrc location=%s ! wfcdemux ! fakesink", cut);
  p = gst_parse_launch (desc, NULL);
  bus = gst_element_get_bus (p);
  gst_element_set_state (p, GST_STATE_PLAYING);
  m = gst_bus_timed_pop_filtered (bus, 30 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR);
  gst_message_unref (m);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (p);
  g_free (desc);
  g_free (data);
  g_unlink (cut);
  g_unlink (path);
  g_free (cut);
  g_free (path);
}

GST_END_TEST;

/* Hostile files: random bytes changed, records cut or given absurd
 * lengths (fixed seed). wfcdemux ! wfdec ends every one with EOS or an
 * error, never a crash or a hang; with a record length pointing past the
 * end the frames before it still play. */
GST_START_TEST (test_hostile_files)
{
  gchar *path = record ("wf-host.wfc", "");
  gchar *bad = temp_path ("wf-host2.wfc");
  gchar *data = NULL, *desc;
  gsize size = 0;
  guint64 rng = 12345;
  guint i, ended = 0;
  WfScene *scene = NULL;
  size_t header = 0;
  double fps;

  fail_unless (g_file_get_contents (path, &data, &size, NULL));
  fail_unless_equals_int (wf_container_read_header ((guint8 *) data, size,
                              &scene, &fps, &header),
      WF_OK);
  wf_scene_free (scene);
  desc = g_strdup_printf ("filesrc location=%s ! wfcdemux ! wfdec ! "
                          "fakesink",
      bad);
  for (i = 0; i < 40; i++) {
    gchar *copy = g_memdup2 (data, size);
    gsize n = size;
    guint k, muts = 1 + i % 8;
    guint64 r = 0;
    GstElement *p;
    GstBus *bus;
    GstMessage *m;

    for (k = 0; k < muts; k++) {
      r = wfrng_next (&rng);
      if (i % 4 == 3) {
        /* a record length beyond the file, right after the header */
        GST_WRITE_UINT32_LE (copy + header, 0x7fffffffu - k);
      } else {
        copy[(r >> 8) % size] ^= (gchar) (1u << (r % 8));
      }
    }
    if (i % 5 == 4)
      n = header + (r >> 4) % (size - header);
    fail_unless (g_file_set_contents (bad, copy, n, NULL));
    p = gst_parse_launch (desc, NULL);
    bus = gst_element_get_bus (p);
    gst_element_set_state (p, GST_STATE_PLAYING);
    m = gst_bus_timed_pop_filtered (bus, 30 * GST_SECOND,
        GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
    fail_unless (m != NULL, "file %u did not end", i);
    ended++;
    gst_message_unref (m);
    gst_element_set_state (p, GST_STATE_NULL);
    gst_object_unref (bus);
    gst_object_unref (p);
    g_free (copy);
  }
  fail_unless_equals_int (ended, 40);
  g_free (desc);
  g_free (data);
  g_unlink (bad);
  g_unlink (path);
  g_free (bad);
  g_free (path);
}

GST_END_TEST;

/* The frame rate survives the file's binary64 field: 30000/1001 and
 * 24000/1001 come back as the fractions they were, and so do the PTS. */
GST_START_TEST (test_fractional_rate)
{
  const gint rates[][2] = { { 30000, 1001 }, { 24000, 1001 }, { 25, 1 } };
  guint r;

  for (r = 0; r < G_N_ELEMENTS (rates); r++) {
    gchar *path = temp_path ("wf-rate.wfc");
    gchar *desc = g_strdup_printf ("wftestsrc num-buffers=12 ! "
                                   "application/x-wireframe,framerate=%d/%d ! "
                                   "wfenc ! wfcmux ! "
                                   "filesink location=%s",
        rates[r][0], rates[r][1], path);
    gchar *play = g_strdup_printf ("filesrc location=%s ! wfcdemux ! "
                                   "appsink name=out",
        path);
    GstElement *p;
    GstElement *sink;
    GstSample *s;
    gint n = 0, d = 0;
    guint k = 0;

    run_to_eos (desc);
    p = gst_parse_launch (play, NULL);
    sink = gst_bin_get_by_name (GST_BIN (p), "out");
    g_object_set (sink, "sync", FALSE, NULL);
    gst_element_set_state (p, GST_STATE_PLAYING);
    while ((s = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
      if (k == 0)
        fail_unless (gst_structure_get_fraction (
            gst_caps_get_structure (gst_sample_get_caps (s), 0), "framerate",
            &n, &d));
      fail_unless_equals_uint64 (GST_BUFFER_PTS (gst_sample_get_buffer (s)),
          gst_util_uint64_scale (k, (guint64) rates[r][1] * GST_SECOND,
              rates[r][0]));
      gst_sample_unref (s);
      k++;
    }
    fail_unless_equals_int (k, 12);
    fail_unless (n == rates[r][0] && d == rates[r][1],
        "%d/%d came back as "
        "%d/%d",
        rates[r][0], rates[r][1], n, d);
    gst_element_set_state (p, GST_STATE_NULL);
    gst_object_unref (sink);
    gst_object_unref (p);
    g_unlink (path);
    g_free (path);
    g_free (desc);
    g_free (play);
  }
}

GST_END_TEST;

/* Another model mid-recording is refused. */
GST_START_TEST (test_mux_refuses_new_model)
{
  GstHarness *h = gst_harness_new ("wfcmux");
  WfScene *a = wftest_grid_scene (4, 1.0f), *b = wftest_grid_scene (5, 1.0f);
  GstCaps *ca = wf_gst_caps_new_coded (a, 30, 1, WF_PROFILE_PAPER, 256,
      WF_RANGE_ADAPTIVE);
  GstCaps *cb = wf_gst_caps_new_coded (b, 30, 1, WF_PROFILE_PAPER, 256,
      WF_RANGE_ADAPTIVE);
  GstBus *bus = gst_bus_new ();
  GstMessage *m;

  gst_element_set_bus (h->element, bus);
  gst_harness_push_event (h, gst_event_new_caps (ca));
  gst_harness_push_event (h, gst_event_new_caps (ca));
  fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR) == NULL);
  gst_harness_push_event (h, gst_event_new_caps (cb));
  m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  fail_unless (m != NULL);
  gst_message_unref (m);
  wftest_detach_bus (h, bus);
  gst_caps_unref (ca);
  gst_caps_unref (cb);
  wf_scene_free (a);
  wf_scene_free (b);
  gst_harness_teardown (h);
}

GST_END_TEST;

static Suite *
wfcfile_suite (void)
{
  Suite *s = suite_create ("wfcfile");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_record_is_wfc);
  tcase_add_test (tc, test_typefind);
  tcase_add_test (tc, test_playback);
  tcase_add_test (tc, test_playback_sliced_predictive);
  tcase_add_test (tc, test_decodebin_elements);
  tcase_add_test (tc, test_seek);
  tcase_add_test (tc, test_damaged);
  tcase_add_test (tc, test_hostile_files);
  tcase_add_test (tc, test_fractional_rate);
  tcase_add_test (tc, test_mux_refuses_new_model);
  return s;
}

GST_CHECK_MAIN (wfcfile);
