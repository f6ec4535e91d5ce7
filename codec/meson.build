# The codec core: C11, libc and libm only.
wfcore_sources = files(
  'status.c',
  'rangecoder.c',
  'frame.c',
  'scene.c',
  'metrics.c',
  'container.c',
  'synth.c',
  'gilbert.c',
  'rtppayload.c',
  'rtpreceiver.c',
)

wfcore_inc = include_directories('.')
wfcore_lib = static_library('wfcore', wfcore_sources,
  include_directories : wfcore_inc,
  dependencies : libm,
  pic : true)
wfcore_dep = declare_dependency(link_with : wfcore_lib,
  include_directories : wfcore_inc,
  dependencies : libm)
