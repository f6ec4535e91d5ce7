/* Caps <-> scene model helpers shared by the wireframe elements.
 *
 * Raw frames:   application/x-wireframe
 * Coded frames: application/x-wireframe-coded
 * Both carry the reference model (wf_scene_serialize) as codec_data; see
 * gst/CAPS.md for every field.
 */
#ifndef WFCAPS_H
#define WFCAPS_H

#include <gst/gst.h>
#include "wireframe.h"
#include <gst/wireframe/wfgstapi.h>

G_BEGIN_DECLS

#define WF_CAPS_RAW_NAME "application/x-wireframe"
#define WF_CAPS_CODED_NAME "application/x-wireframe-coded"

#define WF_CAPS_RAW_TEMPLATE \
  WF_CAPS_RAW_NAME ", framerate = (fraction) [ 1/2147483647, 2147483647/1 ]"
#define WF_CAPS_CODED_TEMPLATE                                      \
  WF_CAPS_CODED_NAME                                                \
  ", profile = (string) { paper, predictive, lowdelay, segment }, " \
  "framerate = (fraction) [ 1/2147483647, 2147483647/1 ]"

/* The serialised model in a new buffer flagged HEADER, or NULL when the
 * scene cannot be serialised. */
WF_GST_API GstBuffer *wf_gst_model_buffer_new (const WfScene *scene);

/* Fixed raw caps for a scene at fps_n/fps_d. */
WF_GST_API GstCaps *wf_gst_caps_new_raw (const WfScene *scene, gint fps_n,
    gint fps_d);

/* Fixed coded caps as a receiver knows them: the raw fields plus the
 * profile (what rtpwfdepay and wfcdemux output). */
WF_GST_API GstCaps *wf_gst_caps_new_coded_stream (const WfScene *scene,
    gint fps_n, gint fps_d, WfProfile profile);

/* Fixed coded caps as wfenc makes them: wf_gst_caps_new_coded_stream plus
 * the encoder's levels and range mode (informative: the frames carry
 * what a decoder needs). */
WF_GST_API GstCaps *wf_gst_caps_new_coded (const WfScene *scene, gint fps_n,
    gint fps_d, WfProfile profile, guint levels, WfRangeMode range);

/* Parses raw or coded caps: checks the media type (expected_name), the
 * frame rate and codec_data and parses the model. The fields derived from
 * the model (vertices, nodes, model-crc) may be left out; when present they
 * must agree with it. Returns a new scene, or NULL with *error set to a
 * sentence for the user naming the field that is wrong (free with g_free).
 * (skip) */
WF_GST_API WfScene *wf_gst_caps_parse (const GstCaps *caps,
    const gchar *expected_name, gint *fps_n, gint *fps_d, gchar **error);

/* wf_gst_caps_parse with receiver limits (NULL: the format's only), checked
 * before the model is decoded: its size, vertex and face index counts
 * (wf_scene_parse_limited) and the frame rate (wf_limits_check_rate).
 * *status (may be NULL) gets WF_ERR_LIMIT for caps beyond a limit (a
 * refusal, not a broken stream), another negative code otherwise.
 * (skip) */
WF_GST_API WfScene *wf_gst_caps_parse_limited (const GstCaps *caps,
    const gchar *expected_name, const WfLimits *limits, gint *fps_n,
    gint *fps_d, gint *status, gchar **error);

/* Names of the profile and range-mode enums as used in caps ("unknown" for
 * a value that has none), and back (FALSE for a name that is none). Both
 * come from the tables the GEnum types below are registered from: a name
 * is the nick of its value. */
WF_GST_API const gchar *wf_gst_profile_name (WfProfile profile);
WF_GST_API gboolean wf_gst_profile_from_name (const gchar *name,
    WfProfile *profile);
WF_GST_API const gchar *wf_gst_range_name (WfRangeMode range);
WF_GST_API gboolean wf_gst_range_from_name (const gchar *name,
    WfRangeMode *range);

/* GEnum types of the shared enums, for element properties. The range mode
 * type has the values an element can offer (not WF_RANGE_SEQUENCE). */
#define WF_GST_TYPE_PROFILE (wf_gst_profile_get_type ())
WF_GST_API GType wf_gst_profile_get_type (void);
#define WF_GST_TYPE_RANGE_MODE (wf_gst_range_mode_get_type ())
WF_GST_API GType wf_gst_range_mode_get_type (void);
#define WF_GST_TYPE_CONCEALMENT (wf_gst_concealment_get_type ())
WF_GST_API GType wf_gst_concealment_get_type (void);
#define WF_GST_TYPE_PATTERN (wf_gst_pattern_get_type ())
WF_GST_API GType wf_gst_pattern_get_type (void);

G_END_DECLS

#endif
