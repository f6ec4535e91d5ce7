/* wfcmux: application/x-wireframe-coded -> a .wfc file (application/x-wfc). */
#ifndef GST_WFC_MUX_H
#define GST_WFC_MUX_H

#include <gst/gst.h>
#include "wireframe.h"

G_BEGIN_DECLS

/* The media type of the .wfc container (codec/FORMAT.md "Container"). */
#define WF_CAPS_WFC_NAME "application/x-wfc"

#define GST_TYPE_WFC_MUX (gst_wfc_mux_get_type ())
G_DECLARE_FINAL_TYPE (GstWfcMux, gst_wfc_mux, GST, WFC_MUX, GstElement)

struct _GstWfcMux
{
  GstElement parent;
  GstPad *sinkpad, *srcpad;

  /* streaming state */
  WfScene *scene; /* model of the caps; written once */
  gint fps_n, fps_d;
  gboolean header_written;
  gboolean segment_sent;
  guint64 records;        /* frames written */
  guint64 bytes;          /* bytes pushed */
  GstClockTime first_pts; /* PTS of record 0 */
  gboolean gap_warned;
  guint dropped; /* delta frames before the first I-frame */
  guint request_count;
};

GST_ELEMENT_REGISTER_DECLARE (wfcmux);

G_END_DECLS

#endif
