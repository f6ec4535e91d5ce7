/*
 * gst-wireframe codec core, part of <wireframe.h>: simulation, the
 * synthetic sources and the Gilbert packet-loss model. Include <wireframe.h>.
 */
#ifndef WF_SIM_H
#define WF_SIM_H

#include "wf_codec.h"

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility push(default)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------ synthetic sources */

typedef enum WfPattern {
  WF_PATTERN_TALKING_HEAD = 0, /* the paper's "Telly"-like head, 8 nodes */
  WF_PATTERN_CLOTH = 1,        /* a waving cloth grid */
  WF_PATTERN_SPHERE = 2        /* a pulsing sphere */
} WfPattern;

typedef struct WfSynth WfSynth;

/* The talking head's length: 190 frames at 30 Hz, and 764 when extended by
 * its mirror image as the paper did (190 forward, then backward, ...).
 * Frame k at 30 Hz shows frame j of the 190, j = k mod 378 folded as
 * j > 189 ? 378 - j : j (back and forth sharing the end frames; the first
 * 764 frames are the "extended" sequence, docs/talking-head.md). */
#define WF_TALKING_HEAD_FRAMES 190u
#define WF_TALKING_HEAD_EXTENDED 764u
/* The mouth starts to open only at multiples of this interval (seconds from
 * frame 0), forward, backward and in every loop, so that the openings line
 * up with an audio click track of the same period (one click every 0.3 s
 * from time 0). Not every multiple is an onset (silence at the ends, syllables of two slots); the
 * seed varies amplitude, shape and length, never the grid. */
#define WF_SYNTH_SYLLABLE_INTERVAL 0.3

/* Creates a pattern. size is the approximate vertex count for cloth and
 * sphere (0 = a default of a few thousand; up to WF_MAX_VERTICES) and is
 * ignored by the talking head (~800 vertices). seed makes the motion
 * deterministic. fps is the frame rate the motion is sampled at. */
WfSynth *wf_synth_new(WfPattern pattern, uint32_t size, uint32_t seed, double fps,
                      int *status);
void wf_synth_free(WfSynth *s);
/* The scene (reference model); owned by the synth. */
const WfScene *wf_synth_scene(const WfSynth *s);
/* Writes frame k (3*num_vertices floats). Frames are a pure function of
 * (pattern, size, seed, fps, k); the talking head repeats its mirrored
 * extension with period 2*190-2 frames beyond 764. */
void wf_synth_frame(const WfSynth *s, uint64_t k, float *frame);
/* Talking head only: the instants (seconds from frame 0) at which the mouth
 * starts to open, for lip-sync checks against audio ticks. Writes at most
 * max entries (ascending, each a multiple of WF_SYNTH_SYLLABLE_INTERVAL up
 * to rounding) and returns how many lie in [0, duration). 0 for the other
 * patterns. */
uint32_t wf_synth_mouth_openings(const WfSynth *s, double duration, double *times,
                                 uint32_t max);

/* ------------------------------------------------------ packet-loss model */

/* The 2-state Gilbert(-Elliott) model with Linux netem "loss gemodel p r 1-h
 * 1-k" semantics: transition first, then loss with the probability of the
 * state before the transition. Deterministic from its seed. */
typedef struct WfGilbert {
  double p;         /* good -> bad */
  double r;         /* bad -> good */
  double loss_bad;  /* 1-h */
  double loss_good; /* 1-k */
  uint64_t rng[4];  /* xoshiro256** state */
  int bad;          /* current state */
} WfGilbert;

void wf_gilbert_init(WfGilbert *g, double p, double r, double loss_bad, double loss_good,
                     uint64_t seed);
/* p and r from a loss rate L in [0,1) and mean burst length b >= 1, with
 * 1-h = 1 and 1-k = 0: r = 1/b, p = L r / (1 - L). */
int wf_gilbert_from_rate(double loss_rate, double burst_length, double *p, double *r);
/* 1 when the next packet is lost. Draws two uniforms per call whatever the
 * state. With the same seed, r and loss probabilities, the losses for a
 * larger p include those for a smaller p whenever p + r <= 1. */
int wf_gilbert_next(WfGilbert *g);

/* The paper's "cumulative" loss patterns (its footnote 1): adds losses to
 * pattern (n entries, 0 = kept, 1 = lost) until exactly round(target_rate*n)
 * are lost, keeping every loss already there. The new losses come in bursts
 * of mean burst_length (>= 1) from a Gilbert chain seeded with seed. *lost
 * (may be NULL) gets the final count. WF_ERR_BAD_ARG on entries other than
 * 0/1, a rate outside [0,1] or one below the pattern's own. */
int wf_gilbert_cumulative(uint8_t *pattern, size_t n, double target_rate, double burst_length,
                          uint64_t seed, size_t *lost);

#ifdef __cplusplus
}
#endif

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC visibility pop
#endif

#endif /* WF_SIM_H */
