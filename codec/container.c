/* The WFC file of wfcodec: FORMAT.md "Container". */
#include "wireframe.h"
#include "frame_internal.h"
#include "bytes.h"

#include <math.h>
#include <string.h>

#define CONTAINER_VERSION 1u
/* magic(4) version(1) fps(8) model length(4) */
#define CONTAINER_FIXED WF_CONTAINER_FIXED_HEADER

size_t wf_container_header_size(const WfScene *scene)
{
  if (!scene)
    return 0;
  return CONTAINER_FIXED + wf_scene_serialized_size(scene);
}

int wf_container_write_header(const WfScene *scene, double fps, uint8_t *out, size_t capacity,
                              size_t *written)
{
  if (written)
    *written = 0;
  if (!scene || (!out && capacity) || !isfinite(fps) || fps < 0.0)
    return WF_ERR_BAD_ARG;
  size_t model = wf_scene_serialized_size(scene);
  if (model > 0xFFFFFFFFu)
    return WF_ERR_BAD_ARG;
  if (capacity < CONTAINER_FIXED + model)
    return WF_ERR_BUFFER_TOO_SMALL;
  memcpy(out, WF_CONTAINER_MAGIC, 4);
  out[4] = CONTAINER_VERSION;
  uint64_t bits;
  memcpy(&bits, &fps, 8);
  wf_put_le32(out + 5, (uint32_t)bits);
  wf_put_le32(out + 9, (uint32_t)(bits >> 32));
  wf_put_le32(out + 13, (uint32_t)model);
  size_t n = 0;
  int rc = wf_scene_serialize(scene, out + CONTAINER_FIXED, capacity - CONTAINER_FIXED, &n);
  if (rc)
    return rc;
  if (written)
    *written = CONTAINER_FIXED + n;
  return WF_OK;
}

int wf_container_peek_header(const uint8_t *data, size_t size, uint64_t *header_size)
{
  if (!data || !header_size)
    return WF_ERR_BAD_ARG;
  if (size < 4)
    return WF_ERR_CORRUPT;
  if (memcmp(data, WF_CONTAINER_MAGIC, 4) != 0)
    return WF_ERR_FORMAT;
  if (size < 5)
    return WF_ERR_CORRUPT;
  if (data[4] != CONTAINER_VERSION)
    return WF_ERR_VERSION;
  if (size < CONTAINER_FIXED)
    return WF_ERR_CORRUPT;
  *header_size = CONTAINER_FIXED + (uint64_t)wf_get_le32(data + 13);
  return WF_OK;
}

int wf_container_read_header(const uint8_t *data, size_t size, WfScene **scene, double *fps,
                             size_t *header_size)
{
  if (!scene)
    return WF_ERR_BAD_ARG;
  *scene = NULL;
  if (!data && size)
    return WF_ERR_BAD_ARG;
  if (size < 4)
    return WF_ERR_CORRUPT; /* empty input included */
  uint64_t total;
  int rc = wf_container_peek_header(data, size, &total);
  if (rc)
    return rc;
  uint64_t bits = (uint64_t)wf_get_le32(data + 5) | (uint64_t)wf_get_le32(data + 9) << 32;
  double rate;
  memcpy(&rate, &bits, 8);
  if (!isfinite(rate) || rate < 0.0)
    return WF_ERR_CORRUPT;
  if (total > size)
    return WF_ERR_CORRUPT;
  rc = wf_scene_parse(data + CONTAINER_FIXED, (size_t)(total - CONTAINER_FIXED), scene);
  if (rc)
    return rc;
  if (fps)
    *fps = rate;
  if (header_size)
    *header_size = (size_t)total;
  return WF_OK;
}

int wf_container_next_frame(const uint8_t *data, size_t size, const uint8_t **frame,
                            size_t *frame_size, size_t *record_size)
{
  if (!data && size)
    return WF_ERR_BAD_ARG;
  if (size < 4)
    return WF_ERR_CORRUPT;
  uint32_t len = wf_get_le32(data);
  /* A coded frame always has a header: an empty record is damage. */
  if (len == 0 || len > size - 4)
    return WF_ERR_CORRUPT;
  if (frame)
    *frame = data + 4;
  if (frame_size)
    *frame_size = len;
  if (record_size)
    *record_size = (size_t)len + 4u;
  return WF_OK;
}

int wf_container_record_info(const uint8_t *data, size_t size, uint64_t left,
                             WfContainerRecord *rec)
{
  if (!rec || (!data && size) || size > left)
    return WF_ERR_BAD_ARG;
  if (left < 4)
    return WF_ERR_CORRUPT;
  if (size < 4)
    return WF_ERR_BUFFER_TOO_SMALL;
  uint32_t len = wf_get_le32(data);
  if (len == 0 || len > left - 4)
    return WF_ERR_CORRUPT;
  /* The frame header (FORMAT.md "Layout" and "Slices"): 6 bytes, 19 for a
   * slice, whose byte 6 is the frame's type. */
  size_t need = 4u + (len < WF_SLICE_HEADER_SIZE ? len : WF_SLICE_HEADER_SIZE);
  if (size < need)
    return WF_ERR_BUFFER_TOO_SMALL;
  if (len < 6)
    return WF_ERR_CORRUPT;
  const uint8_t *f = data + 4;
  unsigned profile = (f[0] >> 2) & 3u;
  if (!wf_frame_version_ok(f[0]))
    return WF_ERR_VERSION;
  unsigned type = f[0] & 3u;
  if (type == 3u) {
    if (len < WF_SLICE_HEADER_SIZE || f[6] > (uint8_t)WF_FRAME_P)
      return WF_ERR_CORRUPT;
    type = f[6];
  }
  if ((f[0] >> 4) == WF_FRAME_VERSION_STEP && type != WF_FRAME_P)
    return WF_ERR_CORRUPT; /* a step change rides on P-frames only */
  rec->frame_size = len;
  rec->type = (WfFrameType)type;
  rec->profile = (WfProfile)profile;
  return WF_OK;
}

size_t wf_container_seek_record(const uint8_t *is_key, size_t count, size_t target)
{
  if (!is_key || count == 0)
    return count;
  if (target >= count)
    target = count - 1;
  for (size_t i = target + 1; i-- > 0;)
    if (is_key[i])
      return i;
  return count;
}
