/*
 * wfrtspserver: an RTSP server (gst-rtsp-server) for the talking head with
 * its audio ticks, from one shared media: pay0 the audio (Opus), pay1 the
 * wireframe (wfenc ! rtpwfpay). Listens on 127.0.0.1 only.
 *
 *   wfrtspserver [--port N] [--key-int N] [--seconds S]
 *
 * --port 0 (the default) takes a free port. The server prints its URL on the
 * first line of stdout ("rtsp://127.0.0.1:PORT/wireframe") and serves until
 * interrupted or, with --seconds, for that long.
 */
#include <gst/gst.h>
#include <gst/rtsp-server/rtsp-server.h>
#include <glib-unix.h>
#include <stdio.h>

static gboolean
on_quit (gpointer loop)
{
  g_main_loop_quit (loop);
  return G_SOURCE_REMOVE;
}

int
main (int argc, char **argv)
{
  gint port = 0, key_int = 30;
  gdouble seconds = 0;
  GOptionEntry entries[] = {
    {"port", 0, 0, G_OPTION_ARG_INT, &port,
        "TCP port of the server (0 = a free one)", "N"},
    {"key-int", 0, 0, G_OPTION_ARG_INT, &key_int,
        "wfenc key-int-max: clients joining later wait at most this many "
        "frames for an I-frame (default 30)", "N"},
    {"seconds", 0, 0, G_OPTION_ARG_DOUBLE, &seconds,
        "Stop after this long (0 = until interrupted)", "S"},
    {NULL}
  };
  GOptionContext *ctx = g_option_context_new ("- RTSP server of the "
      "wireframe talking head");
  GError *err = NULL;
  GstRTSPServer *server;
  GstRTSPMountPoints *mounts;
  GstRTSPMediaFactory *factory;
  GMainLoop *loop;
  gchar *launch, *service;
  guint id;

  g_option_context_add_main_entries (ctx, entries, NULL);
  g_option_context_add_group (ctx, gst_init_get_option_group ());
  if (!g_option_context_parse (ctx, &argc, &argv, &err)) {
    g_printerr ("wfrtspserver: %s\n", err->message);
    g_clear_error (&err);
    g_option_context_free (ctx);
    return 2;
  }
  g_option_context_free (ctx);
  if (port < 0 || port > 65535 || key_int < 0) {
    g_printerr ("wfrtspserver: --port 0..65535, --key-int >= 0\n");
    return 2;
  }

  loop = g_main_loop_new (NULL, FALSE);
  server = gst_rtsp_server_new ();
  gst_rtsp_server_set_address (server, "127.0.0.1");
  service = g_strdup_printf ("%d", port);
  gst_rtsp_server_set_service (server, service);
  g_free (service);

  /* live sources: the media is shared, so every client sees the same
   * instant; config packets go out before every I-frame so that a client
   * joining late starts at the next one */
  launch = g_strdup_printf ("( wftestsrc is-live=true ! wfenc key-int-max=%d "
      "! rtpwfpay name=pay1 pt=96 config-interval=-1 "
      "audiotestsrc is-live=true wave=ticks tick-interval=300000000 "
      "freq=1000 volume=0.8 ! audioconvert ! audioresample ! opusenc ! "
      "rtpopuspay name=pay0 pt=97 )", key_int);
  factory = gst_rtsp_media_factory_new ();
  gst_rtsp_media_factory_set_launch (factory, launch);
  gst_rtsp_media_factory_set_shared (factory, TRUE);
  g_free (launch);
  mounts = gst_rtsp_server_get_mount_points (server);
  gst_rtsp_mount_points_add_factory (mounts, "/wireframe", factory);
  g_object_unref (mounts);

  id = gst_rtsp_server_attach (server, NULL);
  if (!id) {
    g_printerr ("wfrtspserver: cannot listen on 127.0.0.1:%d\n", port);
    g_object_unref (server);
    g_main_loop_unref (loop);
    return 1;
  }
  g_print ("rtsp://127.0.0.1:%d/wireframe\n",
      gst_rtsp_server_get_bound_port (server));
  fflush (stdout);

  g_unix_signal_add (SIGINT, on_quit, loop);
  g_unix_signal_add (SIGTERM, on_quit, loop);
  if (seconds > 0)
    g_timeout_add ((guint) (seconds * 1000), on_quit, loop);
  g_main_loop_run (loop);

  g_source_remove (id);
  g_object_unref (server);
  g_main_loop_unref (loop);
  return 0;
}
