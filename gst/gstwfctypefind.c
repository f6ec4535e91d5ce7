/* Type finder of .wfc files: the container magic `WFC1`, version 1, and a
 * model (`WFM`, version 1 or 2) right after the 17-byte fixed header
 * (codec/FORMAT.md "Container"). */
#include "gstwfctypefind.h"
#include "gstwfcmux.h"
#include <string.h>

static GstStaticCaps wfc_caps = GST_STATIC_CAPS (WF_CAPS_WFC_NAME);

static void
wfc_type_find (GstTypeFind *tf, gpointer user_data)
{
  const guint8 *data = gst_type_find_peek (tf, 0, 21);
  guint prob;

  if (!data) {
    data = gst_type_find_peek (tf, 0, 5);
    if (!data)
      return;
  }
  if (memcmp (data, WF_CONTAINER_MAGIC, 4) != 0 || data[4] != 1)
    return;
  prob = GST_TYPE_FIND_LIKELY;
  data = gst_type_find_peek (tf, 17, 4);
  if (data && memcmp (data, "WFM", 3) == 0 && (data[3] == 1 || data[3] == 2))
    prob = GST_TYPE_FIND_MAXIMUM;
  gst_type_find_suggest_empty_simple (tf, prob, WF_CAPS_WFC_NAME);
}

GST_TYPE_FIND_REGISTER_DEFINE (wfc, WF_CAPS_WFC_NAME, GST_RANK_PRIMARY,
    wfc_type_find, "wfc", gst_static_caps_get (&wfc_caps), NULL, NULL);
