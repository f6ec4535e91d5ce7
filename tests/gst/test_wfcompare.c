/* wfcompare: per-frame messages and the summary equal what the core's
 * WfMetrics computes for the same round trip; mismatching models fail. */
#include "wfgsttest.h"

#define N_FRAMES 90

typedef struct
{
  guint frames;
  gdouble last_psnr;
  GstStructure *summary;
  gchar *error;
} Collected;

static void
run_and_collect (const gchar *desc, Collected *c)
{
  GError *perr = NULL;
  GstElement *p = gst_parse_launch (desc, &perr);
  GstBus *bus;
  gboolean done = FALSE;

  memset (c, 0, sizeof (*c));
  fail_unless (p != NULL, "%s", perr ? perr->message : "?");
  bus = gst_element_get_bus (p);
  gst_element_set_state (p, GST_STATE_PLAYING);
  while (!done) {
    GstMessage *msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
        GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_ELEMENT);
    const GstStructure *s;

    fail_unless (msg != NULL, "timeout");
    switch (GST_MESSAGE_TYPE (msg)) {
      case GST_MESSAGE_ELEMENT:
        s = gst_message_get_structure (msg);
        if (gst_structure_has_name (s, "wfcompare")) {
          guint64 frame;

          fail_unless (gst_structure_get_uint64 (s, "frame", &frame));
          fail_unless_equals_uint64 (frame, c->frames);
          fail_unless (gst_structure_get_double (s, "psnr", &c->last_psnr));
          fail_unless (gst_structure_has_field (s, "max-error"));
          c->frames++;
        } else if (gst_structure_has_name (s, "wfcompare-summary")) {
          c->summary = gst_structure_copy (s);
        }
        break;
      case GST_MESSAGE_ERROR: {
        GError *err = NULL;

        gst_message_parse_error (msg, &err, NULL);
        c->error = g_strdup (err->message);
        g_error_free (err);
        done = TRUE;
        break;
      }
      default:
        done = TRUE;
        break;
    }
    gst_message_unref (msg);
  }
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (p);
}

/* The same round trip through the core alone. */
static void
core_summary (guint key_int, WfMetricsSummary *sum, double *node0)
{
  int st;
  WfSynth *synth = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 0, 30.0, &st);
  const WfScene *scene = wf_synth_scene (synth);
  WfEncoderParams params;
  WfEncoder *enc;
  WfDecoder *dec = wf_decoder_new (scene, &st);
  WfMetrics *m = wf_metrics_new (scene, N_FRAMES);
  gsize floats = (gsize) scene->num_vertices * 3;
  float *orig = g_new (float, floats), *out = g_new (float, floats);
  guint8 *coded;
  guint k;

  wf_encoder_params_default (&params);
  params.levels = 256;
  params.key_int = key_int;
  params.range_mode = WF_RANGE_ADAPTIVE;
  params.range = 0.0f;
  enc = wf_encoder_new (scene, &params, &st);
  fail_unless (enc && dec && m);
  coded = g_malloc (wf_encoder_frame_bound (enc));
  for (k = 0; k < N_FRAMES; k++) {
    size_t written;

    wf_synth_frame (synth, k, orig);
    fail_unless_equals_int (wf_encoder_encode (enc, orig, coded,
                                wf_encoder_frame_bound (enc), &written, NULL),
        WF_OK);
    fail_unless_equals_int (wf_decoder_decode (dec, coded, written, out, NULL),
        WF_OK);
    fail_unless_equals_int (wf_metrics_add (m, orig, out, NULL), WF_OK);
  }
  wf_metrics_summary (m, sum);
  *node0 = wf_metrics_node_psnr (m, 0);
  g_free (coded);
  g_free (orig);
  g_free (out);
  wf_metrics_free (m);
  wf_encoder_free (enc);
  wf_decoder_free (dec);
  wf_synth_free (synth);
}

GST_START_TEST (test_summary_matches_core)
{
  Collected c;
  WfMetricsSummary core;
  double node0, v;
  guint u;
  const GValue *names, *psnrs;

  run_and_collect ("wftestsrc num-buffers=90 ! tee name=t "
                   "t. ! queue ! c.sink_ref "
                   "t. ! queue ! wfenc key-int-max=30 ! wfdec ! c.sink "
                   "wfcompare name=c ! fakesink",
      &c);
  fail_unless (c.error == NULL, "%s", c.error);
  fail_unless_equals_int (c.frames, N_FRAMES);
  fail_unless (c.summary != NULL);
  core_summary (30, &core, &node0);

  fail_unless (gst_structure_get_uint (c.summary, "frames", &u));
  fail_unless_equals_int (u, N_FRAMES);
  fail_unless (gst_structure_get_uint (c.summary, "psnr-frames", &u));
  fail_unless_equals_int (u, core.psnr_frames);
  fail_unless (gst_structure_get_double (c.summary, "mean-psnr", &v));
  fail_unless_equals_float (v, core.mean_psnr_db);
  fail_unless (v > 30.0 && v <= WF_PSNR_MAX, "%f", v);
  fail_unless (gst_structure_get_double (c.summary, "kg-error", &v));
  fail_unless_equals_float (v, core.kg_error);
  fail_unless (gst_structure_get_double (c.summary, "max-error", &v));
  fail_unless_equals_float (v, core.max_abs_error);
  fail_unless (gst_structure_get_double (c.summary, "peak", &v));
  fail_unless_equals_float (v, core.peak);
  names = gst_structure_get_value (c.summary, "node-names");
  psnrs = gst_structure_get_value (c.summary, "node-psnr");
  fail_unless (names && psnrs);
  fail_unless_equals_int (gst_value_array_get_size (names), 8);
  fail_unless_equals_int (gst_value_array_get_size (psnrs), 8);
  fail_unless_equals_float (g_value_get_double (
                                gst_value_array_get_value (psnrs, 0)),
      node0);
  gst_structure_free (c.summary);
}

GST_END_TEST;

/* A reference compared with itself: zero error, PSNR at its cap. */
GST_START_TEST (test_identity)
{
  Collected c;
  double v;

  run_and_collect ("wftestsrc num-buffers=30 ! tee name=t "
                   "t. ! queue ! c.sink_ref t. ! queue ! c.sink "
                   "wfcompare name=c ! fakesink",
      &c);
  fail_unless (c.error == NULL, "%s", c.error);
  fail_unless_equals_int (c.frames, 30);
  fail_unless (gst_structure_get_double (c.summary, "max-error", &v));
  fail_unless_equals_float (v, 0.0);
  fail_unless (gst_structure_get_double (c.summary, "mean-psnr", &v));
  fail_unless_equals_float (v, WF_PSNR_MAX);
  gst_structure_free (c.summary);
}

GST_END_TEST;

/* Frames are paired by timestamp: a reference at half the frame rate pairs
 * with every second decoded frame; the others pass through unmatched. */
GST_START_TEST (test_alignment)
{
  Collected c;
  guint64 unmatched = 0;
  guint frames = 0;

  run_and_collect ("wftestsrc num-buffers=10 ! " WF_CAPS_RAW_NAME
                   ",framerate=15/1 ! c.sink_ref "
                   "wftestsrc num-buffers=20 ! wfenc ! wfdec ! c.sink "
                   "wfcompare name=c ! fakesink",
      &c);
  fail_unless (c.error == NULL, "%s", c.error);
  fail_unless_equals_int (c.frames, 10);
  fail_unless (gst_structure_get_uint64 (c.summary, "unmatched", &unmatched));
  fail_unless_equals_uint64 (unmatched, 10);
  fail_unless (gst_structure_get_uint (c.summary, "frames", &frames));
  fail_unless_equals_int (frames, 10);
  gst_structure_free (c.summary);
}

GST_END_TEST;

GST_START_TEST (test_model_mismatch)
{
  Collected c;

  run_and_collect ("wftestsrc num-buffers=5 ! c.sink_ref "
                   "wftestsrc pattern=sphere num-buffers=5 ! c.sink "
                   "wfcompare name=c ! fakesink",
      &c);
  fail_unless (c.error != NULL);
  fail_unless (strstr (c.error, "model") != NULL, "%s", c.error);
  g_free (c.error);
  if (c.summary)
    gst_structure_free (c.summary);
}

GST_END_TEST;

static Suite *
wfcompare_suite (void)
{
  Suite *s = suite_create ("wfcompare");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_summary_matches_core);
  tcase_add_test (tc, test_identity);
  tcase_add_test (tc, test_alignment);
  tcase_add_test (tc, test_model_mismatch);
  return s;
}

GST_CHECK_MAIN (wfcompare);
