/* Frame file patterns ("frames/%04d.obj"): parsing, formatting and the
 * range of numbers present on disk; used by the animation reader
 * (pointcache.c) and the OBJ sequence writer (sequence.c). */
#include "meshio_private.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *unescape_percent(const char *s, size_t n)
{
  char *o = malloc(n + 1);
  if (!o)
    return NULL;
  size_t j = 0;
  for (size_t i = 0; i < n; i++) {
    o[j++] = s[i];
    if (s[i] == '%')
      i++; /* "%%" validated by the caller */
  }
  o[j] = '\0';
  return o;
}

int wfio_pattern_parse(const char *pattern, WfioPattern *out)
{
  memset(out, 0, sizeof(*out));
  const char *conv = NULL, *conv_end = NULL;
  for (const char *s = pattern; *s; s++) {
    if (*s != '%')
      continue;
    if (s[1] == '%') {
      s++;
      continue;
    }
    if (conv)
      return wfio_fail(WF_ERR_BAD_ARG, "%s: a frame pattern takes exactly one %%d", pattern);
    conv = s;
    const char *t = s + 1;
    if (*t == '0') {
      out->zero = 1;
      t++;
    }
    int width = 0;
    while (isdigit((unsigned char)*t) && width < 100)
      width = width * 10 + (*t++ - '0');
    if (width > 32 || (*t != 'd' && *t != 'u' && *t != 'i'))
      return wfio_fail(WF_ERR_BAD_ARG,
                       "%s: unsupported conversion in frame pattern (use %%d, %%04d, ...)",
                       pattern);
    out->width = width;
    conv_end = t + 1;
    s = t;
  }
  if (!conv)
    return wfio_fail(WF_ERR_BAD_ARG, "%s: a frame pattern needs one %%d conversion", pattern);
  out->prefix = unescape_percent(pattern, (size_t)(conv - pattern));
  out->suffix = unescape_percent(conv_end, strlen(conv_end));
  if (!out->prefix || !out->suffix) {
    wfio_pattern_clear(out);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  out->path_cap = strlen(out->prefix) + strlen(out->suffix) + (size_t)out->width + 16u;
  return WF_OK;
}

void wfio_pattern_format(const WfioPattern *p, uint32_t index, char *buf)
{
  if (p->zero)
    snprintf(buf, p->path_cap, "%s%0*u%s", p->prefix, p->width, (unsigned)index, p->suffix);
  else
    snprintf(buf, p->path_cap, "%s%*u%s", p->prefix, p->width, (unsigned)index, p->suffix);
}

void wfio_pattern_clear(WfioPattern *p)
{
  free(p->prefix);
  free(p->suffix);
  memset(p, 0, sizeof(*p));
}

static int regular_file(const char *path)
{
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* Parses the digits of a frame number (after the padding spaces of a width
 * without the 0 flag); UINT64_MAX when it is not one. */
static uint64_t frame_number(const char *s, size_t n)
{
  size_t i = 0;
  while (i < n && s[i] == ' ')
    i++;
  if (i == n || n - i > 10)
    return UINT64_MAX;
  uint64_t v = 0;
  for (; i < n; i++) {
    if (!isdigit((unsigned char)s[i]))
      return UINT64_MAX;
    v = v * 10u + (uint64_t)(s[i] - '0');
  }
  return v;
}

int wfio_pattern_range(const WfioPattern *p, const char *pattern, uint32_t *first,
                       uint32_t *count)
{
  char *path = malloc(p->path_cap);
  if (!path)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  int rc = WF_OK;
  const char *slash = strrchr(p->prefix, '/');
  size_t dir_len = slash ? (size_t)(slash - p->prefix) + 1u : 0u;
  const char *base = p->prefix + dir_len;
  size_t base_len = strlen(base), suf_len = strlen(p->suffix);
  uint64_t lo = UINT64_MAX, hi = 0, found = 0;
  if (strchr(p->suffix, '/')) {
    /* the number names a directory: probe from 0, then 1 */
    for (uint32_t i = 0; i < 2 && !found; i++) {
      wfio_pattern_format(p, i, path);
      if (regular_file(path))
        lo = hi = i, found = 1;
    }
    for (; found && hi + 1 < UINT32_MAX; hi++, found++) {
      wfio_pattern_format(p, (uint32_t)hi + 1, path);
      if (!regular_file(path))
        break;
    }
  } else {
    char *dir = malloc(dir_len + 2);
    if (!dir) {
      free(path);
      return wfio_fail(WF_ERR_NOMEM, "out of memory");
    }
    if (dir_len)
      memcpy(dir, p->prefix, dir_len), dir[dir_len] = '\0';
    else
      strcpy(dir, ".");
    DIR *d = opendir(dir);
    if (!d) {
      rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot list the folder %s: %s", pattern, dir,
                     strerror(errno));
      free(dir);
      free(path);
      return rc;
    }
    const struct dirent *e;
    while ((e = readdir(d))) {
      size_t n = strlen(e->d_name);
      if (n <= base_len + suf_len || strncmp(e->d_name, base, base_len) ||
          strcmp(e->d_name + n - suf_len, p->suffix))
        continue;
      uint64_t k = frame_number(e->d_name + base_len, n - base_len - suf_len);
      if (k >= UINT32_MAX)
        continue;
      /* only the pattern's own spelling of k (width, padding) */
      wfio_pattern_format(p, (uint32_t)k, path);
      if (strcmp(path + dir_len, e->d_name) || !regular_file(path))
        continue;
      lo = k < lo ? k : lo;
      hi = k > hi ? k : hi;
      found++;
    }
    closedir(d);
    free(dir);
  }
  if (!found) {
    rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: no frame file matches the pattern", pattern);
  } else if (hi - lo + 1u != found) {
    uint64_t k = lo;
    for (; k <= hi; k++) {
      wfio_pattern_format(p, (uint32_t)k, path);
      if (!regular_file(path))
        break;
    }
    char *a = malloc(p->path_cap), *b = malloc(p->path_cap);
    if (a && b) {
      wfio_pattern_format(p, (uint32_t)lo, a);
      wfio_pattern_format(p, (uint32_t)hi, b);
      rc = wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: frame file %s is missing (the sequence runs from %s "
                     "to %s)",
                     pattern, path, a, b);
    } else {
      rc = wfio_fail(WF_ERR_NOMEM, "out of memory");
    }
    free(a);
    free(b);
  } else {
    *first = (uint32_t)lo;
    *count = (uint32_t)found;
  }
  free(path);
  return rc;
}
