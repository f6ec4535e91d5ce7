/* Type finder of .wfc files (application/x-wfc). */
#ifndef GST_WFC_TYPEFIND_H
#define GST_WFC_TYPEFIND_H

#include <gst/gst.h>

G_BEGIN_DECLS

GST_TYPE_FIND_REGISTER_DECLARE (wfc);

G_END_DECLS

#endif
