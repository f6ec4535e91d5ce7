/* One route per value: the RTP config record carries what a decoder needs
 * (model, profile, frame rate) and nothing that makes rtpwfpay send it
 * again for an encoder setting. wfenc `levels` changed at frame 30 of 60
 * through wfenc ! rtpwfpay sends as many config packets as a run without
 * the change, and rtpwfdepay ! wfdec still decodes every frame exactly as a
 * straight wfenc ! wfdec does. Also: the caps names, the GEnum nicks and
 * the caps template come from one table; WfGstInfo round-trips coded caps. */
#include "wfgsttest.h"
#include <gst/rtp/rtp.h>
#include <gst/wireframe/wfinfo.h>

#define N_FRAMES 60
#define CHANGE_AT 30
#define NEW_LEVELS 64

static const gchar
    *bare_rtp_caps = "application/x-rtp, media=application, "
                     "clock-rate=90000, encoding-name=X-WIREFRAME";

static WfSynth *
head_new (void)
{
  int st = WF_OK;
  WfSynth *s = wf_synth_new (WF_PATTERN_TALKING_HEAD, 0, 7, TEST_FPS, &st);

  fail_unless (s != NULL, "synth: %s", wf_strerror (st));
  return s;
}

static GstBuffer *
head_frame (const WfSynth *s, guint k)
{
  const WfScene *scene = wf_synth_scene (s);
  gsize size = (gsize) scene->num_vertices * 3 * sizeof (float);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, size, NULL);
  GstMapInfo map;

  fail_unless (gst_buffer_map (buf, &map, GST_MAP_WRITE));
  wf_synth_frame (s, k, (float *) map.data);
  gst_buffer_unmap (buf, &map);
  GST_BUFFER_PTS (buf) = wftest_pts (k);
  GST_BUFFER_DURATION (buf) = wftest_pts (k + 1) - wftest_pts (k);
  return buf;
}

/* Pushes the 60 frames into h (wfenc first), with wfenc levels set to
 * `levels` before frame CHANGE_AT (0: no change), then EOS; returns every
 * buffer that came out. */
static GPtrArray *
run_encoder (GstHarness *h, const WfSynth *s, guint levels)
{
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstBuffer *b;
  guint k;

  gst_harness_set_src_caps (h,
      wf_gst_caps_new_raw (wf_synth_scene (s), TEST_FPS, 1));
  for (k = 0; k < N_FRAMES; k++) {
    if (k == CHANGE_AT && levels)
      gst_harness_set (h, "wfenc", "levels", levels, NULL);
    fail_unless_equals_int (gst_harness_push (h, head_frame (s, k)),
        GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h)))
      g_ptr_array_add (out, b);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (out, b);
  return out;
}

static guint64
pay_stat (GstHarness *h, const gchar *field)
{
  GstElement *pay = gst_harness_find_element (h, "rtpwfpay");
  GstStructure *st = NULL;
  guint64 v = 0;

  g_object_get (pay, "wf-stats", &st, NULL);
  fail_unless (gst_structure_get_uint64 (st, field, &v));
  gst_structure_free (st);
  gst_object_unref (pay);
  return v;
}

typedef struct
{
  GPtrArray *packets;
  guint config_packets; /* counted from the payload headers */
  guint64 configs_sent, stat_config_packets;
  gboolean key_at_change; /* an I-frame packet at frame CHANGE_AT */
  gint levels_after;      /* wfenc's caps at the end */
} Sent;

static void
send_head (const WfSynth *s, guint levels, Sent *r)
{
  GstHarness *h = gst_harness_new_parse ("wfenc ! rtpwfpay");
  GstElement *enc = gst_harness_find_element (h, "wfenc");
  GstPad *src = gst_element_get_static_pad (enc, "src");
  GstCaps *caps;
  guint i;

  memset (r, 0, sizeof (*r));
  r->packets = run_encoder (h, s, levels);
  for (i = 0; i < r->packets->len; i++) {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    GstBuffer *p = g_ptr_array_index (r->packets, i);
    WfRtpHeader hd;

    fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp));
    fail_unless_equals_int (wf_rtp_header_parse (gst_rtp_buffer_get_payload (
                                                     &rtp),
                                gst_rtp_buffer_get_payload_len (&rtp), &hd,
                                NULL),
        WF_OK);
    gst_rtp_buffer_unmap (&rtp);
    if (hd.type == WF_RTP_CONFIG)
      r->config_packets++;
    else if (hd.key && GST_BUFFER_PTS (p) == wftest_pts (CHANGE_AT))
      r->key_at_change = TRUE;
  }
  r->configs_sent = pay_stat (h, "configs-sent");
  r->stat_config_packets = pay_stat (h, "config-packets");
  caps = gst_pad_get_current_caps (src);
  fail_unless (gst_structure_get_int (gst_caps_get_structure (caps, 0),
      "levels", &r->levels_after));
  gst_caps_unref (caps);
  gst_object_unref (src);
  gst_object_unref (enc);
  gst_harness_teardown (h);
}

/* Decodes buffers through `desc` (ending in wfdec) after caps `caps`. */
static GPtrArray *
decode (const gchar *desc, GstCaps *caps, GPtrArray *in)
{
  GstHarness *h = gst_harness_new_parse (desc);
  GPtrArray *out = g_ptr_array_new_with_free_func (
      (GDestroyNotify) gst_buffer_unref);
  GstBuffer *b;
  guint i;

  gst_harness_set_src_caps (h, caps);
  for (i = 0; i < in->len; i++) {
    fail_unless_equals_int (gst_harness_push (h,
                                gst_buffer_ref (g_ptr_array_index (in, i))),
        GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h)))
      g_ptr_array_add (out, b);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h)))
    g_ptr_array_add (out, b);
  gst_harness_teardown (h);
  return out;
}

GST_START_TEST (test_levels_change_sends_no_config)
{
  WfSynth *s = head_new ();
  Sent plain, changed;
  GstHarness *h;
  GstCaps *coded;
  GPtrArray *straight_coded, *straight, *received;
  guint k;

  send_head (s, 0, &plain);
  send_head (s, NEW_LEVELS, &changed);
  g_print ("config packets: %u without a levels change, %u with levels=%u at "
           "frame %u of %u\n",
      plain.config_packets, changed.config_packets, NEW_LEVELS, CHANGE_AT,
      N_FRAMES);
  /* the change did happen: an I-frame at frame 30 and the new caps */
  fail_unless (changed.key_at_change);
  fail_unless_equals_int (changed.levels_after, NEW_LEVELS);
  fail_unless_equals_int (plain.levels_after, 256);
  /* and sent the model no more often than no change: once, at the start */
  fail_unless (plain.config_packets > 0);
  fail_unless_equals_uint64 (plain.configs_sent, 1);
  fail_unless_equals_uint64 (changed.configs_sent, 1);
  fail_unless_equals_int (changed.config_packets, plain.config_packets);
  fail_unless_equals_uint64 (changed.stat_config_packets,
      changed.config_packets);

  /* the receiver decodes every frame as a straight decode of the same
   * coded frames does */
  h = gst_harness_new ("wfenc");
  straight_coded = run_encoder (h, s, NEW_LEVELS);
  coded = gst_pad_get_current_caps (h->sinkpad);
  gst_harness_teardown (h);
  fail_unless_equals_int (straight_coded->len, N_FRAMES);
  straight = decode ("wfdec", coded, straight_coded);
  received = decode ("rtpwfdepay ! wfdec", gst_caps_from_string (bare_rtp_caps),
      changed.packets);
  fail_unless_equals_int (straight->len, N_FRAMES);
  fail_unless_equals_int (received->len, N_FRAMES);
  for (k = 0; k < N_FRAMES; k++) {
    GstBuffer *a = g_ptr_array_index (straight, k);
    GstBuffer *b = g_ptr_array_index (received, k);
    GstMapInfo ma, mb;

    fail_unless (gst_buffer_map (a, &ma, GST_MAP_READ));
    fail_unless (gst_buffer_map (b, &mb, GST_MAP_READ));
    fail_unless_equals_int (ma.size, mb.size);
    fail_unless (memcmp (ma.data, mb.data, ma.size) == 0,
        "frame %u differs from the straight decode", k);
    gst_buffer_unmap (a, &ma);
    gst_buffer_unmap (b, &mb);
  }
  g_ptr_array_unref (straight);
  g_ptr_array_unref (received);
  g_ptr_array_unref (straight_coded);
  g_ptr_array_unref (plain.packets);
  g_ptr_array_unref (changed.packets);
  wf_synth_free (s);
}

GST_END_TEST;

/* Config packets rtpwfpay sends before a frame after new caps. */
static guint
configs_after_caps (GstHarness *h, GstCaps *caps, GstBuffer *frame, guint k)
{
  GstBuffer *b = gst_buffer_copy (frame), *p;
  guint n = 0;

  gst_harness_set_src_caps (h, caps);
  GST_BUFFER_PTS (b) = wftest_pts (k);
  fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
  while ((p = gst_harness_try_pull (h))) {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    WfRtpHeader hd;

    fail_unless (gst_rtp_buffer_map (p, GST_MAP_READ, &rtp));
    fail_unless_equals_int (wf_rtp_header_parse (gst_rtp_buffer_get_payload (
                                                     &rtp),
                                gst_rtp_buffer_get_payload_len (&rtp), &hd,
                                NULL),
        WF_OK);
    gst_rtp_buffer_unmap (&rtp);
    n += hd.type == WF_RTP_CONFIG;
    gst_buffer_unref (p);
  }
  return n;
}

static GstCaps *
coded_caps (const WfScene *scene, gint fps, WfProfile profile, guint levels,
    WfRangeMode range)
{
  return wf_gst_caps_new_coded (scene, fps, 1, profile, levels, range);
}

/* rtpwfpay re-sends the config exactly when its content changes. */
GST_START_TEST (test_resend_only_on_content)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstHarness *enc = gst_harness_new ("wfenc"), *h;
  GstBuffer *frame;

  gst_harness_set_src_caps (enc, wf_gst_caps_new_raw (scene, TEST_FPS, 1));
  fail_unless_equals_int (gst_harness_push (enc,
                              wftest_frame_buffer (scene, 0)),
      GST_FLOW_OK);
  frame = gst_harness_pull (enc);
  gst_harness_teardown (enc);

  h = gst_harness_new_parse ("rtpwfpay config-min-interval=0");
  fail_unless (configs_after_caps (h,
                   coded_caps (scene, TEST_FPS, WF_PROFILE_PAPER, 256,
                       WF_RANGE_ADAPTIVE),
                   frame, 0)
      > 0);
  /* informative fields: nothing */
  fail_unless_equals_int (configs_after_caps (h,
                              coded_caps (scene, TEST_FPS, WF_PROFILE_PAPER, 64,
                                  WF_RANGE_ADAPTIVE),
                              frame, 1),
      0);
  fail_unless_equals_int (configs_after_caps (h,
                              coded_caps (scene, TEST_FPS, WF_PROFILE_PAPER, 64,
                                  WF_RANGE_FIXED),
                              frame, 2),
      0);
  /* what a decoder needs: sent again */
  fail_unless (configs_after_caps (h,
                   coded_caps (scene, TEST_FPS, WF_PROFILE_PREDICTIVE, 64,
                       WF_RANGE_FIXED),
                   frame, 3)
      > 0);
  fail_unless_equals_int (configs_after_caps (h,
                              coded_caps (scene, TEST_FPS,
                                  WF_PROFILE_PREDICTIVE, 256, WF_RANGE_FIXED),
                              frame, 4),
      0);
  fail_unless (
      configs_after_caps (h,
          coded_caps (scene, 25, WF_PROFILE_PREDICTIVE, 256, WF_RANGE_FIXED),
          frame, 5)
      > 0);
  fail_unless_equals_uint64 (pay_stat (h, "configs-sent"), 3);
  gst_harness_teardown (h);
  gst_buffer_unref (frame);
  wf_scene_free (scene);
}

GST_END_TEST;

/* One table per enum: caps names, GEnum nicks (the elements' properties)
 * and the coded caps template agree. */
GST_START_TEST (test_one_enum_table)
{
  GEnumClass *pk = g_type_class_ref (WF_GST_TYPE_PROFILE);
  GEnumClass *rk = g_type_class_ref (WF_GST_TYPE_RANGE_MODE);
  GstCaps *tmpl = gst_caps_from_string (WF_CAPS_CODED_TEMPLATE);
  const GValue *list = gst_structure_get_value (gst_caps_get_structure (tmpl,
                                                    0),
      "profile");
  WfProfile p;
  WfRangeMode r;
  guint i;

  fail_unless (list != NULL && GST_VALUE_HOLDS_LIST (list));
  fail_unless_equals_int (gst_value_list_get_size (list), pk->n_values);
  for (i = 0; i < pk->n_values; i++) {
    const GEnumValue *v = &pk->values[i];

    fail_unless_equals_string (wf_gst_profile_name (v->value), v->value_nick);
    fail_unless (wf_gst_profile_from_name (v->value_nick, &p));
    fail_unless_equals_int (p, v->value);
    fail_unless_equals_string (g_value_get_string (
                                   gst_value_list_get_value (list, i)),
        v->value_nick);
  }
  for (i = 0; i < rk->n_values; i++) {
    const GEnumValue *v = &rk->values[i];

    fail_unless_equals_string (wf_gst_range_name (v->value), v->value_nick);
    fail_unless (wf_gst_range_from_name (v->value_nick, &r));
    fail_unless_equals_int (r, v->value);
  }
  /* the property offers what an element can do; caps name every mode */
  fail_unless (g_enum_get_value (rk, WF_RANGE_SEQUENCE) == NULL);
  fail_unless_equals_string (wf_gst_range_name (WF_RANGE_SEQUENCE), "sequence");
  fail_unless_equals_string (wf_gst_profile_name ((WfProfile) 9), "unknown");
  fail_unless (!wf_gst_profile_from_name ("bogus", &p));
  fail_unless (!wf_gst_profile_from_name (NULL, &p));
  fail_unless (!wf_gst_range_from_name ("unknown", &r));
  gst_caps_unref (tmpl);
  g_type_class_unref (pk);
  g_type_class_unref (rk);
}

GST_END_TEST;

/* Coded caps through WfGstInfo, as rtpwfpay reads and rtpwfdepay makes
 * them. */
GST_START_TEST (test_info_coded_caps)
{
  WfScene *scene = wftest_grid_scene (4, 1.0f);
  GstCaps *caps = coded_caps (scene, TEST_FPS, WF_PROFILE_LOWDELAY, 128,
              WF_RANGE_FIXED),
          *back;
  GError *err = NULL;
  WfGstInfo *info = wf_gst_info_new_from_caps (caps, &err), *made;
  GstStructure *s;

  fail_unless (info != NULL, "%s", err ? err->message : "");
  fail_unless (info->coded);
  fail_unless_equals_int (info->profile, WF_PROFILE_LOWDELAY);
  fail_unless_equals_int (info->checksum, wf_scene_checksum (scene));
  made = wf_gst_info_new_coded (info->model, info->fps_n, info->fps_d,
      info->profile);
  back = wf_gst_info_to_caps (made);
  s = gst_caps_get_structure (back, 0);
  fail_unless (gst_structure_has_name (s, WF_CAPS_CODED_NAME));
  fail_unless_equals_string (gst_structure_get_string (s, "profile"),
      "lowdelay");
  /* the receiver's caps: no informative fields */
  fail_unless (!gst_structure_has_field (s, "levels"));
  fail_unless (!gst_structure_has_field (s, "range"));
  gst_structure_remove_fields (gst_caps_get_structure (caps, 0), "levels",
      "range", NULL);
  fail_unless (gst_caps_is_equal (back, caps));
  gst_caps_unref (back);
  wf_gst_info_free (made);
  wf_gst_info_free (info);

  /* a raw info still gives raw caps */
  info = wf_gst_info_new_from_caps ((back = wf_gst_caps_new_raw (scene, 25, 1)),
      NULL);
  fail_unless (info != NULL && !info->coded && info->profile == 0);
  gst_caps_unref (back);
  back = wf_gst_info_to_caps (info);
  fail_unless (gst_structure_has_name (gst_caps_get_structure (back, 0),
      WF_CAPS_RAW_NAME));
  gst_caps_unref (back);
  wf_gst_info_free (info);

  /* coded caps need a known profile, and the error names the field */
  gst_structure_set (gst_caps_get_structure (caps, 0), "profile", G_TYPE_STRING,
      "bogus", NULL);
  fail_unless (wf_gst_info_new_from_caps (caps, &err) == NULL);
  fail_unless (err != NULL && strstr (err->message, "'profile'") != NULL);
  g_clear_error (&err);
  gst_structure_remove_field (gst_caps_get_structure (caps, 0), "profile");
  fail_unless (wf_gst_info_new_from_caps (caps, &err) == NULL);
  fail_unless (err != NULL && strstr (err->message, "'profile'") != NULL);
  g_clear_error (&err);
  gst_caps_unref (caps);
  wf_scene_free (scene);
}

GST_END_TEST;

static Suite *
config_route_suite (void)
{
  Suite *s = suite_create ("config_route");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_levels_change_sends_no_config);
  tcase_add_test (tc, test_resend_only_on_content);
  tcase_add_test (tc, test_one_enum_table);
  tcase_add_test (tc, test_info_coded_caps);
  return s;
}

GST_CHECK_MAIN (config_route);
