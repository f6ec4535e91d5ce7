# The `wireframe` GStreamer plugin: one shared module, every element registered in plugin.c.
# To add an element: append its .c to wf_gst_sources (one line) and one
# GST_ELEMENT_REGISTER line in plugin.c.
gstbase_dep = dependency('gstreamer-base-1.0', version : gst_req)
gstvideo_dep = dependency('gstreamer-video-1.0', version : gst_req)
gstrtp_dep = dependency('gstreamer-rtp-1.0', version : gst_req)

wf_gst_sources = files(
  'plugin.c',
  'gstwfrender.c',
  'wfutil.c',
  'gstwftestsrc.c',
  'gstwfenc.c',
  'gstwfdec.c',
  'gstwfsrc.c',
  'gstwfsink.c',
  'gstwfcompare.c',
  'gstrtpwfpay.c', 'gstrtpwfdepay.c',
  'gstgilbertloss.c',
  'gstwfcmux.c', 'gstwfcdemux.c', 'gstwfctypefind.c',
)

wf_gst_plugin = shared_module('gstwireframe', wf_gst_sources,
  c_args : ['-DPACKAGE="gst-wireframe"',
            '-DVERSION="@0@"'.format(meson.project_version()),
            '-DGST_PACKAGE_NAME="gst-wireframe"',
            '-DGST_PACKAGE_ORIGIN="Unknown package origin"',
            '-DGST_LICENSE="LGPL"'],
  include_directories : include_directories('.'),
  gnu_symbol_visibility : 'hidden',
  link_args : cc.get_supported_link_arguments(
    '-Wl,--version-script=' + meson.current_source_dir() / 'plugin.map'),
  link_depends : files('plugin.map'),
  dependencies : [wfcore_dep, wfmeshio_dep, wfraster_dep, gst_dep, gstbase_dep,
                  gstvideo_dep, gstrtp_dep, gstwireframe_dep],
  install : true,
  install_dir : get_option('libdir') / 'gstreamer-1.0',
  # finds libgstwireframe-1.0 in a prefix outside the loader's path
  install_rpath : get_option('prefix') / get_option('libdir'))

# Where tests and `meson devenv` find the plugin.
wf_gst_plugin_dir = meson.current_build_dir()
