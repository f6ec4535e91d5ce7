/* WfGstInfo: what caps of a wireframe stream say, as GstVideoInfo is for
 * video; WfGstFrame: a raw frame buffer mapped to per-node float views, as
 * GstVideoFrame. */
#ifndef WF_GST_INFO_H
#define WF_GST_INFO_H

#include <gst/gst.h>
#include <gst/wireframe/wfgstapi.h>
#include <gst/wireframe/wfmodel.h>

G_BEGIN_DECLS

/**
 * WfGstInfo:
 * @model: the reference mesh (node names, offsets, vertex counts, faces)
 * @fps_n: frame rate numerator (> 0)
 * @fps_d: frame rate denominator (> 0)
 * @coded: %TRUE for application/x-wireframe-coded caps, %FALSE for raw
 * @n_nodes: nodes of the model
 * @n_vertices: vertices summed over the nodes
 * @checksum: CRC-32 of the serialised model (caps field model-crc)
 * @size: bytes of one raw frame: 3 floats (host order) per vertex
 * @profile: coded only: the coding profile (a WfProfile value of the core,
 *   0 = paper, 1 = predictive, 2 = lowdelay; caps field profile); 0 for raw
 *
 * Read-only fields; make one with wf_gst_info_new(),
 * wf_gst_info_new_coded() or wf_gst_info_new_from_caps().
 */
typedef struct
{
  WfGstModel *model;
  gint fps_n, fps_d;
  gboolean coded;
  guint n_nodes;
  guint n_vertices;
  guint32 checksum;
  gsize size;
  gint profile;
  /*< private > */
  gpointer _wf_reserved[3];
} WfGstInfo;

#define WF_GST_TYPE_INFO (wf_gst_info_get_type ())
WF_GST_API GType wf_gst_info_get_type (void);

WF_GST_API WfGstInfo *wf_gst_info_new (WfGstModel *model, gint fps_n,
    gint fps_d);
WF_GST_API WfGstInfo *wf_gst_info_new_coded (WfGstModel *model, gint fps_n,
    gint fps_d, gint profile);
WF_GST_API WfGstInfo *wf_gst_info_new_from_caps (const GstCaps *caps,
    GError **error);
WF_GST_API WfGstInfo *wf_gst_info_copy (const WfGstInfo *info);
WF_GST_API void wf_gst_info_free (WfGstInfo *info);
WF_GST_API GstCaps *wf_gst_info_to_caps (const WfGstInfo *info);

WF_GST_API GstBuffer *wf_gst_info_new_buffer (const WfGstInfo *info,
    const gfloat *positions, guint n_positions);
WF_GST_API gfloat *wf_gst_info_read_positions (const WfGstInfo *info,
    GstBuffer *buffer, gint node, guint *n_positions);

/**
 * WF_GST_ALL_NODES:
 *
 * Node argument of wf_gst_info_read_positions() meaning every node.
 */
#define WF_GST_ALL_NODES (-1)

/**
 * WfGstFrame:
 * @info: the info the buffer was mapped with
 * @buffer: the mapped buffer
 * @positions: x y z of every vertex of every node, node after node
 * @number: the buffer's OFFSET (wfdec: the frame number), or
 *   GST_BUFFER_OFFSET_NONE
 * @concealed: %TRUE when a #WfGstFrameMeta says the frame was concealed
 * @vertices_concealed: from the #WfGstFrameMeta, else 0
 *
 * A raw frame mapped with wf_gst_frame_map(); wf_gst_frame_node() gives one
 * node's vertices.
 */
typedef struct
{
  const WfGstInfo *info;
  GstBuffer *buffer;
  gfloat *positions;
  guint64 number;
  gboolean concealed;
  guint vertices_concealed;
  /*< private > */
  GstMapInfo map;
  gpointer _wf_reserved[4];
} WfGstFrame;

WF_GST_API gboolean wf_gst_frame_map (WfGstFrame *frame, const WfGstInfo *info,
    GstBuffer *buffer, GstMapFlags flags);
WF_GST_API gfloat *wf_gst_frame_node (WfGstFrame *frame, guint node,
    guint *n_vertices);
WF_GST_API void wf_gst_frame_unmap (WfGstFrame *frame);

G_DEFINE_AUTOPTR_CLEANUP_FUNC (WfGstInfo, wf_gst_info_free)

G_END_DECLS

#endif
