# Mesh and animation files. OpenMesh stays inside openmesh_io.cpp behind wfmeshio.h.
openmesh_dep = dependency('openmesh')
# assimp reads glTF 2.0, FBX and Collada (assimp_io.cpp); see docs/files.md.
assimp_dep = dependency('assimp', version : '>= 5.0')
wfmeshio_lib = static_library('wfmeshio',
  files('common.c', 'pattern.c', 'pointcache.c', 'sequence.c', 'gltf_writer.c', 'load.c', 'openmesh_io.cpp', 'assimp_io.cpp'),
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep, openmesh_dep, assimp_dep],
  pic : true)
wfmeshio_dep = declare_dependency(link_with : wfmeshio_lib,
  include_directories : include_directories('.'),
  dependencies : [wfcore_dep, openmesh_dep, assimp_dep])
