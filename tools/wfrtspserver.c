/*
 * wfrtspserver: an RTSP server (gst-rtsp-server) for the talking head with
 * its audio ticks, from one shared media: pay0 the audio (Opus), pay1 the
 * wireframe (wfenc ! rtpwfpay). Listens on 127.0.0.1 only unless told
 * otherwise, and so do its media UDP sockets (an address pool of that one
 * address: without one, gst-rtsp-server binds them on 0.0.0.0 and [::]).
 *
 *   wfrtspserver [--address A] [--port N] [--user U --password P]
 *                [--key-int N] [--seconds S]
 *
 * --address is the one local address the server and its media use
 * (default 127.0.0.1; RTP goes out over UDP, or over the RTSP connection
 * for clients asking for TCP). --port 0 (the default) takes a free port.
 * With --user and --password, clients must log in (RTSP basic
 * authentication, gst-rtsp-server's GstRTSPAuth: rtspsrc user-id/user-pw);
 * basic authentication sends the password readable by anyone on the path,
 * so use it on trusted networks or with RTSP over TLS in front. The server
 * prints its URL on the first line of stdout ("rtsp://ADDRESS:PORT/wireframe")
 * and serves until interrupted or, with --seconds, for that long.
 */
#include <gst/gst.h>
#include <gst/rtsp-server/rtsp-server.h>
#include <glib-unix.h>
#include <stdio.h>
#include <string.h>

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
  gchar *address = NULL, *user = NULL, *password = NULL;
  GInetAddress *inet;
  GOptionEntry entries[] = {
    { "address", 0, 0, G_OPTION_ARG_STRING, &address,
        "Local address to listen on, RTSP and media (default 127.0.0.1)", "A" },
    { "user", 0, 0, G_OPTION_ARG_STRING, &user,
        "User name clients must give (with --password)", "U" },
    { "password", 0, 0, G_OPTION_ARG_STRING, &password,
        "Password clients must give (with --user)", "P" },
    { "port", 0, 0, G_OPTION_ARG_INT, &port,
        "TCP port of the server (0 = a free one)", "N" },
    { "key-int", 0, 0, G_OPTION_ARG_INT, &key_int,
        "wfenc key-int-max: clients joining later wait at most this many "
        "frames for an I-frame (default 30)",
        "N" },
    { "seconds", 0, 0, G_OPTION_ARG_DOUBLE, &seconds,
        "Stop after this long (0 = until interrupted)", "S" },
    G_OPTION_ENTRY_NULL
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
  if (!address)
    address = g_strdup ("127.0.0.1");
  inet = g_inet_address_new_from_string (address);
  if (!inet || g_inet_address_get_is_any (inet)
      || g_inet_address_get_is_multicast (inet)) {
    g_printerr ("wfrtspserver: --address needs one local unicast IP address, "
                "not \"%s\"\n",
        address);
    if (inet)
      g_object_unref (inet);
    return 2;
  }
  g_object_unref (inet);
  if ((user == NULL) != (password == NULL)
      || (user && (!*user || strchr (user, ':')))) {
    g_printerr ("wfrtspserver: --user and --password go together (a user "
                "name without ':')\n");
    return 2;
  }

  loop = g_main_loop_new (NULL, FALSE);
  server = gst_rtsp_server_new ();
  gst_rtsp_server_set_address (server, address);
  service = g_strdup_printf ("%d", port);
  gst_rtsp_server_set_service (server, service);
  g_free (service);

  /* live sources: the media is shared, so every client sees the same
   * instant; config packets go out before every I-frame so that a client
   * joining late starts at the next one */
  launch = g_strdup_printf (
      "( wftestsrc is-live=true ! wfenc key-int-max=%d "
      "! rtpwfpay name=pay1 pt=96 config-interval=-1 "
      "audiotestsrc is-live=true wave=ticks tick-interval=300000000 "
      "freq=1000 volume=0.8 ! audioconvert ! audioresample ! opusenc ! "
      "rtpopuspay name=pay0 pt=97 )",
      key_int);
  factory = gst_rtsp_media_factory_new ();
  gst_rtsp_media_factory_set_launch (factory, launch);
  gst_rtsp_media_factory_set_shared (factory, TRUE);
  g_free (launch);
  {
    /* the media's UDP sockets on the server's address only (ttl 0:
     * unicast); ports from the whole unprivileged range */
    GstRTSPAddressPool *pool = gst_rtsp_address_pool_new ();

    if (!gst_rtsp_address_pool_add_range (pool, address, address, 1024, 65535,
            0)) {
      g_printerr ("wfrtspserver: cannot use %s for the media\n", address);
      return 2;
    }
    gst_rtsp_media_factory_set_address_pool (factory, pool);
    g_object_unref (pool);
  }
  if (user) {
    GstRTSPAuth *auth = gst_rtsp_auth_new ();
    GstRTSPToken *token = gst_rtsp_token_new (GST_RTSP_TOKEN_MEDIA_FACTORY_ROLE,
        G_TYPE_STRING, "viewer", NULL);
    GstRTSPPermissions *perms = gst_rtsp_permissions_new ();
    gchar *basic = gst_rtsp_auth_make_basic (user, password);

    /* only this user may see and play the media; anyone else gets 401 */
    gst_rtsp_auth_add_basic (auth, basic, token);
    gst_rtsp_auth_set_supported_methods (auth, GST_RTSP_AUTH_BASIC);
    g_free (basic);
    gst_rtsp_token_unref (token);
    gst_rtsp_server_set_auth (server, auth);
    g_object_unref (auth);
    gst_rtsp_permissions_add_role (perms, "viewer",
        GST_RTSP_PERM_MEDIA_FACTORY_ACCESS, G_TYPE_BOOLEAN, TRUE,
        GST_RTSP_PERM_MEDIA_FACTORY_CONSTRUCT, G_TYPE_BOOLEAN, TRUE, NULL);
    gst_rtsp_media_factory_set_permissions (factory, perms);
    gst_rtsp_permissions_unref (perms);
  }
  mounts = gst_rtsp_server_get_mount_points (server);
  gst_rtsp_mount_points_add_factory (mounts, "/wireframe", factory);
  g_object_unref (mounts);

  id = gst_rtsp_server_attach (server, NULL);
  if (!id) {
    g_printerr ("wfrtspserver: cannot listen on %s:%d\n", address, port);
    g_object_unref (server);
    g_main_loop_unref (loop);
    return 1;
  }
  if (strchr (address, ':'))
    g_print ("rtsp://[%s]:%d/wireframe\n", address,
        gst_rtsp_server_get_bound_port (server));
  else
    g_print ("rtsp://%s:%d/wireframe\n", address,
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
  g_free (address);
  g_free (user);
  g_free (password);
  return 0;
}
