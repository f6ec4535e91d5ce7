/* Export macro of libgstwireframe-1.0 (built with -fvisibility=hidden):
 * every public declaration carries WF_GST_API, as libgstvideo's carry
 * GST_VIDEO_API. */
#ifndef WF_GST_API_H
#define WF_GST_API_H

#if defined(__GNUC__) || defined(__clang__)
#define WF_GST_API extern __attribute__ ((visibility ("default")))
#else
#define WF_GST_API extern
#endif

#endif
