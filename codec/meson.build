# The codec core: C11, libc and libm only.
wfcore_sources = files(
  'status.c',
  'rangecoder.c',
  'framing.c',
  'encoder.c',
  'decoder.c',
  'quant.c',
  'paper.c',
  'predictive.c',
  'lowdelay.c',
  'ratecontrol.c',
  'scene.c',
  'metrics.c',
  'container.c',
  'synth.c',
  'synth_shapes.c',
  'gilbert.c',
  'rtppayload.c',
  'rtpreceiver.c',
  'version.c',
  'pca.c',
  'segment.c',
  'access.c',
)

wf_version_parts = meson.project_version().split('.')
wfversion_h = configure_file(input : 'wfversion.h.in', output : 'wfversion.h',
  configuration : {
    'WF_VERSION' : meson.project_version(),
    'WF_VERSION_MAJOR' : wf_version_parts[0],
    'WF_VERSION_MINOR' : wf_version_parts[1],
    'WF_VERSION_MICRO' : wf_version_parts[2],
  })

wfcore_inc = include_directories('.')
wfcore_lib = static_library('wfcore', wfcore_sources,
  include_directories : wfcore_inc,
  dependencies : libm,
  c_args : cc.get_supported_arguments('-fvisibility=hidden'),
  pic : true)
wfcore_dep = declare_dependency(link_with : wfcore_lib,
  include_directories : wfcore_inc,
  dependencies : libm)

# The same objects as an installed shared library for applications that do
# not use GStreamer: libwireframe-1.0, header <wireframe.h>, pkg-config
# wireframe-1.0. It exports what wireframe.h declares and nothing else.
wfcore_shared = shared_library('wireframe-1.0',
  link_whole : wfcore_lib,
  dependencies : libm,
  version : meson.project_version(),
  soversion : '0',
  install : true)
wfcore_shared_dep = declare_dependency(link_with : wfcore_shared,
  include_directories : wfcore_inc)
install_headers('wireframe.h', 'wf_codec.h', 'wf_rtp.h', 'wf_sim.h', wfversion_h, subdir : 'wireframe-1.0')
pkg = import('pkgconfig')
pkg.generate(wfcore_shared,
  libraries : ['-lm'],
  name : 'wireframe-1.0',
  description : 'gst-wireframe codec core: DPCM coding of animated wireframe meshes',
  subdirs : 'wireframe-1.0')
