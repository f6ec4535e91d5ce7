/* gilbertloss: measured loss rate and burst length against the theory over
 * 10^6 buffers per setting, DISCONT marking, seeds, live changes, the netem
 * parameters, pattern record/replay and cumulative patterns, bad files. */
#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <glib/gstdio.h>
#include <math.h>
#include <string.h>

#define NSE 5.0 /* tolerance in standard errors */

static GstHarness *
loss_harness (const gchar *props)
{
  gchar *desc = g_strdup_printf ("gilbertloss %s", props);
  GstHarness *h = gst_harness_new_parse (desc);

  g_free (desc);
  gst_harness_set_src_caps_str (h, "application/x-test");
  return h;
}

/* The element inside the harness's bin (the bin keeps it alive). */
static GstElement *
loss_element (GstHarness *h)
{
  GstElement *e = gst_harness_find_element (h, "gilbertloss");

  fail_unless (e != NULL);
  gst_object_unref (e);
  return e;
}

/* Pushes n buffers (the same small one again and again) and records which
 * were dropped: pattern (may be NULL) gets 1 per drop. Returns the drops;
 * *bursts gets the runs of drops. */
static guint64
push_many (GstHarness *h, GstBuffer *buf, guint n, guint8 *pattern,
    guint64 *bursts)
{
  guint64 lost = 0, runs = 0, bad_flow = 0, other = 0;
  gboolean prev = FALSE;
  guint i;

  /* no check macros in the loop: each one is a round trip to check's
   * parent process */
  for (i = 0; i < n; i++) {
    GstBuffer *out;
    gboolean drop;

    bad_flow += gst_harness_push (h, gst_buffer_ref (buf)) != GST_FLOW_OK;
    out = gst_harness_try_pull (h);
    drop = out == NULL;
    if (out) {
      /* passthrough: the very buffer */
      other += out != buf;
      gst_buffer_unref (out);
    }
    lost += drop;
    runs += drop && !prev;
    prev = drop;
    if (pattern)
      pattern[i] = (guint8) drop;
  }
  fail_unless_equals_uint64 (bad_flow, 0);
  fail_unless_equals_uint64 (other, 0);
  if (bursts)
    *bursts = runs;
  return lost;
}

/* Theory (derived in tests/test_gilbert.c): with 1-h = 1 and 1-k = 0 the
 * stationary loss rate is pi = p / (p + r); the loss indicator has
 * autocorrelation lambda^k, lambda = 1 - p - r, so the rate measured over N
 * buffers has variance pi (1 - pi) (1 + lambda) / ((1 - lambda) N). Bursts
 * are independent geometric lengths of mean 1/r and variance (1 - r) / r^2,
 * so the mean of B bursts has standard error sqrt((1 - r) / (r^2 B)). */
static void
check_setting (gdouble rate, gdouble burst, guint64 seed, guint n)
{
  gchar *props = g_strdup_printf ("loss-rate=%g burst-length=%g "
                                  "seed=%" G_GUINT64_FORMAT
                                  " mark-discont=false",
      rate, burst, seed);
  GstHarness *h = loss_harness (props);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, 16, NULL);
  GstStructure *st = NULL;
  guint64 lost, bursts, seen = 0, dropped = 0, sbursts = 0;
  gdouble p, r, L = rate / 100.0, measured, mean, lambda, se_rate, se_burst;
  gdouble prop_rate, prop_burst;

  g_object_get (loss_element (h), "p", &p, "r", &r, "loss-rate", &prop_rate,
      "burst-length", &prop_burst, NULL);
  fail_unless (fabs (r - 1.0 / burst) < 1e-12);
  fail_unless (fabs (p - L * r / (1.0 - L)) < 1e-12);
  fail_unless (
      fabs (prop_rate - rate) < 1e-9 && fabs (prop_burst - burst) < 1e-9);

  lost = push_many (h, buf, n, NULL, &bursts);
  measured = (gdouble) lost / n;
  mean = (gdouble) lost / bursts;
  lambda = 1.0 - p - r;
  se_rate = sqrt (L * (1.0 - L) * (1.0 + lambda) / ((1.0 - lambda) * n));
  se_burst = sqrt ((1.0 - r) / (r * r * bursts));
  g_print ("gilbertloss L=%4.1f%% b=%g: %u buffers, loss %.4f%% (theory "
           "%.1f%%, "
           "se %.4f%%), mean burst %.4f (theory %g, se %.4f, %" G_GUINT64_FORMAT
           " bursts)\n",
      rate, burst, n, 100.0 * measured, rate, 100.0 * se_rate, mean, burst,
      se_burst, bursts);
  fail_unless (fabs (measured - L) <= NSE * se_rate,
      "L=%g b=%g: loss %.5f, theory %.5f, tolerance %.5f", rate, burst,
      measured, L, NSE * se_rate);
  fail_unless (fabs (mean - burst) <= NSE * se_burst,
      "L=%g b=%g: burst %.4f, theory %g, tolerance %.4f", rate, burst, mean,
      burst, NSE * se_burst);

  /* the element counts what we saw */
  g_object_get (loss_element (h), "stats", &st, NULL);
  fail_unless (st != NULL);
  fail_unless (gst_structure_get_uint64 (st, "seen", &seen));
  fail_unless (gst_structure_get_uint64 (st, "dropped", &dropped));
  fail_unless (gst_structure_get_uint64 (st, "bursts", &sbursts));
  fail_unless_equals_uint64 (seen, n);
  fail_unless_equals_uint64 (dropped, lost);
  fail_unless_equals_uint64 (sbursts, bursts);
  {
    gdouble mbl = 0, lr = 0;
    fail_unless (gst_structure_get_double (st, "mean-burst-length", &mbl));
    fail_unless (gst_structure_get_double (st, "loss-rate", &lr));
    fail_unless (
        fabs (mbl - mean) < 1e-9 && fabs (lr - 100.0 * measured) < 1e-9);
  }
  gst_structure_free (st);
  gst_buffer_unref (buf);
  gst_harness_teardown (h);
  g_free (props);
}

GST_START_TEST (test_statistics)
{
  const gdouble rates[] = { 1.0, 10.0, 30.0 };
  const gdouble bursts[] = { 2.0, 3.0, 4.0 };
  guint64 seed = 1000;
  guint i, j;

  for (i = 0; i < G_N_ELEMENTS (rates); i++)
    for (j = 0; j < G_N_ELEMENTS (bursts); j++)
      check_setting (rates[i], bursts[j], seed++, 1000000);
}

GST_END_TEST;

/* 4 parameters: L = pi (1-h) + (1-pi)(1-k); variance of the mean from the
 * state chain's autocorrelation (tests/test_gilbert.c). */
GST_START_TEST (test_netem_parameters)
{
  const gdouble p = 0.05, r = 0.3, lb = 0.7, lg = 0.02;
  const guint n = 300000;
  GstHarness *h = loss_harness ("p=0.05 r=0.3 loss-in-bad=0.7 "
                                "loss-in-good=0.02 seed=5 mark-discont=false");
  GstBuffer *buf = gst_buffer_new ();
  const gdouble pi = p / (p + r), lambda = 1.0 - p - r;
  const gdouble L = pi * lb + (1.0 - pi) * lg;
  const gdouble var = L * (1.0 - L)
      + 2.0 * (lb - lg) * (lb - lg) * pi * (1.0 - pi) * lambda / (1.0 - lambda);
  const gdouble p11 = pi * lb * ((1.0 - r) * lb + r * lg)
      + (1.0 - pi) * lg * (p * lb + (1.0 - p) * lg);
  gdouble rate, burst, got;
  guint64 lost;

  g_object_get (loss_element (h), "loss-rate", &rate, "burst-length", &burst,
      NULL);
  fail_unless (fabs (rate - 100.0 * L) < 1e-9, "loss-rate reads %g", rate);
  fail_unless (fabs (burst - L / (L - p11)) < 1e-9, "burst-length reads %g",
      burst);
  lost = push_many (h, buf, n, NULL, NULL);
  got = (gdouble) lost / n;
  fail_unless (fabs (got - L) <= NSE * sqrt (var / n), "loss %g vs %g", got, L);

  /* and back: loss-rate/burst-length reset 1-h and 1-k */
  g_object_set (loss_element (h), "loss-rate", 20.0, "burst-length", 4.0, NULL);
  g_object_get (loss_element (h), "loss-in-bad", &got, NULL);
  fail_unless_equals_float (got, 1.0);
  g_object_get (loss_element (h), "loss-in-good", &got, NULL);
  fail_unless_equals_float (got, 0.0);
  g_object_get (loss_element (h), "r", &got, NULL);
  fail_unless_equals_float (got, 0.25);
  /* an impossible rate for the burst length is capped at p = 1 */
  g_object_set (loss_element (h), "burst-length", 1.0, "loss-rate", 80.0, NULL);
  g_object_get (loss_element (h), "p", &got, "loss-rate", &rate, NULL);
  fail_unless (got <= 1.0 && fabs (rate - 50.0) < 1e-9);
  gst_buffer_unref (buf);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_discont)
{
  GstHarness *h = loss_harness ("loss-rate=30 burst-length=3 seed=9");
  guint i, marked = 0, after_drop = 0, drops = 0;
  gboolean prev_lost = FALSE;

  for (i = 0; i < 5000; i++) {
    GstBuffer *in = gst_buffer_new (), *out;

    GST_BUFFER_PTS (in) = i * GST_MSECOND;
    fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
    out = gst_harness_try_pull (h);
    if (!out) {
      drops++;
      prev_lost = TRUE;
      continue;
    }
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out), i * GST_MSECOND);
    if (GST_BUFFER_FLAG_IS_SET (out, GST_BUFFER_FLAG_DISCONT))
      marked++;
    fail_unless_equals_int (!!GST_BUFFER_FLAG_IS_SET (out,
                                GST_BUFFER_FLAG_DISCONT),
        !!prev_lost);
    after_drop += prev_lost;
    prev_lost = FALSE;
    gst_buffer_unref (out);
  }
  fail_unless (drops > 1000 && marked == after_drop && marked > 300);

  /* off: nothing marked (after the first buffer, which may still carry
   * the mark of a drop just before the change), and the buffers pass
   * as they are, even when held elsewhere */
  g_object_set (loss_element (h), "mark-discont", FALSE, NULL);
  {
    guint passed = 0, copies = 0, flagged = 0;

    for (i = 0; i < 2000; i++) {
      GstBuffer *in = gst_buffer_new (), *out;
      fail_unless_equals_int (gst_harness_push (h, gst_buffer_ref (in)),
          GST_FLOW_OK);
      if ((out = gst_harness_try_pull (h))) {
        if (passed++ > 0) {
          flagged += GST_BUFFER_FLAG_IS_SET (out, GST_BUFFER_FLAG_DISCONT) != 0;
          copies += out != in;
        }
        gst_buffer_unref (out);
      }
      gst_buffer_unref (in);
    }
    fail_unless (passed > 1000);
    fail_unless_equals_int (flagged, 0);
    fail_unless_equals_int (copies, 0);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_seed)
{
  const guint n = 20000;
  guint8 *a = g_malloc (n), *b = g_malloc (n), *c = g_malloc (n);
  GstBuffer *buf = gst_buffer_new ();
  GstHarness *h;
  guint i, differ = 0;

  h = loss_harness ("loss-rate=10 burst-length=2 seed=77 mark-discont=false");
  push_many (h, buf, n, a, NULL);
  gst_harness_teardown (h);
  h = loss_harness ("loss-rate=10 burst-length=2 seed=77 mark-discont=false");
  push_many (h, buf, n, b, NULL);
  /* setting the seed while playing restarts the generator */
  g_object_set (loss_element (h), "seed", G_GUINT64_CONSTANT (77), NULL);
  push_many (h, buf, n, c, NULL);
  gst_harness_teardown (h);
  fail_unless (memcmp (a, b, n) == 0);
  fail_unless (memcmp (a, c, n) == 0);
  h = loss_harness ("loss-rate=10 burst-length=2 seed=78 mark-discont=false");
  push_many (h, buf, n, c, NULL);
  gst_harness_teardown (h);
  for (i = 0; i < n; i++)
    differ += a[i] != c[i];
  fail_unless (differ > 500, "seeds 77 and 78 differ at %u buffers", differ);
  gst_buffer_unref (buf);
  g_free (a);
  g_free (b);
  g_free (c);
}

GST_END_TEST;

/* Same seed and burst length, higher rate: a superset of the drops. */
GST_START_TEST (test_cumulative_by_seed)
{
  const guint n = 50000;
  guint8 *lo = g_malloc (n), *hi = g_malloc (n);
  GstBuffer *buf = gst_buffer_new ();
  GstHarness *h;
  guint i, lost_lo = 0, lost_hi = 0;

  h = loss_harness ("loss-rate=5 burst-length=3 seed=3 mark-discont=false");
  push_many (h, buf, n, lo, NULL);
  gst_harness_teardown (h);
  h = loss_harness ("loss-rate=20 burst-length=3 seed=3 mark-discont=false");
  push_many (h, buf, n, hi, NULL);
  gst_harness_teardown (h);
  for (i = 0; i < n; i++) {
    fail_if (lo[i] && !hi[i], "buffer %u lost at 5%% but not at 20%%", i);
    lost_lo += lo[i];
    lost_hi += hi[i];
  }
  fail_unless (lost_hi > 3 * lost_lo);
  gst_buffer_unref (buf);
  g_free (lo);
  g_free (hi);
}

GST_END_TEST;

GST_START_TEST (test_live_change)
{
  GstHarness *h = loss_harness ("seed=1 mark-discont=false");
  GstBuffer *buf = gst_buffer_new ();
  guint64 lost;

  /* default: nothing lost */
  fail_unless_equals_uint64 (push_many (h, buf, 10000, NULL, NULL), 0);
  g_object_set (loss_element (h), "burst-length", 4.0, "loss-rate", 40.0, NULL);
  lost = push_many (h, buf, 20000, NULL, NULL);
  fail_unless (lost > 7000 && lost < 9000, "%" G_GUINT64_FORMAT " lost", lost);
  g_object_set (loss_element (h), "loss-rate", 0.0, NULL);
  /* the burst in progress ends (mean 4), then nothing more */
  push_many (h, buf, 200, NULL, NULL);
  fail_unless_equals_uint64 (push_many (h, buf, 10000, NULL, NULL), 0);
  gst_buffer_unref (buf);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* loss-rate=70 burst-length=4 read back 66.67 % (capped at the default
 * burst length 2 when it was set, and kept capped) while burst-length=4
 * loss-rate=70 gave 70 %: both orders now give the same model, on the
 * launch line and live. */
GST_START_TEST (test_property_order)
{
  const gchar *lines[] = { "loss-rate=70 burst-length=4",
    "burst-length=4 loss-rate=70" };
  gdouble rate[2], p[2], r[2];
  guint i;

  for (i = 0; i < 2; i++) {
    GstHarness *h = loss_harness (lines[i]);

    g_object_get (loss_element (h), "loss-rate", &rate[i], "p", &p[i], "r",
        &r[i], NULL);
    gst_harness_teardown (h);
  }
  fail_unless (fabs (rate[0] - 70.0) < 1e-9, "%g", rate[0]);
  fail_unless (rate[0] == rate[1] && p[0] == p[1] && r[0] == r[1]);
  {
    GstHarness *h = loss_harness ("seed=1");
    GstElement *e = loss_element (h);

    g_object_set (e, "loss-rate", 70.0, NULL);
    g_object_get (e, "loss-rate", &rate[0], NULL);
    fail_unless (fabs (rate[0] - 200.0 / 3.0) < 1e-9, "%g", rate[0]);
    g_object_set (e, "burst-length", 4.0, NULL);
    g_object_get (e, "loss-rate", &rate[0], "p", &p[0], NULL);
    fail_unless (fabs (rate[0] - 70.0) < 1e-9, "%g", rate[0]);
    fail_unless (p[0] == p[1]);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

static gchar *
temp_path (const gchar *name)
{
  return g_build_filename (g_get_tmp_dir (), name, NULL);
}

GST_START_TEST (test_record_replay)
{
  const guint n = 10000;
  gchar *path = temp_path ("gilbertloss-test-pattern.txt");
  gchar *props, *text = NULL;
  guint8 *rec = g_malloc (n), *rep = g_malloc (n);
  GstBuffer *buf = gst_buffer_new ();
  GstHarness *h;
  gsize len = 0, i, k = 0, lost = 0, lost_cum = 0;

  props = g_strdup_printf ("loss-rate=10 burst-length=3 seed=11 "
                           "mark-discont=false pattern-mode=record "
                           "pattern-location=\"%s\"",
      path);
  h = loss_harness (props);
  push_many (h, buf, n, rec, NULL);
  gst_harness_teardown (h); /* stop: the file is complete */
  g_free (props);

  /* the file: one 0/1 per buffer, whitespace between */
  fail_unless (g_file_get_contents (path, &text, &len, NULL));
  for (i = 0; i < len; i++) {
    if (g_ascii_isspace (text[i]))
      continue;
    fail_unless (text[i] == '0' || text[i] == '1');
    fail_unless (k < n && text[i] - '0' == rec[k]);
    k++;
  }
  fail_unless_equals_uint64 (k, n);
  g_free (text);

  /* replay: the same drops, whatever the seed; past the end all pass */
  props = g_strdup_printf ("seed=999 mark-discont=false pattern-mode=replay "
                           "pattern-location=\"%s\"",
      path);
  h = loss_harness (props);
  push_many (h, buf, n, rep, NULL);
  fail_unless (memcmp (rec, rep, n) == 0);
  fail_unless_equals_uint64 (push_many (h, buf, 500, NULL, NULL), 0);
  gst_harness_teardown (h);
  g_free (props);

  /* replay with a higher rate: the paper's cumulative pattern */
  props = g_strdup_printf ("loss-rate=25 burst-length=3 seed=5 "
                           "mark-discont=false pattern-mode=replay "
                           "pattern-location=\"%s\"",
      path);
  h = loss_harness (props);
  push_many (h, buf, n, rep, NULL);
  gst_harness_teardown (h);
  g_free (props);
  for (i = 0; i < n; i++) {
    fail_if (rec[i] && !rep[i], "cumulative replay kept buffer %u", (guint) i);
    lost += rec[i];
    lost_cum += rep[i];
  }
  fail_unless_equals_uint64 (lost_cum, n / 4);
  fail_unless (lost < lost_cum);

  g_unlink (path);
  g_free (path);
  gst_buffer_unref (buf);
  g_free (rec);
  g_free (rep);
}

GST_END_TEST;

/* Bringing the element up fails with an error message. */
static void
expect_start_error (const gchar *mode, const gchar *location)
{
  GstElement *e = gst_element_factory_make ("gilbertloss", NULL);
  GstBus *bus = gst_bus_new ();
  GstMessage *msg;

  fail_unless (e != NULL);
  gst_element_set_bus (e, bus);
  gst_util_set_object_arg (G_OBJECT (e), "pattern-mode", mode);
  if (location)
    g_object_set (e, "pattern-location", location, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  fail_unless (msg != NULL, "no error for mode %s, location %s", mode,
      location ? location : "(none)");
  gst_message_unref (msg);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
}

/* Replay of a 764-entry pattern extended to 30 % with burst-length=1e9:
 * the state change used to take 22-193 s (71 s for this one); it must
 * reach PLAYING and drop exactly 229 (the test would time out before). */
GST_START_TEST (test_replay_long_bursts)
{
  gchar *path = temp_path ("gilbertloss-test-long.txt");
  gchar *props, *text = g_strnfill (764, '0');
  GstBuffer *buf = gst_buffer_new ();
  GstHarness *h;

  fail_unless (g_file_set_contents (path, text, -1, NULL));
  props = g_strdup_printf ("loss-rate=30 burst-length=1e9 seed=5 "
                           "mark-discont=false pattern-mode=replay "
                           "pattern-location=\"%s\"",
      path);
  h = loss_harness (props);
  fail_unless_equals_uint64 (push_many (h, buf, 764, NULL, NULL), 229);
  gst_harness_teardown (h);
  g_unlink (path);
  g_free (props);
  g_free (path);
  g_free (text);
  gst_buffer_unref (buf);
}

GST_END_TEST;

GST_START_TEST (test_bad_files)
{
  gchar *bad = temp_path ("gilbertloss-test-bad.txt");
  gchar *missing = temp_path ("gilbertloss-test-missing/none.txt");

  fail_unless (g_file_set_contents (bad, "0101 # fine\n01x0\n", -1, NULL));
  expect_start_error ("replay", bad);
  expect_start_error ("replay", missing);
  expect_start_error ("record", missing);
  expect_start_error ("replay", NULL);
  expect_start_error ("record", NULL);
  g_unlink (bad);
  g_free (bad);
  g_free (missing);
}

GST_END_TEST;

static Suite *
gilbertloss_suite (void)
{
  Suite *s = suite_create ("gilbertloss");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_statistics);
  tcase_add_test (tc, test_netem_parameters);
  tcase_add_test (tc, test_discont);
  tcase_add_test (tc, test_seed);
  tcase_add_test (tc, test_cumulative_by_seed);
  tcase_add_test (tc, test_live_change);
  tcase_add_test (tc, test_record_replay);
  tcase_add_test (tc, test_replay_long_bursts);
  tcase_add_test (tc, test_property_order);
  tcase_add_test (tc, test_bad_files);
  return s;
}

GST_CHECK_MAIN (gilbertloss);
