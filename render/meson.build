# Software wireframe rasteriser (C++, GLM for the camera) behind wfraster.h.
glm_dep = dependency('glm')
wfraster_lib = static_library('wfraster', files('raster.cpp'),
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep, glm_dep],
  pic : true)
wfraster_dep = declare_dependency(link_with : wfraster_lib,
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep])
