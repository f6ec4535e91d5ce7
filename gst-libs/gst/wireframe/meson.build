# libgstwireframe-1.0: what a GStreamer application needs to produce and
# consume wireframe streams (caps <-> model, frame buffers, the frame meta),
# modelled on gst-plugins-base's libgstvideo. The plugin links it too, so
# every rule about caps lives here once.
gstwireframe_sources = files('wfcaps.c')

gstwireframe_lib = shared_library('gstwireframe-1.0', gstwireframe_sources,
  include_directories : include_directories('.'),
  dependencies : [wfcore_shared_dep, gst_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true)
gstwireframe_dep = declare_dependency(link_with : gstwireframe_lib,
  include_directories : include_directories('.', '../..'),
  dependencies : [wfcore_shared_dep, gst_dep])
