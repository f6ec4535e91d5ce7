/*
 * gst-wireframe codec core: DPCM coding of animated wireframe meshes.
 *
 * One include for users, C11, no dependency beyond libc and libm. Every symbol is
 * prefixed wf_ / Wf / WF_. Functions that can fail return a WfStatus (0 on
 * success, a negative WF_ERR_* code otherwise); wf_strerror() names it. The
 * core never prints and never aborts on bad input: every byte handed to a
 * parser or decoder is treated as untrusted.
 *
 * A frame of an animation is an array of 3 * scene->num_vertices floats: the
 * xyz of every vertex of every node, in node-table order.
 */
#ifndef WIREFRAME_H
#define WIREFRAME_H

/* The one include for users. The declarations live in one header per
 * domain, as opus and zstd do: wf_codec.h (status, scene, frame coding,
 * metrics, container), wf_rtp.h (RTP payload format and receiver) and
 * wf_sim.h (synthetic sources, Gilbert model). */
#include "wf_codec.h"
#include "wf_rtp.h"
#include "wf_sim.h"

#endif /* WIREFRAME_H */
