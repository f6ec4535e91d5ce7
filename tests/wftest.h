/* Shared helpers of the plain-executable tests: exit 0 pass, 1 fail, 77 skip;
 * checks, the data folder, a temporary folder for written files, and the one
 * random generator (wfrng.h). */
#ifndef WFTEST_H
#define WFTEST_H

#include <stdio.h>
#include <stdlib.h>

#include "wfrng.h"

static int wftest_failures;

#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      wftest_failures++;                                                       \
    }                                                                          \
  } while (0)

#define CHECK_MSG(cond, ...)                                                   \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                            \
      fputc('\n', stderr);                                                     \
      wftest_failures++;                                                       \
    }                                                                          \
  } while (0)

#define CHECK_OK(expr)                                                                   \
  do {                                                                                   \
    int wftest_rc_ = (expr);                                                             \
    if (wftest_rc_ != 0) {                                                               \
      fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #expr, wftest_rc_); \
      wftest_failures++;                                                                 \
    }                                                                                    \
  } while (0)

/* Path of the shared data folder (WF_DATA_DIR), or NULL: tests then exit 77. */
static inline const char *wftest_data_dir(void)
{
  const char *d = getenv("WF_DATA_DIR");
  return (d && *d) ? d : NULL;
}

/* The test's temporary folder ("" until wftest_make_dir). */
static inline char *wftest_dir(void)
{
  static char dir[256];
  return dir;
}

/* Makes a fresh folder $TMPDIR/<prefix>-XXXXXX (TMPDIR unset: /tmp) for the
 * files a test writes; 0 on success, -1 (with perror) if it cannot. */
static inline int wftest_make_dir(const char *prefix)
{
  const char *t = getenv("TMPDIR");
  snprintf(wftest_dir(), 256, "%s/%s-XXXXXX", t && *t ? t : "/tmp", prefix);
  if (!mkdtemp(wftest_dir())) {
    perror("mkdtemp");
    return -1;
  }
  return 0;
}

/* <folder>/name, in one of four buffers that take turns (so up to four
 * paths can be used in one call). */
static inline const char *wftest_path(const char *name)
{
  static char buf[4][512];
  static int i;
  i = (i + 1) % 4;
  snprintf(buf[i], sizeof(buf[i]), "%s/%s", wftest_dir(), name);
  return buf[i];
}

/* Removes the folder and what is in it; 0 on success. */
static inline int wftest_remove_dir(void)
{
  char cmd[600];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", wftest_dir());
  return system(cmd) == 0 ? 0 : -1;
}

/* Writes a file (checked: a file that cannot be written fails the test). */
static inline void wftest_write_bytes(const char *path, const void *data, size_t n)
{
  FILE *f = fopen(path, "wb");
  CHECK(f != NULL);
  if (f) {
    CHECK(fwrite(data, 1, n, f) == n);
    fclose(f);
  }
}

static inline void wftest_write_text(const char *path, const char *text)
{
  FILE *f = fopen(path, "w");
  CHECK(f != NULL);
  if (f) {
    fputs(text, f);
    fclose(f);
  }
}

#define WFTEST_RESULT() \
  (wftest_failures ? (fprintf(stderr, "%d check(s) failed\n", wftest_failures), 1) : 0)

#endif
