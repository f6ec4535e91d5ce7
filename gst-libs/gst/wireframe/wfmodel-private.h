/* Inside libgstwireframe-1.0 only (not installed, not exported). */
#ifndef WF_GST_MODEL_PRIVATE_H
#define WF_GST_MODEL_PRIVATE_H

#include "wfmodel.h"

/* A model an info describes no longer takes nodes: the info's counts and
 * the caps made from it would go stale. */
void wf_gst_model_freeze (WfGstModel *model);

#endif
