project('gst-wireframe', 'c', 'cpp',
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 1.0',
  default_options : ['c_std=c11', 'cpp_std=c++17', 'warning_level=2',
                     'buildtype=debugoptimized', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')
cxx = meson.get_compiler('cpp')

warning_flags = ['-Wshadow', '-Wpointer-arith', '-Wmissing-declarations',
                 '-Wformat=2', '-Wno-unused-parameter', '-Wundef']
add_project_arguments(cc.get_supported_arguments(warning_flags + ['-Wmissing-prototypes']),
                      language : 'c')
add_project_arguments(cxx.get_supported_arguments(warning_flags), language : 'cpp')
# The core uses POSIX clock_gettime in tools only; keep the library strictly C11.
add_project_arguments('-D_POSIX_C_SOURCE=200809L', language : 'c')

libm = cc.find_library('m', required : false)

subdir('codec')
subdir('meshio')
subdir('render')

gst_req = '>= 1.22'
gst_dep = dependency('gstreamer-1.0', version : gst_req, required : get_option('gst'))
if gst_dep.found()
  subdir('gst-libs/gst/wireframe')
  subdir('gst')
endif

subdir('tools')
subdir('tests')
if gst_dep.found()
  subdir('examples')
endif

# `meson devenv -C build` gives a shell where gst-inspect-1.0 and gst-launch-1.0
# find the plugin of this build tree.
devenv = environment()
if gst_dep.found()
  devenv.prepend('GST_PLUGIN_PATH', wf_gst_plugin_dir)
  devenv.prepend('GST_PLUGIN_PATH_1_0', wf_gst_plugin_dir)
  devenv.set('GST_REGISTRY_1_0', meson.project_build_root() / 'registry.bin')
  # the libraries and the typelib of this build (C and Python examples)
  devenv.prepend('LD_LIBRARY_PATH', wf_gir_dir, meson.project_build_root() / 'codec')
  devenv.prepend('GI_TYPELIB_PATH', wf_gir_dir)
endif
devenv.prepend('PATH', meson.project_build_root() / 'tools')
meson.add_devenv(devenv)

# `meson compile -C build clang-format` formats the C/C++ sources in place,
# `clang-format-check` lists those that differ (.ci/format, docs/contributing.md).
format_prog = find_program('.ci/format')
run_target('clang-format', command : [format_prog])
run_target('clang-format-check', command : [format_prog, '--check'])
