/* Minimal helpers for the plain-executable tests: exit 0 pass, 1 fail, 77 skip. */
#ifndef WFTEST_H
#define WFTEST_H

#include <stdio.h>
#include <stdlib.h>

static int wftest_failures;

#define CHECK(cond)                                                          \
  do {                                                                       \
    if (!(cond)) {                                                           \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      wftest_failures++;                                                     \
    }                                                                        \
  } while (0)

#define CHECK_MSG(cond, ...)                                                 \
  do {                                                                       \
    if (!(cond)) {                                                           \
      fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                          \
      fputc('\n', stderr);                                                   \
      wftest_failures++;                                                     \
    }                                                                        \
  } while (0)

#define CHECK_OK(expr)                                                       \
  do {                                                                       \
    int wftest_rc_ = (expr);                                                 \
    if (wftest_rc_ != 0) {                                                   \
      fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #expr,   \
              wftest_rc_);                                                   \
      wftest_failures++;                                                     \
    }                                                                        \
  } while (0)

/* Path of the shared data folder (WF_DATA_DIR), or NULL: tests then exit 77. */
static inline const char *wftest_data_dir(void)
{
  const char *d = getenv("WF_DATA_DIR");
  return (d && *d) ? d : NULL;
}

#define WFTEST_RESULT() (wftest_failures ? (fprintf(stderr, "%d check(s) failed\n", wftest_failures), 1) : 0)

#endif
