/* The library's version, for a run-time check against WF_VERSION. */
#include "wireframe.h"

uint32_t wf_version(void)
{
  return WF_VERSION;
}

const char *wf_version_string(void)
{
  return WF_VERSION_STRING;
}
