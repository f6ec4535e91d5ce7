/* Receives the grid animation over RTP (udpsrc ! [gilbertloss] !
 * rtpjitterbuffer ! rtpwfdepay ! wfdec ! appsink) and checks what the
 * application gets against its own generator: the faces, every decoded
 * position within the quantiser's bound, continuous frame numbers, lost
 * frames marked concealed.
 * Usage: receiver FRAMES [LOSS_PERCENT [SEED]]; prints "port N" first. */
#include <gst/gst.h>
#include <gst/wireframe/gstwireframe.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "grid.h"

int
main (int argc, char **argv)
{
  unsigned frames = argc > 1 ? (unsigned) atoi (argv[1]) : 100;
  double loss = argc > 2 ? atof (argv[2]) : 0.0;
  unsigned seed = argc > 3 ? (unsigned) atoi (argv[3]) : 1;
  /* half a quantiser step of 2 * GRID_RANGE / (GRID_LEVELS - 1), plus float
   * rounding */
  const float bound = GRID_RANGE / (GRID_LEVELS - 1) * 1.01f + 1e-6f;
  float want[GRID_FLOATS];
  uint32_t faces[GRID_FACE_INDICES];
  WfGstInfo *info = NULL;
  GError *err = NULL;
  guint64 last = GST_BUFFER_OFFSET_NONE, delta = 0;
  unsigned received = 0, concealed = 0, drifting = 0, checked = 0, bad = 0,
           gaps = 0;
  int last_k = -1, have_delta = 0;
  float max_err = 0.0f;

  gst_init (&argc, &argv);
  gchar *desc = g_strdup_printf (
      "udpsrc name=udp address=127.0.0.1 port=0 "
      "caps=\"application/x-rtp,media=application,clock-rate=90000,"
      "encoding-name=X-WIREFRAME,payload=96\" ! gilbertloss loss-rate=%g "
      "burst-length=2 seed=%u ! rtpjitterbuffer latency=200 do-lost=true ! "
      "rtpwfdepay ! wfdec ! appsink name=sink sync=false",
      loss, seed);
  GstElement *pipeline = gst_parse_launch (desc, &err);
  if (!pipeline)
    g_error ("%s", err->message);
  GstElement *sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  GstElement *udp = gst_bin_get_by_name (GST_BIN (pipeline), "udp");
  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  gint port = 0;
  g_object_get (udp, "port", &port, NULL);
  g_print ("port %d\n", port);
  fflush (stdout);
  grid_faces (faces);

  GstSample *sample;
  /* 60 s for the sender to start, then the stream ends after 3 s of silence
   * or with the last frame */
  while (g_signal_emit_by_name (sink, "try-pull-sample",
             (GstClockTime) (received ? 3 : 60) * GST_SECOND, &sample),
      sample) {
    GstBuffer *buf = gst_sample_get_buffer (sample);
    WfGstFrame frame;

    if (!info) {
      /* everything about the stream comes from the caps */
      info = wf_gst_info_new_from_caps (gst_sample_get_caps (sample), &err);
      if (!info)
        g_error ("%s", err->message);
      guint n;
      const guint32 *got = wf_gst_model_get_node_faces (info->model, 0, &n);
      if (info->n_nodes != 1 || info->n_vertices != GRID_VERTICES
          || strcmp (wf_gst_model_get_node_name (info->model, 0), "grid")
          || n != GRID_FACE_INDICES || memcmp (got, faces, sizeof faces)) {
        g_printerr ("the received model differs from the sent one\n");
        return 1;
      }
      g_print ("model: node \"grid\", %u vertices, %u faces, equal to the "
               "sender's\n",
          info->n_vertices, n / 3);
    }
    if (!wf_gst_frame_map (&frame, info, buf, GST_MAP_READ))
      g_error ("a buffer is not a frame of the model");
    WfGstFrameMeta *meta = wf_gst_buffer_get_frame_meta (buf);
    if (!meta || frame.number == GST_BUFFER_OFFSET_NONE)
      g_error ("a frame without number or meta");
    if (last != GST_BUFFER_OFFSET_NONE && frame.number != last + 1) {
      g_printerr ("frame number %" G_GUINT64_FORMAT " after %" G_GUINT64_FORMAT
                  "\n",
          frame.number, last);
      gaps++;
    }
    last = frame.number;
    received++;
    if (meta->concealed) {
      concealed++;
    } else {
      /* the sender's frame k; output frame numbers follow it one to one */
      guint64 k = (guint64) meta->coded_number;
      if (!have_delta) {
        delta = k - frame.number;
        have_delta = 1;
      } else if (k != ((frame.number + delta) & 0xffff)) {
        g_printerr ("frame %" G_GUINT64_FORMAT
                    " is coded frame %" G_GUINT64_FORMAT
                    ", expected %" G_GUINT64_FORMAT "\n",
            frame.number, k, frame.number + delta);
        bad++;
      }
      last_k = (int) k;
      if (meta->drift) {
        drifting++;
      } else {
        guint n;
        const float *p = wf_gst_frame_node (&frame, 0, &n);
        grid_frame ((unsigned) k, want);
        for (unsigned i = 0; i < 3 * n; i++) {
          float e = fabsf (p[i] - want[i]);
          max_err = MAX (max_err, e);
          if (e > bound)
            bad++;
        }
        checked++;
      }
    }
    wf_gst_frame_unmap (&frame);
    gst_sample_unref (sample);
    if (last_k == (int) frames - 1)
      break;
  }
  gst_element_set_state (pipeline, GST_STATE_NULL);
  g_print ("frames %u (numbers continuous: %s), concealed %u, drifting %u, "
           "checked %u: max error %.6f (bound %.6f)\n",
      received, gaps ? "no" : "yes", concealed, drifting, checked, max_err,
      bound);
  /* frames may be lost, but most must arrive, and under loss some must be
   * concealed (and say so) */
  if (bad || gaps || received < frames * 8 / 10 || checked == 0
      || (loss > 0 && concealed == 0)) {
    g_printerr ("receiver checks failed\n");
    return 1;
  }
  gst_object_unref (udp);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  wf_gst_info_free (info);
  g_free (desc);
  return 0;
}
