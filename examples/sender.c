/* Sends the grid animation over RTP: appsrc ! wfenc ! rtpwfpay ! udpsink.
 * Usage: sender PORT [FRAMES] */
#include <gst/gst.h>
#include <gst/wireframe/gstwireframe.h>
#include <stdlib.h>
#include "grid.h"

int
main (int argc, char **argv)
{
  unsigned frames = argc > 2 ? (unsigned) atoi (argv[2]) : 100;
  float pos[GRID_FLOATS];
  uint32_t faces[GRID_FACE_INDICES];
  GstFlowReturn ret;
  GError *err = NULL;

  gst_init (&argc, &argv);
  /* the model: a named node, its reference positions and its faces */
  WfGstModel *model = wf_gst_model_new ();
  grid_frame (0, pos);
  grid_faces (faces);
  if (!wf_gst_model_add_node (model, "grid", pos, GRID_FLOATS, faces,
          GRID_FACE_INDICES, NULL, 0, &err))
    g_error ("%s", err->message);
  WfGstInfo *info = wf_gst_info_new (model, GRID_FPS, 1);
  GstCaps *caps = wf_gst_info_to_caps (info);

  gchar *desc = g_strdup_printf ("appsrc name=src format=time ! " GRID_ENCODER
                                 " ! rtpwfpay config-interval=-1 ! udpsink "
                                 "host=127.0.0.1 port=%s",
      argc > 1 ? argv[1] : "5004");
  GstElement *pipeline = gst_parse_launch (desc, &err);
  if (!pipeline)
    g_error ("%s", err->message);
  GstElement *src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
  g_object_set (src, "caps", caps, NULL);
  gst_element_set_state (pipeline, GST_STATE_PLAYING);

  for (unsigned k = 0; k < frames; k++) {
    grid_frame (k, pos);
    GstBuffer *buf = wf_gst_info_new_buffer (info, pos, GRID_FLOATS);
    GST_BUFFER_PTS (buf) = gst_util_uint64_scale (k, GST_SECOND, GRID_FPS);
    GST_BUFFER_DURATION (buf) = GST_SECOND / GRID_FPS;
    g_signal_emit_by_name (src, "push-buffer", buf, &ret);
    gst_buffer_unref (buf);
  }
  g_signal_emit_by_name (src, "end-of-stream", &ret);
  GstMessage *msg = gst_bus_timed_pop_filtered (GST_ELEMENT_BUS (pipeline),
      GST_CLOCK_TIME_NONE, GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  int failed = GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR;

  gst_message_unref (msg);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (pipeline);
  gst_caps_unref (caps);
  wf_gst_info_free (info);
  wf_gst_model_unref (model);
  g_free (desc);
  return failed;
}
