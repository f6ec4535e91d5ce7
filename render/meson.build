# Software wireframe rasteriser (C++, GLM for the camera) behind wfraster.h.
glm_dep = dependency('glm')
wfraster_lib = static_library('wfraster', files('raster.cpp'),
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep, glm_dep],
  pic : true)
wfraster_dep = declare_dependency(link_with : wfraster_lib,
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep])

# Benchmark program for the renderer (tools/bench_render.c, kept beside the
# other tools): prints the median frames per second, never a test.
bench_render = executable('bench_render', files('../tools/bench_render.c', '../tools/toolutil.c'),
  c_args : ['-DWF_DEFAULT_DATA_DIR="@0@"'.format(
    meson.project_source_root() / '..' / 'shared' / 'data')],
  dependencies : [wfraster_dep, wfmeshio_dep])
benchmark('render', bench_render, args : ['-r', '5'], timeout : 300)
