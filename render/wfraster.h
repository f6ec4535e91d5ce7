/*
 * gst-wireframe renderer: a software rasteriser that draws the edges of a
 * WfScene as anti-aliased, depth-cued lines into a caller-owned RGBA or BGRx
 * image. C interface over a C++ body (GLM for the camera). Every symbol is
 * prefixed wf_raster_ / WfRaster / WF_RASTER_.
 *
 * The renderer extracts the unique edges of every face once, at creation, and
 * allocates everything it needs there (or in wf_raster_set_size): drawing a
 * frame allocates nothing. A renderer is not thread-safe; use one per thread.
 */
#ifndef WFRASTER_H
#define WFRASTER_H

#include <stddef.h>
#include <stdint.h>

#include "wireframe.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct WfRaster WfRaster;

typedef enum WfRasterFormat {
  WF_RASTER_RGBA = 0, /* bytes R, G, B, A */
  WF_RASTER_BGRX = 1  /* bytes B, G, R, then 0xff */
} WfRasterFormat;

/* Limits on the image size accepted by wf_raster_new / wf_raster_set_size. */
#define WF_RASTER_MAX_SIZE 16384

/* Camera defaults: the model seen from the front (+z towards the viewer, +y
 * up), at the distance where its bounding sphere just fills the view. */
#define WF_RASTER_DEFAULT_AZIMUTH 0.0
#define WF_RASTER_DEFAULT_ELEVATION 0.0
#define WF_RASTER_DEFAULT_DISTANCE 1.0
#define WF_RASTER_DEFAULT_FOV 40.0
#define WF_RASTER_DEFAULT_DEPTH_CUE 0.75

/* Creates a renderer for a scene of width x height pixels (1 ..
 * WF_RASTER_MAX_SIZE each). The scene is read only here: its edges and the
 * bounding box of its reference positions are copied, so the scene need not
 * outlive the renderer, but frames handed to wf_raster_draw must have its
 * 3 * num_vertices floats. Lines default to opaque white on opaque black.
 * Returns NULL and sets *status (if non-NULL) to WF_ERR_BAD_ARG (NULL scene,
 * bad size, a face index out of range) or WF_ERR_NOMEM. */
WfRaster *wf_raster_new(const WfScene *scene, int width, int height, int *status);
/* NULL is a no-op. */
void wf_raster_free(WfRaster *r);

/* Changes the image size (reallocates; not for every frame). On failure the
 * renderer keeps its previous size. WF_ERR_BAD_ARG or WF_ERR_NOMEM. */
int wf_raster_set_size(WfRaster *r, int width, int height);

/* The camera orbits the centre of the fitted bounding box. azimuth (degrees,
 * any finite value) turns it around the +y axis, positive to the right of the
 * viewer; elevation (degrees, -89.9 .. 89.9) raises it; distance is a multiple
 * (0.01 .. 100) of the auto-fit distance, so 1 just fits the model; fov is the
 * vertical field of view (1 .. 170 degrees; the horizontal one when the image
 * is taller than wide). WF_ERR_BAD_ARG on a value out of range (the camera is
 * then unchanged). */
int wf_raster_set_camera(WfRaster *r, double azimuth, double elevation, double distance,
                         double fov);

/* Refits the camera target and auto-fit distance to the bounding box of a
 * frame (3 * num_vertices floats; NULL = the scene's reference positions,
 * which is what wf_raster_new does). Non-finite vertices are ignored.
 * WF_ERR_BAD_ARG when no vertex is finite. */
int wf_raster_fit(WfRaster *r, const float *frame);

/* Line and background colours as R, G, B, A bytes. The line alpha scales the
 * line's opacity; the background alpha goes to the alpha byte of RGBA output
 * where no line covers the pixel. */
void wf_raster_set_colors(WfRaster *r, const uint8_t line[4], const uint8_t background[4]);

/* Depth cueing strength in [0, 1]: the farthest point of the model is drawn
 * with (1 - strength) of the opacity of the nearest. WF_ERR_BAD_ARG outside. */
int wf_raster_set_depth_cue(WfRaster *r, double strength);

/* Hidden-line removal: when enabled, the faces are rasterised into a depth
 * buffer first and line pixels behind a nearer surface are not drawn (the
 * look of a solid model; costs about one filled triangle per face). Faces
 * that cross the near plane hide nothing. Off by default. */
void wf_raster_set_hidden_lines(WfRaster *r, int enable);

/* Draws one frame (3 * num_vertices floats, NULL = the reference positions)
 * into pixels, height rows of stride bytes (stride >= 4 * width). Edges
 * touching a non-finite vertex are skipped; edges are clipped against the near
 * plane and the viewport, so any camera is safe. Allocates nothing.
 * WF_ERR_BAD_ARG on a NULL image, a short stride or an unknown format. */
int wf_raster_draw(WfRaster *r, const float *frame, uint8_t *pixels, int stride,
                   WfRasterFormat format);

/* Number of unique edges drawn (an edge shared by two faces counts once). */
size_t wf_raster_num_edges(const WfRaster *r);
/* Number of edges that produced at least one pixel in the last draw. */
size_t wf_raster_drawn_edges(const WfRaster *r);

/* Projects a point with the current camera to pixel coordinates (x right,
 * y down, pixel centres at +0.5) and its view depth (distance along the view
 * direction). Returns 0, or WF_ERR_BAD_ARG when the point is behind the near
 * plane (the outputs are then untouched). Any output pointer may be NULL. */
int wf_raster_project(const WfRaster *r, const float xyz[3], float *x, float *y, float *depth);

#ifdef __cplusplus
}
#endif

#endif /* WFRASTER_H */
