/* gst-wireframe: the `wireframe` plugin.
 *
 * One plugin registers every element. To add an element, declare it in its
 * own header with GST_ELEMENT_REGISTER_DECLARE and add one
 * GST_ELEMENT_REGISTER line below.
 */
#include <gst/gst.h>

#include "gstwftestsrc.h"
#include "gstwfrender.h"
#include "gstwfenc.h"
#include "gstwfdec.h"
#include "gstwfsrc.h"
#include "gstwfsink.h"
#include "gstwfcompare.h"
#include "gstrtpwfpay.h"
#include "gstrtpwfdepay.h"
#include "gstgilbertloss.h"
#include "gstwfcmux.h"
#include "gstwfcdemux.h"
#include "gstwfctypefind.h"

static gboolean
plugin_init (GstPlugin *plugin)
{
  gboolean ret = TRUE;

  /* one line per element: ret &= GST_ELEMENT_REGISTER (name, plugin); */
  ret &= GST_ELEMENT_REGISTER (wftestsrc, plugin);
  ret &= GST_ELEMENT_REGISTER (wfrender, plugin);
  ret &= GST_ELEMENT_REGISTER (wfenc, plugin);
  ret &= GST_ELEMENT_REGISTER (wfdec, plugin);
  ret &= GST_ELEMENT_REGISTER (wfsrc, plugin);
  ret &= GST_ELEMENT_REGISTER (wfsink, plugin);
  ret &= GST_ELEMENT_REGISTER (wfcompare, plugin);
  ret &= GST_ELEMENT_REGISTER (rtpwfpay, plugin);
  ret &= GST_ELEMENT_REGISTER (rtpwfdepay, plugin);
  ret &= GST_ELEMENT_REGISTER (gilbertloss, plugin);
  ret &= GST_ELEMENT_REGISTER (wfcmux, plugin);
  ret &= GST_ELEMENT_REGISTER (wfcdemux, plugin);
  ret &= GST_TYPE_FIND_REGISTER (wfc, plugin);

  return ret;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, wireframe,
    "Animated wireframe mesh coding and streaming", plugin_init, VERSION,
    GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
