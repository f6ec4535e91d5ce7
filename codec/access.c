/*
 * Access units (wf_codec.h "access units"): one peek for a coded frame or a
 * segment-mode access unit, and one decoder handle that owns the decoder of
 * the stream's kind. The only place that decides by the profile which
 * decoder a unit goes to.
 */
#include "wireframe.h"
#include "bytes.h"

#include <stdlib.h>
#include <string.h>

struct WfAccessDecoder {
  const WfScene *scene;
  WfDecoder *frames;         /* coded frames, or NULL */
  WfSegmentDecoder *segment; /* segment-mode access units, or NULL */
  WfConcealment conceal;
};

static int is_segment_unit(const uint8_t *data, size_t size)
{
  return size > 0 && ((data[0] >> 2) & 3u) == (unsigned)WF_PROFILE_SEGMENT;
}

/* Each kind's own peek: what its decoder checks first. */
static int peek_segment(const uint8_t *data, size_t size, WfAccessInfo *ai)
{
  WfSegmentAccess au;
  int st = wf_segment_access_peek(data, size, &au);
  if (st)
    return st;
  ai->profile = WF_PROFILE_SEGMENT;
  ai->type = au.key ? WF_FRAME_I : WF_FRAME_P;
  ai->number = au.number;
  ai->tag = au.tag;
  return WF_OK;
}

static int peek_frame(const uint8_t *data, size_t size, WfAccessInfo *ai)
{
  int st = wf_frame_peek(data, size, &ai->type, &ai->number);
  if (st)
    return st;
  ai->profile = (WfProfile)((data[0] >> 2) & 3u);
  ai->tag = wf_get_le16(data + 3);
  return WF_OK;
}

int wf_access_peek(const uint8_t *data, size_t size, WfAccessInfo *info)
{
  if (!data)
    return WF_ERR_BAD_ARG;
  WfAccessInfo ai;
  memset(&ai, 0, sizeof(ai));
  int st = is_segment_unit(data, size) ? peek_segment(data, size, &ai)
                                       : peek_frame(data, size, &ai);
  if (!st && info)
    *info = ai;
  return st;
}

void wf_access_decoder_free(WfAccessDecoder *dec)
{
  if (!dec)
    return;
  wf_decoder_free(dec->frames);
  wf_segment_decoder_free(dec->segment);
  free(dec);
}

WfAccessDecoder *wf_access_decoder_new(const WfScene *scene, WfProfile profile, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfAccessDecoder *dec = NULL;
  if (!scene || (unsigned)profile > (unsigned)WF_PROFILE_SEGMENT)
    goto fail;
  st = WF_ERR_NOMEM;
  if (!(dec = calloc(1, sizeof(*dec))))
    goto fail;
  dec->scene = scene;
  dec->conceal = WF_CONCEAL_REPEAT;
  if (profile == WF_PROFILE_SEGMENT)
    dec->segment = wf_segment_decoder_new(scene, &st);
  else
    dec->frames = wf_decoder_new(scene, &st);
  if (!dec->segment && !dec->frames)
    goto fail;
  if (status)
    *status = WF_OK;
  return dec;
fail:
  wf_access_decoder_free(dec);
  if (status)
    *status = st;
  return NULL;
}

int wf_access_decoder_is_segment(const WfAccessDecoder *dec)
{
  return dec && dec->segment;
}

int wf_access_decoder_peek(const WfAccessDecoder *dec, const uint8_t *data, size_t size,
                           WfAccessInfo *info)
{
  if (!dec || !data)
    return WF_ERR_BAD_ARG;
  /* the peek of the decoder's kind, so that it refuses what the decoder
   * refuses, with the same status (a malformed unit of the other kind is
   * WF_ERR_VERSION, as the decoder says) */
  WfAccessInfo ai;
  memset(&ai, 0, sizeof(ai));
  int st = dec->segment ? peek_segment(data, size, &ai) : peek_frame(data, size, &ai);
  if (!st && info)
    *info = ai;
  return st;
}

int wf_access_decoder_check(WfAccessDecoder *dec, const uint8_t *data, size_t size)
{
  if (!dec)
    return WF_ERR_BAD_ARG;
  if (dec->segment)
    return wf_segment_decoder_check(dec->segment, data, size);
  return wf_decoder_check(dec->frames, data, size);
}

int wf_access_decoder_decode(WfAccessDecoder *dec, const uint8_t *data, size_t size,
                             float *out, WfFrameInfo *info)
{
  if (!dec || !out || (!data && size))
    return WF_ERR_BAD_ARG;
  if (dec->frames)
    return wf_decoder_decode(dec->frames, data, size, out, info);
  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  if (!data) {
    /* as the frame decoder takes a frame whose slices were all lost */
    int st = wf_segment_decoder_conceal(dec->segment, dec->conceal, out);
    fi.type = WF_FRAME_EMPTY;
    fi.vertices_concealed = dec->scene->num_vertices;
    if (!st && info)
      *info = fi;
    return st;
  }
  WfSegmentAccess au;
  WfSegmentUnit unit;
  int st = wf_segment_decoder_decode_access(dec->segment, data, size, out, &au, &unit);
  if (st)
    return st;
  fi.type = au.key ? WF_FRAME_I : WF_FRAME_P;
  fi.frame_number = au.number;
  fi.bytes = size;
  fi.slices = fi.slices_received = 1;
  /* without its residual's I-frame (the segment's first frame lost) the
   * frame is the basis prediction alone: no error bound, like a frame
   * decoded on a concealed state */
  if (unit.residual_missing)
    fi.vertices_concealed = dec->scene->num_vertices;
  if (info)
    *info = fi;
  return WF_OK;
}

int wf_access_decoder_set_concealment(WfAccessDecoder *dec, WfConcealment mode)
{
  if (!dec || (mode != WF_CONCEAL_REPEAT && mode != WF_CONCEAL_EXTRAPOLATE))
    return WF_ERR_BAD_ARG;
  dec->conceal = mode;
  return dec->frames ? wf_decoder_set_concealment(dec->frames, mode) : WF_OK;
}

int wf_access_decoder_lost(WfAccessDecoder *dec, WfConcealment mode, float *out)
{
  if (!dec)
    return WF_ERR_BAD_ARG;
  if (dec->segment)
    return wf_segment_decoder_conceal(dec->segment, mode, out);
  return wf_decoder_lost(dec->frames, mode, out);
}

void wf_access_decoder_reset(WfAccessDecoder *dec)
{
  if (!dec)
    return;
  wf_decoder_reset(dec->frames);
  wf_segment_decoder_reset(dec->segment);
}
