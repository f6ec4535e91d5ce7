/* Writes every decoded frame as a PLY mesh with the application's own code:
 * all the receiver needs (nodes, faces, positions) comes from the caps and
 * the buffers through libgstwireframe-1.0.
 *   wftestsrc ! wfenc ! wfdec ! appsink  ->  DIR/frame-00000.ply ...
 * Usage: ply-writer DIR [FRAMES] */
#include <gst/gst.h>
#include <gst/wireframe/gstwireframe.h>
#include <glib/gstdio.h>
#include <stdio.h>
#include <stdlib.h>

/* One PLY file: every node's vertices, then every node's faces with the
 * node's first vertex added to its indices. */
static gboolean
write_ply (const gchar *path, const WfGstInfo *info, WfGstFrame *frame)
{
  WfGstModel *model = info->model;
  guint node, faces = 0, n, f, i;
  FILE *out = fopen (path, "w");

  if (!out)
    return FALSE;
  for (node = 0; node < info->n_nodes; node++)
    g_free (wf_gst_model_get_node_face_sizes (model, node, &n)), faces += n;
  fprintf (out,
      "ply\nformat ascii 1.0\ncomment frame %" G_GUINT64_FORMAT
      "%s\nelement vertex %u\nproperty float x\nproperty float y\n"
      "property float z\nelement face %u\nproperty list uchar uint "
      "vertex_indices\nend_header\n",
      frame->number, frame->concealed ? " (concealed)" : "", info->n_vertices,
      faces);
  for (i = 0; i < info->n_vertices; i++)
    fprintf (out, "%g %g %g\n", frame->positions[3 * i],
        frame->positions[3 * i + 1], frame->positions[3 * i + 2]);
  for (node = 0; node < info->n_nodes; node++) {
    guint offset = wf_gst_model_get_node_offset (model, node), nidx;
    const guint32 *idx = wf_gst_model_get_node_faces (model, node, &nidx);
    guint32 *sizes = wf_gst_model_get_node_face_sizes (model, node, &n);

    for (f = 0; f < n; f++) {
      fprintf (out, "%u", sizes[f]);
      for (i = 0; i < sizes[f]; i++)
        fprintf (out, " %u", offset + *idx++);
      fputc ('\n', out);
    }
    g_free (sizes);
  }
  return fclose (out) == 0;
}

int
main (int argc, char **argv)
{
  const gchar *dir = argc > 1 ? argv[1] : "ply";
  guint frames = argc > 2 ? (guint) atoi (argv[2]) : 10, written = 0;
  WfGstInfo *info = NULL;
  GError *err = NULL;
  GstSample *sample;

  gst_init (&argc, &argv);
  g_mkdir_with_parents (dir, 0755);
  gchar *desc = g_strdup_printf ("wftestsrc num-buffers=%u ! wfenc ! wfdec ! "
                                 "appsink name=sink sync=false",
      frames);
  GstElement *pipeline = gst_parse_launch (desc, &err);
  if (!pipeline)
    g_error ("%s", err->message);
  GstElement *sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  while (g_signal_emit_by_name (sink, "pull-sample", &sample), sample) {
    WfGstFrame frame;

    if (!info
        && !(info = wf_gst_info_new_from_caps (gst_sample_get_caps (sample),
                 &err)))
      g_error ("%s", err->message);
    if (!wf_gst_frame_map (&frame, info, gst_sample_get_buffer (sample),
            GST_MAP_READ))
      g_error ("a buffer is not a frame of the model");
    gchar *path = g_strdup_printf ("%s/frame-%05" G_GUINT64_FORMAT ".ply", dir,
        frame.number);
    if (!write_ply (path, info, &frame))
      g_error ("cannot write %s", path);
    written++;
    g_free (path);
    wf_gst_frame_unmap (&frame);
    gst_sample_unref (sample);
  }
  gst_element_set_state (pipeline, GST_STATE_NULL);
  g_print ("wrote %u PLY files (%u nodes, %u vertices each) to %s\n", written,
      info ? info->n_nodes : 0, info ? info->n_vertices : 0, dir);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  if (info)
    wf_gst_info_free (info);
  g_free (desc);
  return written == frames ? 0 : 1;
}
