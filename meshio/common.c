/* What every meshio source shares: the per-thread error message, path
 * helpers and the whole-file reader. It calls no other meshio source, so
 * the readers (sequence.c, openmesh_io.cpp, assimp_io.cpp, pointcache.c,
 * gltf_writer.c) all depend on it and never on each other through it. */
#include "meshio_private.h"

#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------- errors */

static _Thread_local char last_error[512];

const char *wf_meshio_last_error(void)
{
  return last_error;
}

const char *wf_meshio_strerror(int status)
{
  switch (status) {
  case WF_MESHIO_ERR_IO:
    return "a file could not be opened, read or written";
  case WF_MESHIO_ERR_FORMAT:
    return "a file is not in the format it claims to be";
  default:
    return wf_strerror(status);
  }
}

void wfio_clear_error(void)
{
  last_error[0] = '\0';
}

int wfio_fail(int status, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(last_error, sizeof(last_error), fmt, ap);
  va_end(ap);
  return status;
}

/* ------------------------------------------------------------ helpers */

int wfio_has_ext(const char *path, const char *ext)
{
  size_t n = strlen(path), e = strlen(ext);
  if (n < e)
    return 0;
  for (size_t i = 0; i < e; i++)
    if (tolower((unsigned char)path[n - e + i]) != tolower((unsigned char)ext[i]))
      return 0;
  return 1;
}

void wfio_base_name(const char *path, char *out, size_t cap)
{
  const char *b = strrchr(path, '/');
  b = b ? b + 1 : path;
  const char *dot = strrchr(b, '.');
  size_t len = dot && dot != b ? (size_t)(dot - b) : strlen(b);
  if (len >= cap)
    len = cap - 1;
  memcpy(out, b, len);
  out[len] = '\0';
}

void wfio_mesh_clear(WfioMesh *m)
{
  free(m->positions);
  free(m->face_start);
  free(m->face_index);
  memset(m, 0, sizeof(*m));
}


/* ------------------------------------------------------ whole files */

int wfio_read_file(const char *path, char **out, size_t *size)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  char *buf = NULL;
  size_t len = 0, cap = 0;
  for (;;) {
    if (cap - len < 65536u) {
      size_t ncap = cap ? cap * 2u : 65536u;
      char *nb = realloc(buf, ncap + 1u);
      if (!nb) {
        free(buf);
        fclose(f);
        return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
      }
      buf = nb;
      cap = ncap;
    }
    size_t got = fread(buf + len, 1, cap - len, f);
    len += got;
    if (got == 0)
      break;
  }
  int err = ferror(f);
  fclose(f);
  if (err) {
    free(buf);
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: read error", path);
  }
  buf[len] = '\0';
  *out = buf;
  *size = len;
  return WF_OK;
}

int wf_meshio_read_file(const char *path, uint8_t **data, size_t *size)
{
  if (!path || !data || !size)
    return wfio_fail(WF_ERR_BAD_ARG, "no path given");
  *data = NULL;
  *size = 0;
  wfio_clear_error();
  char *buf = NULL;
  int st = wfio_read_file(path, &buf, size);
  if (!st)
    *data = (uint8_t *)buf;
  return st;
}
