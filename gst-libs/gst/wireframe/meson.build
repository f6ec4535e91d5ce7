# libgstwireframe-1.0: what a GStreamer application needs to produce and
# consume wireframe streams (caps <-> model, frame buffers, the frame meta),
# modelled on gst-plugins-base's libgstvideo. The plugin links it too, so
# every rule about caps lives here once and its GTypes exist once per
# process. Built with -fvisibility=hidden: WF_GST_API marks the exports.
gstwireframe_sources = files('wfcaps.c', 'wfmodel.c', 'wfinfo.c', 'wfmeta.c')
gstwireframe_headers = files('gstwireframe.h', 'wfgstapi.h', 'wfmodel.h',
  'wfinfo.h', 'wfmeta.h', 'wfcaps.h')

gstwireframe_lib = shared_library('gstwireframe-1.0', gstwireframe_sources,
  c_args : cc.get_supported_arguments('-fvisibility=hidden'),
  include_directories : include_directories('.', '../..'),
  dependencies : [wfcore_shared_dep, gst_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true)
install_headers(gstwireframe_headers, subdir : 'gstreamer-1.0' / 'gst' / 'wireframe')
import('pkgconfig').generate(gstwireframe_lib,
  name : 'gstreamer-wireframe-1.0',
  description : 'gst-wireframe: caps, models and frames of wireframe streams for GStreamer applications',
  requires : ['gstreamer-1.0', 'wireframe-1.0'],
  subdirs : 'gstreamer-1.0',
  variables : ['pluginsdir=${libdir}/gstreamer-1.0'])

# GObject introspection (Python through gi.repository.GstWireframe).
gir_dep = dependency('gobject-introspection-1.0', required : false)
gstwireframe_gir = []
# (not under -Db_sanitize: the scanner's dumper would need the runtimes)
if gir_dep.found() and find_program('g-ir-scanner', required : false).found() and get_option('b_sanitize') == 'none'
  gstwireframe_gir = import('gnome').generate_gir(gstwireframe_lib,
    sources : files('wfgstapi.h', 'wfmodel.h', 'wfmodel.c', 'wfinfo.h',
      'wfinfo.c', 'wfmeta.h', 'wfmeta.c'),
    namespace : 'GstWireframe',
    nsversion : '1.0',
    identifier_prefix : 'WfGst',
    symbol_prefix : 'wf_gst',
    includes : ['Gst-1.0'],
    header : 'gst/wireframe/gstwireframe.h',
    dependencies : [wfcore_shared_dep, gst_dep],
    # the meta's GType needs GStreamer initialised (as gst-plugins-base does)
    extra_args : ['--quiet', '--warn-all',
      '--add-init-section=extern void gst_init(gint*,gchar**);' +
      'g_setenv("GST_REGISTRY_DISABLE", "yes", TRUE);' +
      'g_setenv("GST_PLUGIN_SYSTEM_PATH_1_0", "", TRUE);' +
      'g_setenv("GST_PLUGIN_PATH_1_0", "", TRUE);' +
      'gst_init(NULL,NULL);'],
    install : true)
endif
gstwireframe_dep = declare_dependency(link_with : gstwireframe_lib,
  include_directories : include_directories('.', '../..'),
  dependencies : [wfcore_shared_dep, gst_dep])
# Where typelibs of this build are (tests and meson devenv).
wf_gir_dir = meson.current_build_dir()
