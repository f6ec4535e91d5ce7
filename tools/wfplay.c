/*
 * wfplay: runs a gst-launch-1.0 style pipeline that cannot reach EOS as a
 * whole, and ends it cleanly.
 *
 *   wfplay [options] [--recipe NAME [--set NAME=VALUE ...]] [-- PIPELINE]
 *
 * A receive-only rtpbin never ends its RTCP output, a sending one not
 * always, so gst-launch-1.0 would never return. wfplay ends the pipeline
 * when the named sinks have had EOS: at the end of stream, on the sender's
 * RTCP BYE (--end-on-bye), after --timeout, --for seconds after the sinks'
 * first data, or an interrupt, each of which sends EOS into it first; then
 * it stops it, so that file sinks finish their files (wfsink writes the PC2
 * frame count, wavenc its header). --for measures a receiver's run from its
 * first frame, whatever its start-up (an RTSP setup on a busy machine) took.
 *
 * The pipeline is the expansion of the --recipe files (pipelines/NAME.pipeline,
 * tools/recipe.h; --set gives their variables), followed by the PIPELINE
 * text after "--". pipelines/sender.sh and receiver.sh run this way.
 *
 * Exit status 0 when the sinks reached EOS, 1 on an error or when they did
 * not in time, 2 on usage errors.
 */
#include <gst/gst.h>
#include <glib-unix.h>

#include <string.h>

#include "recipe.h"

static gchar **opt_eos_on = NULL;
static gdouble opt_timeout = 0;
static gdouble opt_for = 0;
static gchar *opt_bye = NULL;
static gchar **opt_recipes = NULL, **opt_sets = NULL;
static gboolean opt_print = FALSE;

typedef struct
{
  GstElement *pipeline;
  GMainLoop *loop;
  gint pending; /* --eos-on sinks still waiting for EOS */
  gint starved; /* --eos-on sinks still waiting for their first buffer */
  gboolean eos_sent, failed;
  guint grace;
  gint bye_seen;
} Player;

static gboolean
play_quit (gpointer data)
{
  g_main_loop_quit (((Player *) data)->loop);
  return G_SOURCE_REMOVE;
}

static GstPadProbeReturn
play_on_eos (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Player *p = data;

  if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) != GST_EVENT_EOS)
    return GST_PAD_PROBE_OK;
  /* quit from the main loop, which then stops the pipeline, a moment
   * later: the sink has handled the EOS by then (a wavenc before it has
   * written its header), and a sending rtpbin, which schedules its RTCP BYE
   * when the EOS passes, has sent it (its RTCP output does not always end:
   * rtpsession may make a new internal source after the BYE) */
  if (g_atomic_int_dec_and_test (&p->pending))
    g_timeout_add (250, play_quit, p);
  return GST_PAD_PROBE_REMOVE;
}

static gboolean play_end (gpointer data);

/* The first buffer at a --eos-on sink: with --for, the last of them starts
 * the run's clock. */
static GstPadProbeReturn
play_on_data (GstPad *pad, GstPadProbeInfo *info, gpointer data)
{
  Player *p = data;

  if (g_atomic_int_dec_and_test (&p->starved))
    g_timeout_add ((guint) (opt_for * 1000), play_end, p);
  return GST_PAD_PROBE_REMOVE;
}

static gboolean
play_grace_over (gpointer data)
{
  Player *p = data;

  g_printerr ("wfplay: the sinks did not all reach EOS in time\n");
  p->failed = TRUE;
  p->grace = 0;
  g_main_loop_quit (p->loop);
  return G_SOURCE_REMOVE;
}

/* Sends EOS into the pipeline (to its sources), then allows 5 s for it to
 * reach the sinks. */
static gboolean
play_end (gpointer data)
{
  Player *p = data;

  if (!p->eos_sent) {
    p->eos_sent = TRUE;
    gst_element_send_event (p->pipeline, gst_event_new_eos ());
    p->grace = g_timeout_add_seconds (5, play_grace_over, p);
  }
  return G_SOURCE_REMOVE;
}

/* The sender said BYE (its stream ended): give the jitterbuffers a second
 * to hand out what they hold, then end. */
static void
play_on_bye (GstElement *rtpbin, guint session, guint ssrc, gpointer data)
{
  Player *p = data;

  if (g_atomic_int_compare_and_exchange (&p->bye_seen, 0, 1))
    g_timeout_add (1000, play_end, p);
}

static gboolean
play_on_signal (gpointer data)
{
  play_end (data);
  return G_SOURCE_CONTINUE;
}

static gboolean
play_on_bus (GstBus *bus, GstMessage *msg, gpointer data)
{
  Player *p = data;

  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *e = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &e, &dbg);
    g_printerr ("wfplay: %s: %s (%s)\n", GST_OBJECT_NAME (msg->src), e->message,
        dbg ? dbg : "");
    g_clear_error (&e);
    g_free (dbg);
    p->failed = TRUE;
    g_main_loop_quit (p->loop);
  } else if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_EOS) {
    g_main_loop_quit (p->loop);
  }
  return TRUE;
}

/* The pipeline: the recipes expanded, then the text after "--". */
static GstElement *
build (int argc, char **argv, gboolean *printed)
{
  Recipe *r = recipe_new ();
  GstElement *p = NULL;
  GError *e = NULL;
  gboolean ok = TRUE;

  for (guint i = 0; opt_sets && opt_sets[i] && ok; i++)
    ok = recipe_set_assignment (r, opt_sets[i], &e);
  for (guint i = 0; opt_recipes && opt_recipes[i] && ok; i++)
    ok = recipe_add (r, opt_recipes[i], &e);
  if (ok && argc > 1)
    recipe_add_argv (r, argv + 1);
  if (ok && !*recipe_text (r)) {
    g_printerr ("wfplay: no pipeline given (--recipe or -- PIPELINE)\n");
  } else if (ok && opt_print) {
    g_print ("%s\n", recipe_text (r));
    *printed = TRUE;
  } else if (ok) {
    p = recipe_launch (r, &e);
  }
  if (e)
    g_printerr ("wfplay: %s\n", e->message);
  g_clear_error (&e);
  recipe_free (r);
  return p;
}

static int
play (int argc, char **argv)
{
  Player p = { NULL, NULL, 0, 0, FALSE, FALSE, 0, 0 };
  GstBus *bus;
  guint watch, sig_int, sig_term, timer = 0;
  gboolean printed = FALSE;

  if (opt_for > 0 && !opt_eos_on) {
    g_printerr (
        "wfplay: --for needs --eos-on (the sinks whose data it waits for)\n");
    return 2;
  }
  p.pipeline = build (argc, argv, &printed);
  if (!p.pipeline)
    return printed ? 0 : 2;
  for (guint i = 0; opt_eos_on && opt_eos_on[i]; i++) {
    GstElement *el = GST_IS_BIN (p.pipeline)
        ? gst_bin_get_by_name (GST_BIN (p.pipeline), opt_eos_on[i])
        : NULL;
    GstPad *pad = el ? gst_element_get_static_pad (el, "sink") : NULL;

    if (!pad) {
      g_printerr ("wfplay: no element \"%s\" with a sink pad\n", opt_eos_on[i]);
      if (el)
        gst_object_unref (el);
      gst_object_unref (p.pipeline);
      return 2;
    }
    p.pending++;
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, play_on_eos,
        &p, NULL);
    if (opt_for > 0) {
      p.starved++;
      gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, play_on_data, &p,
          NULL);
    }
    gst_object_unref (pad);
    gst_object_unref (el);
  }
  if (opt_bye) {
    GstElement *rb = GST_IS_BIN (p.pipeline)
        ? gst_bin_get_by_name (GST_BIN (p.pipeline), opt_bye)
        : NULL;

    if (!rb || !g_signal_lookup ("on-bye-ssrc", G_OBJECT_TYPE (rb))) {
      g_printerr ("wfplay: no rtpbin \"%s\"\n", opt_bye);
      if (rb)
        gst_object_unref (rb);
      gst_object_unref (p.pipeline);
      return 2;
    }
    g_signal_connect (rb, "on-bye-ssrc", G_CALLBACK (play_on_bye), &p);
    gst_object_unref (rb);
  }
  p.loop = g_main_loop_new (NULL, FALSE);
  bus = gst_element_get_bus (p.pipeline);
  watch = gst_bus_add_watch (bus, play_on_bus, &p);
  gst_object_unref (bus);
  sig_int = g_unix_signal_add (SIGINT, play_on_signal, &p);
  sig_term = g_unix_signal_add (SIGTERM, play_on_signal, &p);
  if (opt_timeout > 0)
    timer = g_timeout_add ((guint) (opt_timeout * 1000), play_end, &p);
  if (gst_element_set_state (p.pipeline, GST_STATE_PLAYING)
      == GST_STATE_CHANGE_FAILURE) {
    g_printerr ("wfplay: the pipeline did not start\n");
    p.failed = TRUE;
  } else {
    g_main_loop_run (p.loop);
  }
  /* stopping finishes the files (wfsink writes the PC2 frame count) */
  gst_element_set_state (p.pipeline, GST_STATE_NULL);
  if (timer && !p.eos_sent)
    g_source_remove (timer);
  if (p.grace)
    g_source_remove (p.grace);
  g_source_remove (sig_int);
  g_source_remove (sig_term);
  g_source_remove (watch);
  g_main_loop_unref (p.loop);
  gst_object_unref (p.pipeline);
  return p.failed ? 1 : 0;
}

static GOptionEntry entries[] = {
  { "eos-on", 0, 0, G_OPTION_ARG_STRING_ARRAY, &opt_eos_on,
      "End when this element (by name) has had EOS; repeat for several "
      "(default: when the whole pipeline reaches EOS)",
      "NAME" },
  { "timeout", 0, 0, G_OPTION_ARG_DOUBLE, &opt_timeout,
      "After S seconds send EOS into the pipeline (0 = never)", "S" },
  { "for", 0, 0, G_OPTION_ARG_DOUBLE, &opt_for,
      "Send EOS into the pipeline S seconds after every --eos-on sink has "
      "had its first buffer (0 = never; --timeout still ends it at the "
      "latest)",
      "S" },
  { "end-on-bye", 0, 0, G_OPTION_ARG_STRING, &opt_bye,
      "Send EOS into the pipeline 1 s after the first RTCP BYE that this "
      "rtpbin (by name) receives",
      "NAME" },
  { "recipe", 0, 0, G_OPTION_ARG_FILENAME_ARRAY, &opt_recipes,
      "Expand this recipe into the pipeline: a name (pipelines/NAME.pipeline) "
      "or a path; repeat to add more, in order",
      "NAME" },
  { "set", 0, 0, G_OPTION_ARG_STRING_ARRAY, &opt_sets,
      "Give a recipe variable its value; repeat for more", "NAME=VALUE" },
  { "print", 0, 0, G_OPTION_ARG_NONE, &opt_print,
      "Print the pipeline text and exit", NULL },
  G_OPTION_ENTRY_NULL
};

int
main (int argc, char **argv)
{
  GOptionContext *ctx = g_option_context_new ("[-- PIPELINE]");
  GError *err = NULL;
  int rc;

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_add_group (ctx, gst_init_get_option_group ());
  if (!g_option_context_parse (ctx, &argc, &argv, &err)) {
    g_printerr ("wfplay: %s\n", err->message);
    g_clear_error (&err);
    g_option_context_free (ctx);
    return 2;
  }
  g_option_context_free (ctx);
  rc = play (argc, argv);
  g_strfreev (opt_eos_on);
  g_strfreev (opt_recipes);
  g_strfreev (opt_sets);
  g_free (opt_bye);
  gst_deinit ();
  return rc;
}
