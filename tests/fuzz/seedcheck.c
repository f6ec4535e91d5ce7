/* Checks that the unmutated frame-sequence seeds of the fuzz corpus still
 * decode against the fuzz scene: when the model format or the frame header
 * changes, stale seeds would only exercise the first rejection. Regenerate
 * them with fuzz_gen_corpus. Arguments: the seed files. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_scene.h"
#include "wireframe.h"

static uint8_t data[1 << 16];

int main(int argc, char **argv)
{
  WfScene *scene = fuzz_scene_new();
  if (!scene)
    return 1;
  float *out = malloc(3 * sizeof(float) * scene->num_vertices);
  int failures = 0;
  for (int a = 1; a < argc; a++) {
    FILE *f = fopen(argv[a], "rb");
    if (!f) {
      fprintf(stderr, "%s: cannot open\n", argv[a]);
      failures++;
      continue;
    }
    size_t n = fread(data, 1, sizeof data, f);
    fclose(f);
    /* selector byte 1 (coded frames) or 4 (segment-mode access units), then
     * [u16 length][unit] records (tests/fuzz/gen_corpus.c) */
    const int segment = n > 0 && data[0] == 4;
    WfAccessDecoder *dec =
        wf_access_decoder_new(scene, segment ? WF_PROFILE_SEGMENT : WF_PROFILE_PAPER, NULL);
    unsigned decoded = 0, failed = 0, waiting = 0;
    for (size_t pos = 1; pos + 2 <= n;) {
      size_t len = data[pos] | (size_t)data[pos + 1] << 8;
      pos += 2;
      if (pos + len > n)
        break;
      if (!len) {
        waiting = segment; /* a lost basis: no reference until a key unit */
      } else {
        int st = wf_access_decoder_decode(dec, data + pos, len, out, NULL);
        WfAccessInfo ai;
        if (waiting && st == WF_ERR_NO_REFERENCE) {
          wf_access_decoder_lost(dec, WF_CONCEAL_REPEAT, out);
        } else if (st) {
          fprintf(stderr, "%s: frame at byte %zu: %s\n", argv[a], pos, wf_strerror(st));
          failed++;
        } else {
          decoded++;
          if (waiting && wf_access_peek(data + pos, len, &ai) == WF_OK &&
              ai.type == WF_FRAME_I)
            waiting = 0;
        }
      }
      pos += len;
    }
    wf_access_decoder_free(dec);
    printf("%s: %u frames decoded, %u failed\n", argv[a], decoded, failed);
    if ((data[0] != 1 && data[0] != 4) || !decoded || failed)
      failures++;
  }
  free(out);
  wf_scene_free(scene);
  return failures ? 1 : 0;
}
