/* libgstwireframe-1.0: everything a GStreamer application needs to send and
 * receive wireframe streams. #include <gst/wireframe/gstwireframe.h>;
 * pkg-config gstreamer-wireframe-1.0. docs/embedding.md walks through it. */
#ifndef GST_WIREFRAME_H
#define GST_WIREFRAME_H

#include <gst/wireframe/wfgstapi.h>
#include <gst/wireframe/wfmodel.h>
#include <gst/wireframe/wfinfo.h>
#include <gst/wireframe/wfmeta.h>
#include <gst/wireframe/wfcaps.h>

#endif
