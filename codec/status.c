/* Status codes: one static sentence per WfStatus. */
#include "wireframe.h"

const char *wf_strerror(int status)
{
  switch (status) {
  case WF_OK:
    return "success";
  case WF_ERR_BAD_ARG:
    return "an argument is out of range or NULL";
  case WF_ERR_BUFFER_TOO_SMALL:
    return "the output buffer is too small";
  case WF_ERR_CORRUPT:
    return "the input is malformed, truncated or has trailing bytes";
  case WF_ERR_VERSION:
    return "the input uses an unknown bitstream version";
  case WF_ERR_NOMEM:
    return "out of memory";
  case WF_ERR_MISMATCH:
    return "the frame does not belong to this scene model";
  case WF_ERR_NO_REFERENCE:
    return "a predicted frame arrived without the frame or quantiser table it refers to";
  case WF_ERR_FORMAT:
    return "a file is not in the format it claims to be";
  case WF_ERR_UNSUPPORTED:
    return "the request is valid but not supported by this build";
  case WF_ERR_LIMIT:
    return "the input is valid but beyond a receiver limit";
  default:
    return "unknown status code";
  }
}
