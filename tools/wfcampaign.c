/*
 * wfcampaign: a hostile campaign against the receiver. Every case builds a
 * clean stream, damages it, runs it and checks the receiver survived and
 * came back, against a clean run of the same stream:
 *
 *   coded   mutated coded streams into wfdec (bit flips, truncations,
 *           garbage, drops, duplicates, swaps, timestamp jumps, forged
 *           frames of another model or with garbage bodies)
 *   rtp     the same stream paid by rtpwfpay (config before every I-frame),
 *           packets damaged or forged (22-byte frames of another model,
 *           configs of another model), into rtpwfdepay ! wfdec
 *   rtpts   forged 22-byte frames of another model with an RTP timestamp
 *           up to 99 frames ahead (the depayloader's timestamp handling;
 *           not in the default areas)
 *   caps    hostile caps into wfdec: frame rates up to 2^31-1, models
 *           beyond the limits, broken codec_data, lying vertex counts
 *   files   hostile mesh files through wf_mesh_read (what wfcodec and wfsrc
 *           use): garbage coordinates, bad or empty faces, truncations
 *   wfc     mutated .wfc containers through the core's reader and decoder
 *
 * A case fails when the receiver posts an error, does not reach EOS within
 * a bound, emits a number of frames other than the timeline's, or (coded,
 * rtp) its output differs from the clean decode after the first I-frame
 * that follows the damage; "recovered" counts the damaged runs whose output
 * then matched. Files fail when a file that is known bad loads, or a
 * refusal does not name the file. Deterministic from --seed.
 *
 *   wfcampaign [--seconds S | --cases N] [--seed N] [--areas a,b,..]
 *              [--worst-config] [--verbose]
 *
 * --cases N runs N cases per area (the suite runs a short version);
 * --seconds S runs rounds over all areas for about S seconds. Progress goes
 * to stderr, the summary table to stdout. Exit 1 when any case failed.
 * --worst-config decodes 10 s of the costliest stream the default limits
 * accept (262144 vertices at 240 fps, every frame an I-frame) and prints
 * what it took (measure it with /usr/bin/time -v).
 */
#include <gst/gst.h>
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/rtp/rtp.h>
#include <glib/gstdio.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "wireframe.h"
#include "wfcaps.h"
#include "wfmeshio.h"

#define N_FRAMES 40
#define KEY_INT 10
#define FPS 30
#define RUN_TIMEOUT (30 * GST_SECOND)

typedef enum
{
  AREA_CODED,
  AREA_RTP,
  AREA_RTPTS,
  AREA_CAPS,
  AREA_FILES,
  AREA_WFC,
  N_AREAS
} Area;

static const gchar *area_names[N_AREAS] = { "coded", "rtp", "rtpts", "caps",
  "files", "wfc" };

typedef struct
{
  guint64 cases, failures, recovered, refused;
} Tally;

static Tally tally[N_AREAS];
static gboolean verbose;

/* xorshift64*: the campaign's own deterministic generator */
static guint64
rnd (guint64 *s)
{
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return *s * 0x2545F4914F6CDD1DULL;
}

static guint
rnd_below (guint64 *s, guint n)
{
  return n ? (guint) (rnd (s) % n) : 0;
}

static void
fail_case (Area a, guint64 seed, const gchar *what, const gchar *detail)
{
  tally[a].failures++;
  g_printerr ("FAIL %s seed %" G_GUINT64_FORMAT " %s: %s\n", area_names[a],
      seed, what, detail);
}

/* ------------------------------------------------------------ streams */

typedef struct
{
  WfScene *scene;
  GstCaps *caps;     /* coded caps */
  GPtrArray *frames; /* GstBuffer, coded, with PTS/offset */
  GstCaps *rtp_caps;
  GPtrArray *packets;        /* GstBuffer RTP */
  guint nf;                  /* floats per frame */
  GArray *clean;             /* clean decode, N_FRAMES * nf floats */
  GstBuffer *foreign_config; /* RTP config packet(s) of another model */
} Stream;

static GstBuffer *
frame_buffer (const guint8 *data, gsize size, guint k, gboolean key)
{
  GstBuffer *b = gst_buffer_new_memdup (data, size);

  GST_BUFFER_PTS (b) = gst_util_uint64_scale (k, GST_SECOND, FPS);
  GST_BUFFER_DURATION (b) = gst_util_uint64_scale (k + 1, GST_SECOND, FPS)
      - GST_BUFFER_PTS (b);
  GST_BUFFER_OFFSET (b) = k;
  GST_BUFFER_OFFSET_END (b) = k + 1;
  if (!key)
    GST_BUFFER_FLAG_SET (b, GST_BUFFER_FLAG_DELTA_UNIT);
  return b;
}

/* Codes n frames of a synthetic pattern with the core encoder. */
static GPtrArray *
encode (const WfScene *scene, WfSynth *synth, guint n, guint key_int,
    guint64 frame0)
{
  WfEncoderParams p;
  WfEncoder *enc;
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  float *frame = g_new (float, 3 * (gsize) scene->num_vertices);
  guint8 *coded;
  gsize cap;
  guint k;
  int st;

  wf_encoder_params_default (&p);
  p.key_int = key_int;
  p.range_mode = WF_RANGE_ADAPTIVE;
  enc = wf_encoder_new (scene, &p, &st);
  g_assert (enc);
  cap = wf_encoder_frame_bound (enc);
  coded = g_malloc (cap);
  for (k = 0; k < n; k++) {
    size_t w = 0;
    WfFrameInfo info;

    wf_synth_frame (synth, frame0 + k, frame);
    st = wf_encoder_encode (enc, frame, coded, cap, &w, &info);
    g_assert (st == WF_OK);
    g_ptr_array_add (out, frame_buffer (coded, w, k, info.type == WF_FRAME_I));
  }
  g_free (coded);
  g_free (frame);
  wf_encoder_free (enc);
  return out;
}

/* ---------------------------------------------------------- running */

typedef struct
{
  gboolean count_only; /* keep no frame data */
  guint frames;
  GArray *data; /* floats */
  GArray *pts;
  guint errors, warnings;
  gboolean eos, timeout;
  gchar *error;
} Run;

static void
run_clear (Run *r)
{
  if (r->data)
    g_array_unref (r->data);
  if (r->pts)
    g_array_unref (r->pts);
  g_free (r->error);
  memset (r, 0, sizeof (*r));
}

static GstFlowReturn
on_sample (GstAppSink *sink, gpointer user)
{
  Run *r = user;
  GstSample *s = gst_app_sink_pull_sample (sink);
  GstBuffer *b = gst_sample_get_buffer (s);
  GstMapInfo map;
  GstClockTime pts = GST_BUFFER_PTS (b);

  r->frames++;
  if (!r->count_only) {
    gst_buffer_map (b, &map, GST_MAP_READ);
    g_array_append_vals (r->data, map.data, map.size / sizeof (float));
    gst_buffer_unmap (b, &map);
    g_array_append_val (r->pts, pts);
  }
  gst_sample_unref (s);
  return GST_FLOW_OK;
}

/* appsrc (caps) ! middle ! appsink, all of bufs then EOS; waits for EOS or
 * an error (bounded). */
static void
run_pipeline (const gchar *middle, GstCaps *caps, GPtrArray *bufs,
    GPtrArray *caps_changes, Run *r)
{
  gchar *desc = g_strdup_printf ("appsrc name=src format=time ! %s ! "
                                 "appsink name=sink sync=false",
      middle);
  GError *err = NULL;
  GstElement *pipe = gst_parse_launch (desc, &err);
  GstElement *src, *sink;
  GstAppSinkCallbacks cb = { 0 };
  GstBus *bus;
  guint i;
  gboolean count_only = r->count_only;

  g_free (desc);
  memset (r, 0, sizeof (*r));
  r->count_only = count_only;
  r->data = g_array_new (FALSE, FALSE, sizeof (float));
  r->pts = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  g_assert (pipe && !err);
  src = gst_bin_get_by_name (GST_BIN (pipe), "src");
  sink = gst_bin_get_by_name (GST_BIN (pipe), "sink");
  g_object_set (src, "caps", caps, "max-bytes", (guint64) 0, NULL);
  cb.new_sample = on_sample;
  gst_app_sink_set_callbacks (GST_APP_SINK (sink), &cb, r, NULL);
  gst_element_set_state (pipe, GST_STATE_PLAYING);
  for (i = 0; i < bufs->len; i++) {
    GstCaps *c = caps_changes ? g_ptr_array_index (caps_changes, i) : NULL;

    if (c)
      g_object_set (src, "caps", c, NULL);
    gst_app_src_push_buffer (GST_APP_SRC (src),
        gst_buffer_ref (g_ptr_array_index (bufs, i)));
  }
  gst_app_src_end_of_stream (GST_APP_SRC (src));
  bus = gst_element_get_bus (pipe);
  for (;;) {
    GstMessage *m = gst_bus_timed_pop_filtered (bus,
        count_only ? GST_CLOCK_TIME_NONE : RUN_TIMEOUT,
        GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_WARNING);

    if (!m) {
      r->timeout = TRUE;
      break;
    }
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_WARNING) {
      r->warnings++;
      gst_message_unref (m);
      continue;
    }
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
      GError *e = NULL;

      gst_message_parse_error (m, &e, NULL);
      r->errors++;
      r->error = g_strdup_printf ("%s: %s", GST_OBJECT_NAME (m->src),
          e->message);
      g_clear_error (&e);
    } else {
      r->eos = TRUE;
    }
    gst_message_unref (m);
    break;
  }
  gst_object_unref (bus);
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (sink);
  gst_object_unref (pipe);
}

/* Pays the coded frames: RTP packets and caps. */
static void
pay (Stream *s)
{
  GstElement *pipe;
  GError *err = NULL;
  GstElement *src, *sink;
  GstSample *smp;
  guint i;

  pipe = gst_parse_launch ("appsrc name=src format=time ! rtpwfpay "
                           "config-interval=-1 ssrc=1234 seqnum-offset=100 "
                           "timestamp-offset=0 ! "
                           "appsink name=sink sync=false",
      &err);
  g_assert (pipe && !err);
  src = gst_bin_get_by_name (GST_BIN (pipe), "src");
  sink = gst_bin_get_by_name (GST_BIN (pipe), "sink");
  g_object_set (src, "caps", s->caps, NULL);
  gst_element_set_state (pipe, GST_STATE_PLAYING);
  for (i = 0; i < s->frames->len; i++)
    gst_app_src_push_buffer (GST_APP_SRC (src),
        gst_buffer_ref (g_ptr_array_index (s->frames, i)));
  gst_app_src_end_of_stream (GST_APP_SRC (src));
  s->packets = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  while ((smp = gst_app_sink_pull_sample (GST_APP_SINK (sink)))) {
    GstBuffer *b = gst_sample_get_buffer (smp);

    if (!s->rtp_caps)
      s->rtp_caps = gst_caps_copy (gst_sample_get_caps (smp));
    g_ptr_array_add (s->packets, gst_buffer_ref (b));
    gst_sample_unref (smp);
  }
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (sink);
  gst_object_unref (pipe);
}

static void
stream_init (Stream *s, WfPattern pattern, guint size)
{
  WfSynth *synth = wf_synth_new (pattern, size, 7, FPS, NULL);
  Run r = { 0 };

  memset (s, 0, sizeof (*s));
  s->scene = wf_scene_new ();
  {
    /* a copy the stream owns (the synth's dies with it) */
    const WfScene *sc = wf_synth_scene (synth);
    guint32 n;

    for (n = 0; n < sc->num_nodes; n++) {
      const WfNode *nd = &sc->nodes[n];

      wf_scene_add_node (s->scene, nd->name, nd->num_vertices, nd->positions,
          nd->num_faces, nd->face_start, nd->face_index);
    }
  }
  s->nf = 3 * s->scene->num_vertices;
  s->caps = wf_gst_caps_new_coded (s->scene, FPS, 1, WF_PROFILE_PAPER, 256,
      WF_RANGE_ADAPTIVE);
  s->frames = encode (s->scene, synth, N_FRAMES, KEY_INT, 0);
  wf_synth_free (synth);
  pay (s);
  run_pipeline ("wfdec", s->caps, s->frames, NULL, &r);
  g_assert (r.eos && r.pts->len == N_FRAMES);
  s->clean = g_array_ref (r.data);
  run_clear (&r);
  {
    /* the config packet of another model (a cloth), as a forger would
     * replay one from another stream */
    WfSynth *other = wf_synth_new (WF_PATTERN_CLOTH, 200, 3, FPS, NULL);
    Stream o;

    memset (&o, 0, sizeof (o));
    o.scene = (WfScene *) wf_synth_scene (other);
    o.caps = wf_gst_caps_new_coded (o.scene, FPS, 1, WF_PROFILE_PAPER, 256,
        WF_RANGE_ADAPTIVE);
    o.frames = encode (o.scene, other, 1, KEY_INT, 0);
    pay (&o);
    s->foreign_config = gst_buffer_ref (g_ptr_array_index (o.packets, 0));
    g_ptr_array_unref (o.packets);
    g_ptr_array_unref (o.frames);
    gst_caps_unref (o.caps);
    gst_caps_unref (o.rtp_caps);
    wf_synth_free (other);
  }
}

/* The first I-frame index at or after k (N_FRAMES when none). */
static guint
next_key (guint k)
{
  guint i = (k + KEY_INT - 1) / KEY_INT * KEY_INT;

  return i < N_FRAMES ? i : N_FRAMES;
}

/* Checks a run against the clean decode from frame `from` on. With
 * `tail` the output may be shifted (timeline restarts): its last frames
 * must equal the clean run's last ones. */
static gboolean
check_run (Area a, guint64 seed, const gchar *what, const Stream *s,
    const Run *r, guint from, gboolean tail, gboolean exact_count)
{
  guint n = r->pts->len, k;
  gchar *d;

  if (r->errors) {
    fail_case (a, seed, what, r->error);
    return FALSE;
  }
  if (r->timeout || !r->eos) {
    fail_case (a, seed, what, "no EOS");
    return FALSE;
  }
  if (exact_count && n != N_FRAMES) {
    d = g_strdup_printf ("%u frames out, the timeline has %u", n, N_FRAMES);
    fail_case (a, seed, what, d);
    g_free (d);
    return FALSE;
  }
  if (n > 4 * N_FRAMES + 300) {
    d = g_strdup_printf ("%u frames out of %u in", n, N_FRAMES);
    fail_case (a, seed, what, d);
    g_free (d);
    return FALSE;
  }
  if (from >= N_FRAMES)
    return TRUE;
  for (k = from; k < N_FRAMES; k++) {
    guint o = tail ? n - (N_FRAMES - k) : k;

    if ((tail && n < N_FRAMES - k) || o >= n
        || memcmp (&g_array_index (r->data, float, (gsize) o * s->nf),
               &g_array_index (s->clean, float, (gsize) k * s->nf),
               s->nf * sizeof (float))
            != 0) {
      d = g_strdup_printf ("frame %u differs from the clean decode after the "
                           "I-frame %u (%u frames out)",
          k, from, n);
      fail_case (a, seed, what, d);
      g_free (d);
      return FALSE;
    }
  }
  tally[a].recovered++;
  return TRUE;
}

/* ------------------------------------------------------------ coded */

static void
flip_bits (GstBuffer **b, guint64 *rs, guint bits)
{
  GstMapInfo map;
  guint i;

  *b = gst_buffer_make_writable (*b);
  {
    GstBuffer *c = gst_buffer_copy_deep (*b);

    gst_buffer_unref (*b);
    *b = c;
  }
  gst_buffer_map (*b, &map, GST_MAP_WRITE);
  for (i = 0; i < bits && map.size; i++) {
    guint bit = rnd_below (rs, (guint) map.size * 8);

    map.data[bit / 8] ^= (guint8) (1u << (bit % 8));
  }
  gst_buffer_unmap (*b, &map);
}

static void
case_coded (Stream *s, guint64 seed)
{
  guint64 rs = seed * 0x9E3779B97F4A7C15ULL + 1;
  GPtrArray *b = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  guint kind = rnd_below (&rs, 9), k, at = 1 + rnd_below (&rs, N_FRAMES - 2);
  guint damaged = at;
  gboolean tail = FALSE, exact = TRUE;
  const gchar *what[] = { "bit flips", "truncation", "garbage body", "drop",
    "duplicate", "swap", "foreign frame", "forged garbage frame",
    "timestamp jump" };
  Run r = { 0 };

  for (k = 0; k < N_FRAMES; k++)
    g_ptr_array_add (b, gst_buffer_ref (g_ptr_array_index (s->frames, k)));
  switch (kind) {
    case 0:
      flip_bits ((GstBuffer **) &b->pdata[at], &rs, 1 + rnd_below (&rs, 8));
      break;
    case 1: {
      GstBuffer *o = b->pdata[at];

      b->pdata[at] = gst_buffer_copy_region (o, GST_BUFFER_COPY_ALL, 0,
          rnd_below (&rs, (guint) gst_buffer_get_size (o)));
      gst_buffer_unref (o);
      break;
    }
    case 2: {
      GstBuffer *o = gst_buffer_copy_deep (b->pdata[at]);
      GstMapInfo map;
      gsize i;

      gst_buffer_map (o, &map, GST_MAP_WRITE);
      for (i = 5; i < map.size; i++)
        map.data[i] = (guint8) rnd (&rs);
      gst_buffer_unmap (o, &map);
      gst_buffer_unref (b->pdata[at]);
      b->pdata[at] = o;
      break;
    }
    case 3:
      g_ptr_array_remove_index (b, at);
      break;
    case 4:
      g_ptr_array_insert (b, at, gst_buffer_ref (b->pdata[at]));
      break;
    case 5: {
      gpointer t = b->pdata[at];

      b->pdata[at] = b->pdata[at + 1];
      b->pdata[at + 1] = t;
      damaged = at + 1;
      break;
    }
    case 6:
    case 7: {
      /* 22 bytes of a real header, another model's checksum (6) or the
       * right one with garbage (7), at a random time */
      GstBuffer *f = gst_buffer_copy_region (b->pdata[at], GST_BUFFER_COPY_ALL,
          0, MIN (22, gst_buffer_get_size (b->pdata[at])));
      GstMapInfo map;
      gsize i;

      f = gst_buffer_make_writable (f);
      gst_buffer_map (f, &map, GST_MAP_WRITE);
      if (kind == 6)
        map.data[3] ^= (guint8) (1 + rnd_below (&rs, 255));
      /* the header as the real one (table id included: a forger who saw
       * one packet has it), garbage after it */
      for (i = 6; i < map.size; i++)
        map.data[i] = (guint8) rnd (&rs);
      gst_buffer_unmap (f, &map);
      switch (rnd_below (&rs, 3)) {
        case 0:
          break; /* the real frame's time: before it */
        case 1:
          GST_BUFFER_PTS (f) += (1 + rnd_below (&rs, 120)) * GST_SECOND;
          break;
        default:
          GST_BUFFER_PTS (f) = rnd (&rs) % (GST_SECOND * 3600);
          break;
      }
      if (kind == 7 && GST_BUFFER_PTS (f) != GST_BUFFER_PTS (b->pdata[at])) {
        /* garbage can decode (nothing tells it from a frame): then it is
         * a frame of its own, far away, and the timeline restarts twice */
        exact = FALSE;
        tail = TRUE;
      }
      g_ptr_array_insert (b, at, f);
      if (kind == 6)
        damaged = 0; /* refused, takes nothing */
      break;
    }
    case 8: {
      /* all frames from `at` on jump (a restart), forward or back */
      gint64 jump = (rnd_below (&rs, 2) ? 1 : -1)
          * (gint64) (11 + rnd_below (&rs, 3600)) * GST_SECOND;
      guint i;

      for (i = at; i < N_FRAMES; i++) {
        GstBuffer *c = gst_buffer_copy (b->pdata[i]);

        if (jump < 0 && GST_BUFFER_PTS (c) < (GstClockTime) -jump)
          jump = -(gint64) GST_BUFFER_PTS (c);
        GST_BUFFER_PTS (c) += jump;
        gst_buffer_unref (b->pdata[i]);
        b->pdata[i] = c;
      }
      tail = TRUE;
      exact = FALSE;
      /* a step back within max-gap: two frames dropped as late, the
       * third restarts the timeline */
      damaged = at + 2;
      break;
    }
  }
  run_pipeline ("wfdec", s->caps, b, NULL, &r);
  tally[AREA_CODED].cases++;
  if (check_run (AREA_CODED, seed, what[kind], s, &r,
          damaged ? next_key (damaged + 1) : 0, tail, exact)
      && verbose)
    g_printerr ("ok coded %" G_GUINT64_FORMAT " %s\n", seed, what[kind]);
  run_clear (&r);
  g_ptr_array_unref (b);
}

/* ------------------------------------------------------------ rtp */

static guint
packet_frame (GstBuffer *p)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  guint n = 0;

  if (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp)) {
    guint32 ts = gst_rtp_buffer_get_timestamp (&rtp);

    n = (guint) gst_util_uint64_scale_round (ts, FPS, WF_RTP_CLOCK_RATE);
    gst_rtp_buffer_unmap (&rtp);
  }
  return n;
}

static void
renumber (GPtrArray *b)
{
  guint i;

  for (i = 0; i < b->len; i++) {
    GstBuffer *p = gst_buffer_copy_deep (b->pdata[i]);
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;

    if (gst_rtp_buffer_map (p, GST_MAP_WRITE, &rtp)) {
      gst_rtp_buffer_set_seq (&rtp, (guint16) (100 + i));
      gst_rtp_buffer_unmap (&rtp);
    }
    gst_buffer_unref (b->pdata[i]);
    b->pdata[i] = p;
  }
}

static void
case_rtp (Stream *s, guint64 seed, Area area)
{
  guint64 rs = seed * 0xD1B54A32D192ED03ULL + 7;
  GPtrArray *b = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  guint kind = area == AREA_RTPTS ? 4 : rnd_below (&rs, 7), n = s->packets->len,
        k;
  guint at = 1 + rnd_below (&rs, n - 2), damaged;
  gboolean renum = FALSE;
  const gchar *what[] = { "payload bit flips", "packet drop",
    "packet duplicate", "packet swap", "forged 22-byte frame",
    "forged config of another model", "truncated packet" };
  Run r = { 0 };

  for (k = 0; k < n; k++)
    g_ptr_array_add (b, gst_buffer_ref (g_ptr_array_index (s->packets, k)));
  damaged = packet_frame (b->pdata[at]);
  switch (kind) {
    case 0: {
      /* flips in the payload (an RTP header flip is the jitterbuffer's and
       * the depayloader's timestamp business, not wfdec's) */
      GstBuffer *p = gst_buffer_copy_deep (b->pdata[at]);
      GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
      guint i, flips = 1 + rnd_below (&rs, 4);

      gst_rtp_buffer_map (p, GST_MAP_WRITE, &rtp);
      for (i = 0; i < flips; i++) {
        guint len = gst_rtp_buffer_get_payload_len (&rtp);
        guint bit = rnd_below (&rs, len * 8);

        ((guint8 *) gst_rtp_buffer_get_payload (&rtp))[bit / 8] ^= (guint8) (1u
            << (bit % 8));
      }
      gst_rtp_buffer_unmap (&rtp);
      gst_buffer_unref (b->pdata[at]);
      b->pdata[at] = p;
      break;
    }
    case 1:
      g_ptr_array_remove_index (b, at);
      renum = rnd_below (&rs, 2);
      break;
    case 2:
      g_ptr_array_insert (b, at, gst_buffer_ref (b->pdata[at]));
      break;
    case 3: {
      gpointer t = b->pdata[at];

      b->pdata[at] = b->pdata[at + 1];
      b->pdata[at + 1] = t;
      damaged = MAX (damaged, packet_frame (b->pdata[at]));
      break;
    }
    case 4: {
      GstBuffer *fp = gst_rtp_buffer_new_allocate (10, 0, 0);
      GstRTPBuffer src = GST_RTP_BUFFER_INIT, rtp = GST_RTP_BUFFER_INIT;
      guint8 *pl;
      guint i;

      gst_rtp_buffer_map (b->pdata[at], GST_MAP_READ, &src);
      gst_rtp_buffer_map (fp, GST_MAP_WRITE, &rtp);
      gst_rtp_buffer_set_ssrc (&rtp, gst_rtp_buffer_get_ssrc (&src));
      gst_rtp_buffer_set_timestamp (&rtp,
          gst_rtp_buffer_get_timestamp (&src)
              + (area == AREA_RTPTS ? 3000 * (1 + rnd_below (&rs, 99)) : 0));
      gst_rtp_buffer_set_payload_type (&rtp,
          gst_rtp_buffer_get_payload_type (&src));
      gst_rtp_buffer_set_marker (&rtp, TRUE);
      pl = gst_rtp_buffer_get_payload (&rtp);
      {
        /* the payload header and frame header of a real FRAME packet (what
         * anyone who saw one packet has), made an EMPTY frame of another
         * model; when the packet at `at` is no FRAME packet, the first
         * frame packet's */
        const guint8 *sp = gst_rtp_buffer_get_payload (&src);
        guint j;

        if (gst_rtp_buffer_get_payload_len (&src) < 10 || (sp[0] & 7) != 0) {
          for (j = 0; j < s->packets->len; j++) {
            GstRTPBuffer o = GST_RTP_BUFFER_INIT;
            gboolean found = FALSE;

            gst_rtp_buffer_map (g_ptr_array_index (s->packets, j), GST_MAP_READ,
                &o);
            if (gst_rtp_buffer_get_payload_len (&o) >= 10) {
              WfRtpHeader h;
              gsize hs;

              if (wf_rtp_header_parse (gst_rtp_buffer_get_payload (&o),
                      gst_rtp_buffer_get_payload_len (&o), &h, &hs)
                      == WF_OK
                  && h.type == WF_RTP_FRAME) {
                memcpy (pl, gst_rtp_buffer_get_payload (&o), 10);
                found = TRUE;
              }
            }
            gst_rtp_buffer_unmap (&o);
            if (found)
              break;
          }
        } else {
          memcpy (pl, sp, 10);
        }
        pl[4] = (guint8) ((pl[4] & ~3u) | WF_FRAME_EMPTY);
        pl[4 + 3] ^= (guint8) (1 + rnd_below (&rs, 255));
        for (i = 0; i < 1; i++)
          pl[4 + 4] ^= (guint8) rnd (&rs);
      }
      gst_rtp_buffer_unmap (&rtp);
      gst_rtp_buffer_unmap (&src);
      GST_BUFFER_PTS (fp) = GST_BUFFER_PTS (b->pdata[at]);
      g_ptr_array_insert (b, at, fp);
      renum = TRUE;
      break;
    }
    case 5: {
      GstBuffer *c = gst_buffer_copy_deep (s->foreign_config);
      GstRTPBuffer rtp = GST_RTP_BUFFER_INIT, src = GST_RTP_BUFFER_INIT;

      gst_rtp_buffer_map (b->pdata[at], GST_MAP_READ, &src);
      gst_rtp_buffer_map (c, GST_MAP_WRITE, &rtp);
      gst_rtp_buffer_set_ssrc (&rtp, gst_rtp_buffer_get_ssrc (&src));
      gst_rtp_buffer_set_timestamp (&rtp, gst_rtp_buffer_get_timestamp (&src));
      gst_rtp_buffer_unmap (&rtp);
      gst_rtp_buffer_unmap (&src);
      GST_BUFFER_PTS (c) = GST_BUFFER_PTS (b->pdata[at]);
      g_ptr_array_insert (b, at, c);
      renum = TRUE;
      break;
    }
    case 6: {
      GstBuffer *o = b->pdata[at];
      GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
      guint hl = 12;

      if (gst_rtp_buffer_map (o, GST_MAP_READ, &rtp)) {
        hl = gst_rtp_buffer_get_header_len (&rtp);
        gst_rtp_buffer_unmap (&rtp);
      }
      b->pdata[at] = gst_buffer_copy_region (o, GST_BUFFER_COPY_ALL, 0,
          hl + rnd_below (&rs, (guint) gst_buffer_get_size (o) - hl));
      gst_buffer_unref (o);
      break;
    }
  }
  if (renum)
    renumber (b);
  run_pipeline ("rtpwfdepay ! wfdec", s->rtp_caps, b, NULL, &r);
  tally[area].cases++;
  /* frames dropped at the end of the stream are not known to the receiver
   * (no duration through RTP): the count may be short there */
  /* damage before the second config (the first GOP) can cost the
   * receiver the stream's start: nothing decodes without a model, and the
   * receiver cannot know what it missed; it then starts later */
  /* a forged config of another model is held by the receiver until a
   * frame of that model comes: the stream's frames go on decoding */
  if (check_run (area, seed, what[kind], s, &r, next_key (damaged + 1),
          damaged < KEY_INT,
          damaged >= KEY_INT && next_key (damaged + 1) < N_FRAMES)
      && verbose)
    g_printerr ("ok rtp %" G_GUINT64_FORMAT " %s\n", seed, what[kind]);
  run_clear (&r);
  g_ptr_array_unref (b);
}

/* ------------------------------------------------------------ caps */

/* A v2 model header declaring `vertices` in one node and a tiny body. */
static GstBuffer *
big_model_header (guint32 vertices)
{
  guint8 h[16] = { 'W', 'F', 'M', 2, 1, 0 };
  gsize n = 6;

  while (vertices >= 0x80) {
    h[n++] = (guint8) (0x80 | (vertices & 0x7f));
    vertices >>= 7;
  }
  h[n++] = (guint8) vertices;
  h[n++] = 0; /* faces */
  h[n++] = 1; /* triangles */
  h[n++] = 0;
  return gst_buffer_new_memdup (h, n);
}

static void
case_caps (Stream *s, guint64 seed)
{
  guint64 rs = seed * 0x94D049BB133111EBULL + 3;
  GstCaps *c = gst_caps_copy (s->caps);
  guint kind = rnd_below (&rs, 6);
  const gchar *what[] = { "frame rate", "vertex count lie", "model bytes",
    "declared huge model", "no codec_data", "mutated model" };
  gboolean bad_caps = FALSE, refused = FALSE;
  GPtrArray *b = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  guint k;
  Run r = { 0 };

  for (k = 0; k < 10; k++)
    g_ptr_array_add (b, gst_buffer_ref (g_ptr_array_index (s->frames, k)));
  switch (kind) {
    case 0: {
      const gint rates[][2] = { { G_MAXINT32, 1 }, { 241, 1 },
        { G_MAXINT32, G_MAXINT32 - 1 }, { 1, G_MAXINT32 }, { 240, 1 },
        { 1000000, 3 } };
      guint i = rnd_below (&rs, G_N_ELEMENTS (rates));

      gst_caps_set_simple (c, "framerate", GST_TYPE_FRACTION, rates[i][0],
          rates[i][1], NULL);
      refused = (gint64) rates[i][0] > 240 * (gint64) rates[i][1];
      /* accepted rates that disagree with the 30 fps timestamps: no error
       * and a bounded output is all that is asked */
      bad_caps = !refused;
      break;
    }
    case 1:
      gst_caps_set_simple (c, "vertices", G_TYPE_INT,
          (gint) rnd_below (&rs, 1 << 22), NULL);
      bad_caps = TRUE;
      break;
    case 2: {
      GstBuffer *m = gst_buffer_new_allocate (NULL, (9u << 20), NULL);

      gst_buffer_memset (m, 0, 0, gst_buffer_get_size (m));
      gst_buffer_fill (m, 0, "WFM\2", 4);
      gst_caps_set_simple (c, "codec_data", GST_TYPE_BUFFER, m, NULL);
      gst_buffer_unref (m);
      refused = TRUE;
      break;
    }
    case 3: {
      GstBuffer *m = big_model_header (WF_MAX_VERTICES);

      gst_caps_set_simple (c, "codec_data", GST_TYPE_BUFFER, m, "vertices",
          G_TYPE_INT, (gint) WF_MAX_VERTICES, "nodes", G_TYPE_INT, 1, NULL);
      gst_buffer_unref (m);
      refused = TRUE;
      break;
    }
    case 4: {
      GstStructure *st = gst_caps_get_structure (c, 0);

      gst_structure_remove_field (st, "codec_data");
      bad_caps = TRUE;
      break;
    }
    case 5: {
      const GValue *v = gst_structure_get_value (gst_caps_get_structure (c, 0),
          "codec_data");
      GstBuffer *m = gst_buffer_copy_deep (gst_value_get_buffer (v));
      GstMapInfo map;

      gst_buffer_map (m, &map, GST_MAP_WRITE);
      map.data[rnd_below (&rs, (guint) map.size)] ^= (guint8) (1
          + rnd_below (&rs, 255));
      gst_buffer_unmap (m, &map);
      gst_caps_set_simple (c, "codec_data", GST_TYPE_BUFFER, m, NULL);
      gst_buffer_unref (m);
      bad_caps = TRUE; /* or refused; or a different valid model */
      break;
    }
  }
  run_pipeline ("wfdec", c, b, NULL, &r);
  tally[AREA_CAPS].cases++;
  if (r.timeout) {
    fail_case (AREA_CAPS, seed, what[kind], "no EOS or error in time");
  } else if (refused && (r.errors || r.pts->len)) {
    fail_case (AREA_CAPS, seed, what[kind],
        r.errors ? r.error : "frames came out of refused caps");
  } else if (!refused && !bad_caps && (r.errors || r.pts->len != 10)) {
    fail_case (AREA_CAPS, seed, what[kind],
        r.errors ? r.error : "good caps did not decode");
  } else if (r.pts->len > 10 + 2400) {
    fail_case (AREA_CAPS, seed, what[kind], "unbounded output");
  } else {
    if (refused || r.errors)
      tally[AREA_CAPS].refused++;
    else
      tally[AREA_CAPS].recovered++;
    if (verbose)
      g_printerr ("ok caps %" G_GUINT64_FORMAT " %s (%s)\n", seed, what[kind],
          r.errors      ? r.error
              : refused ? "refused"
                        : "decoded");
  }
  run_clear (&r);
  g_ptr_array_unref (b);
  gst_caps_unref (c);
}

/* ------------------------------------------------------------ files */

static const gchar *good_files[][2] = {
  { "off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n" },
  { "ply",
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 2\n"
      "property list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n" },
  { "obj", "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n" },
  { "stl",
      "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
      "vertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\nfacet normal 0 0 1\n"
      "outer loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\n"
      "endfacet\nendsolid s\n" },
};

/* Replaces the idx-th whitespace token whose line starts as `kind`
 * (vertex or face line) with `with`. */
static gchar *
replace_token (const gchar *text, guint line_no, guint token, const gchar *with)
{
  gchar **lines = g_strsplit (text, "\n", -1);
  gchar *out;

  if (line_no < g_strv_length (lines)) {
    gchar **t = g_strsplit (lines[line_no], " ", -1);

    if (token < g_strv_length (t)) {
      g_free (t[token]);
      t[token] = g_strdup (with);
      g_free (lines[line_no]);
      lines[line_no] = g_strjoinv (" ", t);
    }
    g_strfreev (t);
  }
  out = g_strjoinv ("\n", lines);
  g_strfreev (lines);
  return out;
}

static void
case_files (const gchar *dir, guint64 seed)
{
  guint64 rs = seed * 0xBF58476D1CE4E5B9ULL + 5;
  guint f = rnd_below (&rs, G_N_ELEMENTS (good_files));
  const gchar *ext = good_files[f][0], *text = good_files[f][1];
  gchar *path = g_strdup_printf ("%s/case%" G_GUINT64_FORMAT ".%s", dir, seed,
      ext);
  gchar *bad = NULL, *what;
  gboolean must_fail = TRUE;
  guint kind = rnd_below (&rs, 6);
  /* lines of vertices and faces in each good file */
  const guint vline[] = { 2, 9, 1, 3 }, fline[] = { 6, 13, 5, 0 };
  const gchar *garbage[] = { "abc", "nan", "inf", "1e999", "0x", "--1", "1,5",
    "", "3abc" };
  WfScene *s = NULL;
  int rc, status = 0;
  pid_t pid;

  switch (kind) {
    case 0:
    case 1: {
      /* a coordinate of a vertex */
      guint tok = (f == 3 ? 1 : (f == 2 ? 1 : 0)) + rnd_below (&rs, 3);
      const gchar *g = garbage[rnd_below (&rs, G_N_ELEMENTS (garbage))];

      bad = replace_token (text, vline[f] + (f == 3 ? 0 : rnd_below (&rs, 3)),
          tok, g);
      what = g_strdup_printf ("%s coordinate \"%s\"", ext, g);
      break;
    }
    case 2:
    case 3: {
      /* a face index out of range or garbage */
      const gchar *idx[] = { "7", "-1", "99999999999", "x", "4" };
      const gchar *g = idx[rnd_below (&rs, G_N_ELEMENTS (idx))];

      if (f == 3) { /* STL has no indices: degenerate facet */
        gchar *half = replace_token (text, 4, 1, "1");

        bad = replace_token (half, 4, 2, "1");
        g_free (half);
        what = g_strdup ("stl degenerate facet");
        must_fail = TRUE;
        break;
      }
      bad = replace_token (text, fline[f], 1 + rnd_below (&rs, 3),
          f == 2 && !strcmp (g, "4") ? "9"
                                     : (f != 2 && !strcmp (g, "4") ? "4" : g));
      what = g_strdup_printf ("%s face index \"%s\"", ext, g);
      if (f == 2 && !strcmp (g, "-1"))
        must_fail = FALSE; /* OBJ: the last vertex, a valid index */
      break;
    }
    case 4: {
      /* an empty or short face */
      if (f == 3) {
        bad = g_strdup ("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0"
                        "\nendloop\nendfacet\nendsolid s\n");
        what = g_strdup ("stl short facet");
        must_fail = FALSE; /* OpenMesh's own business: no crash */
        break;
      }
      if (f == 0)
        bad = replace_token (text, fline[f], 0, rnd_below (&rs, 2) ? "2" : "0");
      else if (f == 1)
        bad = replace_token (text, fline[f], 0, "2");
      else
        bad = g_strdup_printf ("%s%s\n", text, rnd_below (&rs, 2) ? "f" : "f ");
      what = g_strdup_printf ("%s empty face", ext);
      break;
    }
    default: {
      /* truncated anywhere, or random bytes written over */
      gsize len = strlen (text), cut = rnd_below (&rs, (guint) len);

      bad = g_strndup (text, cut);
      if (rnd_below (&rs, 2)) {
        gsize i;

        g_free (bad);
        bad = g_strdup (text);
        for (i = 0; i < 3; i++)
          bad[rnd_below (&rs, (guint) len)] = (gchar) (rnd (&rs) & 0x7f);
      }
      what = g_strdup_printf ("%s truncated/overwritten", ext);
      must_fail = FALSE; /* may still be valid */
      break;
    }
  }
  g_file_set_contents (path, bad, -1, NULL);
  if (verbose)
    g_printerr ("files %" G_GUINT64_FORMAT " %s: %s\n---\n%s---\n", seed, what,
        path, bad);
  /* in a child: a loader that hangs or crashes is a failure, not the end
   * of the campaign */
  tally[AREA_FILES].cases++;
  fflush (NULL);
  pid = fork ();
  if (pid == 0) {
    alarm (10);
    rc = wf_mesh_read (path, &s);
    if (rc == WF_OK) {
      gboolean finite = TRUE;
      guint v, i;

      for (v = 0; v < s->num_nodes; v++)
        for (i = 0; i < 3 * s->nodes[v].num_vertices; i++)
          finite = finite && isfinite (s->nodes[v].positions[i]);
      _exit (finite ? 10 : 13);
    }
    if (verbose)
      g_printerr ("  %s\n", wf_meshio_last_error ());
    _exit (strstr (wf_meshio_last_error (), path) ? 11 : 12);
  }
  if (pid < 0 || waitpid (pid, &status, 0) != pid)
    status = -1;
  if (!WIFEXITED (status)) {
    fail_case (AREA_FILES, seed, what,
        WIFSIGNALED (status) && WTERMSIG (status) == SIGALRM
            ? "the loader hung (10 s)"
            : "the loader crashed");
  } else if (WEXITSTATUS (status) == 10 || WEXITSTATUS (status) == 13) {
    if (must_fail || WEXITSTATUS (status) == 13)
      fail_case (AREA_FILES, seed, what, "a bad file loaded");
    else
      tally[AREA_FILES].recovered++;
  } else if (WEXITSTATUS (status) == 12) {
    fail_case (AREA_FILES, seed, what, "the refusal does not name the file");
  } else {
    tally[AREA_FILES].refused++;
  }
  g_unlink (path);
  g_free (path);
  g_free (bad);
  g_free (what);
}

/* ------------------------------------------------------------ wfc */

static void
case_wfc (Stream *s, guint64 seed)
{
  guint64 rs = seed * 0x2545F4914F6CDD1DULL + 9;
  size_t hs = wf_container_header_size (s->scene), size, pos;
  guint8 *buf;
  GByteArray *a = g_byte_array_new ();
  guint k, flips = 1 + rnd_below (&rs, 16);
  WfScene *scene = NULL;
  double fps;
  size_t header = 0;
  int st;

  g_byte_array_set_size (a, (guint) hs);
  wf_container_write_header (s->scene, FPS, a->data, hs, &hs);
  for (k = 0; k < N_FRAMES; k++) {
    GstMapInfo map;
    guint8 len[4];
    GstBuffer *f = g_ptr_array_index (s->frames, k);

    gst_buffer_map (f, &map, GST_MAP_READ);
    len[0] = (guint8) map.size;
    len[1] = (guint8) (map.size >> 8);
    len[2] = (guint8) (map.size >> 16);
    len[3] = (guint8) (map.size >> 24);
    g_byte_array_append (a, len, 4);
    g_byte_array_append (a, map.data, (guint) map.size);
    gst_buffer_unmap (f, &map);
  }
  size = a->len;
  buf = a->data;
  for (k = 0; k < flips; k++) {
    guint bit = rnd_below (&rs, (guint) size * 8);

    buf[bit / 8] ^= (guint8) (1u << (bit % 8));
  }
  if (rnd_below (&rs, 4) == 0)
    size = rnd_below (&rs, (guint) size);
  tally[AREA_WFC].cases++;
  st = wf_container_read_header (buf, size, &scene, &fps, &header);
  if (st == WF_OK) {
    WfDecoder *dec = wf_decoder_new (scene, NULL);
    float *out = g_new (float, 3 * (gsize) scene->num_vertices + 1);
    guint decoded = 0, bad = 0;

    for (pos = header; pos < size;) {
      const uint8_t *frame;
      size_t fs, rec;

      if (wf_container_next_frame (buf + pos, size - pos, &frame, &fs, &rec)
          != WF_OK)
        break;
      if (wf_decoder_decode (dec, frame, fs, out, NULL) == WF_OK)
        decoded++;
      else {
        bad++;
        wf_decoder_lost (dec, WF_CONCEAL_REPEAT, out);
      }
      pos += rec;
    }
    for (k = 0; k < 3 * scene->num_vertices; k++)
      if (!isfinite (out[k]))
        break;
    if (decoded + bad > N_FRAMES + 1
        || (decoded && k < 3 * scene->num_vertices))
      fail_case (AREA_WFC, seed, "mutated container",
          "non-finite output or "
          "more frames than written");
    else
      tally[AREA_WFC].recovered++;
    g_free (out);
    wf_decoder_free (dec);
    wf_scene_free (scene);
  } else {
    tally[AREA_WFC].refused++;
  }
  g_byte_array_unref (a);
}

/* ------------------------------------------------------------ worst */

#define WORST_FPS (WF_LIMITS_DEFAULT_VERTEX_RATE / WF_LIMITS_DEFAULT_VERTICES)

static double
tv_s (const struct timeval *tv)
{
  return tv->tv_sec + tv->tv_usec / 1e6;
}

/* Peak resident memory of this process so far (VmHWM), kB. */
static long
vm_hwm_kb (void)
{
  gchar *status = NULL, *p;
  long kb = -1;

  if (g_file_get_contents ("/proc/self/status", &status, NULL, NULL)
      && (p = strstr (status, "VmHWM:")))
    kb = strtol (p + 6, NULL, 10);
  g_free (status);
  return kb;
}

/* The costliest stream the default limits accept, decoded for 10 s of
 * stream time: a model of WF_LIMITS_DEFAULT_VERTICES vertices (a cloth
 * grid), every frame an I-frame, at the highest frame rate the vertex
 * rate limit lets through for it (16 fps). */
static int
worst_config (void)
{
  WfSynth *synth = wf_synth_new (WF_PATTERN_CLOTH, WF_LIMITS_DEFAULT_VERTICES,
      1, WORST_FPS, NULL);
  const WfScene *scene = wf_synth_scene (synth);
  guint n = 10 * WORST_FPS, k;
  GPtrArray *frames;
  GstCaps *caps;
  Run r = { 0 };
  gint64 t0, t1, t2;
  GstBuffer *model = wf_gst_model_buffer_new (scene);
  const guint nv = scene->num_vertices, nn = scene->num_nodes;
  struct rusage ru0, ru1;
  long hwm0;

  if (scene->num_vertices > WF_LIMITS_DEFAULT_VERTICES) {
    g_printerr ("the synthetic cloth has %u vertices\n", scene->num_vertices);
    return 2;
  }
  t0 = g_get_monotonic_time ();
  /* two distinct frames repeated: the decoder's cost is per frame */
  frames = encode (scene, synth, 2, 1, 0);
  while (frames->len < n) {
    GstBuffer *b = gst_buffer_copy (
        g_ptr_array_index (frames, frames->len % 2));

    k = frames->len;
    GST_BUFFER_PTS (b) = gst_util_uint64_scale (k, GST_SECOND, WORST_FPS);
    GST_BUFFER_DURATION (
        b) = gst_util_uint64_scale (k + 1, GST_SECOND, WORST_FPS)
        - GST_BUFFER_PTS (b);
    GST_BUFFER_OFFSET (b) = k;
    g_ptr_array_add (frames, b);
  }
  for (k = 0; k < 2; k++) {
    GstBuffer *b = g_ptr_array_index (frames, k);

    GST_BUFFER_PTS (b) = gst_util_uint64_scale (k, GST_SECOND, WORST_FPS);
  }
  caps = wf_gst_caps_new_coded (scene, WORST_FPS, 1, WF_PROFILE_PAPER, 256,
      WF_RANGE_ADAPTIVE);
  wf_synth_free (synth); /* the receiver's figures alone from here */
  synth = NULL;
  getrusage (RUSAGE_SELF, &ru0);
  hwm0 = vm_hwm_kb ();
  r.count_only = TRUE;
  t1 = g_get_monotonic_time ();
  run_pipeline ("wfdec", caps, frames, NULL, &r);
  t2 = g_get_monotonic_time ();
  getrusage (RUSAGE_SELF, &ru1);
  {
    GstMapInfo map;
    WfScene *parsed = NULL;
    WfLimits lim;
    gint64 p0, p1;

    wf_limits_default (&lim);
    gst_buffer_map (model, &map, GST_MAP_READ);
    p0 = g_get_monotonic_time ();
    wf_scene_parse_limited (map.data, map.size, &lim, &parsed);
    p1 = g_get_monotonic_time ();
    gst_buffer_unmap (model, &map);
    g_print ("parsing the model alone: %.2f s\n", (p1 - p0) / 1e6);
    wf_scene_free (parsed);
  }
  g_print ("receiver: %.2f s CPU (user %.2f + system %.2f), peak memory %ld "
           "MB (%ld MB before the receiver started)\n",
      tv_s (&ru1.ru_utime) - tv_s (&ru0.ru_utime) + tv_s (&ru1.ru_stime)
          - tv_s (&ru0.ru_stime),
      tv_s (&ru1.ru_utime) - tv_s (&ru0.ru_utime),
      tv_s (&ru1.ru_stime) - tv_s (&ru0.ru_stime), vm_hwm_kb () / 1024,
      hwm0 / 1024);
  g_print ("worst config under the default limits: %u vertices, %u nodes, "
           "model %" G_GSIZE_FORMAT
           " bytes, %u fps, I-frames of %" G_GSIZE_FORMAT " bytes\n",
      nv, nn, gst_buffer_get_size (model), WORST_FPS,
      gst_buffer_get_size (g_ptr_array_index (frames, 0)));
  g_print ("decoded %u frames (%.1f s of stream) in %.2f s wall (%.2f ms "
           "per frame; preparing the stream took %.2f s)%s\n",
      r.frames, (double) n / WORST_FPS, (t2 - t1) / 1e6,
      (t2 - t1) / 1e3 / MAX (r.frames, 1), (t1 - t0) / 1e6,
      r.errors ? " with an error" : "");
  run_clear (&r);
  gst_caps_unref (caps);
  gst_buffer_unref (model);
  g_ptr_array_unref (frames);
  return 0;
}

/* ------------------------------------------------------------ main */

int
main (int argc, char **argv)
{
  gdouble seconds = 0;
  gint cases = 0;
  gint64 seed = 1;
  gchar *areas = NULL;
  gboolean worst = FALSE;
  GOptionEntry entries[] = {
    { "seconds", 0, 0, G_OPTION_ARG_DOUBLE, &seconds,
        "Run rounds over all areas for about this long", "S" },
    { "cases", 0, 0, G_OPTION_ARG_INT, &cases,
        "Cases per area (default 20 when --seconds is not given)", "N" },
    { "seed", 0, 0, G_OPTION_ARG_INT64, &seed, "First case seed", "N" },
    { "areas", 0, 0, G_OPTION_ARG_STRING, &areas,
        "Comma-separated areas (coded,rtp,rtpts,caps,files,wfc, or all; "
        "default all but rtpts)",
        "A" },
    { "worst-config", 0, 0, G_OPTION_ARG_NONE, &worst,
        "Decode the costliest stream the default limits accept", NULL },
    { "verbose", 'v', 0, G_OPTION_ARG_NONE, &verbose, "Every case", NULL },
    G_OPTION_ENTRY_NULL
  };
  GOptionContext *ctx = g_option_context_new ("- hostile campaign against "
                                              "the wireframe receiver");
  GError *err = NULL;
  gboolean on[N_AREAS];
  gchar *dir;
  Stream s;
  gint64 start, last = 0;
  guint64 i, total_fail = 0;
  guint a;

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_add_group (ctx, gst_init_get_option_group ());
  if (!g_option_context_parse (ctx, &argc, &argv, &err)) {
    g_printerr ("wfcampaign: %s\n", err->message);
    return 2;
  }
  g_option_context_free (ctx);
  if (!gst_element_factory_find ("wfdec")) {
    g_printerr ("wfcampaign: the wireframe plugin is not found (set "
                "GST_PLUGIN_PATH to build/gst)\n");
    return 2;
  }
  if (worst)
    return worst_config ();
  if (cases <= 0 && seconds <= 0)
    cases = 20;
  for (a = 0; a < N_AREAS; a++) {
    gchar **names = areas ? g_strsplit (areas, ",", -1) : NULL;

    on[a] = !areas
        ? a != AREA_RTPTS
        : g_strv_contains ((const gchar *const *) names, area_names[a])
            || !strcmp (areas, "all");
    g_strfreev (names);
  }
  dir = g_dir_make_tmp ("wfcampaign-XXXXXX", NULL);
  stream_init (&s, WF_PATTERN_TALKING_HEAD, 0);
  start = g_get_monotonic_time ();
  for (i = 0;; i++) {
    guint64 cs = (guint64) seed + i;
    gint64 now;

    if (cases > 0 && i >= (guint64) cases)
      break;
    if (cases <= 0 && g_get_monotonic_time () - start > seconds * 1e6)
      break;
    if (on[AREA_CODED])
      case_coded (&s, cs);
    if (on[AREA_RTP])
      case_rtp (&s, cs, AREA_RTP);
    if (on[AREA_RTPTS])
      case_rtp (&s, cs, AREA_RTPTS);
    if (on[AREA_CAPS])
      case_caps (&s, cs);
    if (on[AREA_FILES])
      case_files (dir, cs);
    if (on[AREA_WFC])
      case_wfc (&s, cs);
    now = g_get_monotonic_time ();
    if (now - last > 10 * G_USEC_PER_SEC) {
      guint64 f = 0;

      for (a = 0; a < N_AREAS; a++)
        f += tally[a].failures;
      g_printerr ("wfcampaign: %" G_GUINT64_FORMAT
                  " rounds, %.0f s, %" G_GUINT64_FORMAT " failures\n",
          i + 1, (now - start) / 1e6, f);
      last = now;
    }
  }
  g_print ("| area | cases | failures | recovered (checked) | refused or caps "
           "error |\n");
  g_print ("|---|---|---|---|---|\n");
  for (a = 0; a < N_AREAS; a++) {
    if (!on[a])
      continue;
    g_print ("| %s | %" G_GUINT64_FORMAT " | %" G_GUINT64_FORMAT
             " | %" G_GUINT64_FORMAT " | %" G_GUINT64_FORMAT " |\n",
        area_names[a], tally[a].cases, tally[a].failures, tally[a].recovered,
        tally[a].refused);
    total_fail += tally[a].failures;
  }
  g_print ("seeds %" G_GINT64_FORMAT "..%" G_GINT64_FORMAT ", %.0f s\n", seed,
      seed + (gint64) i - 1, (g_get_monotonic_time () - start) / 1e6);
  g_rmdir (dir);
  g_free (dir);
  return total_fail ? 1 : 0;
}
