# Examples of embedding: C and Python senders and receivers over RTP on
# 127.0.0.1 (appsrc/appsink), and a receiver that writes the decoded mesh
# as PLY with its own code. docs/embedding.md walks through them.
# They use only libgstwireframe-1.0 (and appsrc/appsink through their
# signals), so pkg-config gstreamer-wireframe-1.0 alone builds them.
example_deps = [gstwireframe_dep, libm]
example_sender = executable('sender', 'sender.c', dependencies : example_deps)
example_receiver = executable('receiver', 'receiver.c', dependencies : example_deps)
example_ply = executable('ply-writer', 'ply-writer.c', dependencies : example_deps)

example_env = environment(wf_sanitize_vars + {
  'GST_PLUGIN_PATH_1_0' : wf_gst_plugin_dir,
  'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry.bin',
  'GI_TYPELIB_PATH' : wf_gir_dir,
  'LD_LIBRARY_PATH' : wf_gir_dir + ':' + meson.project_build_root() / 'codec',
  'GST_DEBUG' : '*:1',
  'PYTHONDONTWRITEBYTECODE' : '1',   # no __pycache__ in the source tree
})
run_pair = find_program('run-pair.sh')
foreach loss : ['0', '10']
  test('example_c_loss' + loss, run_pair,
    args : [example_receiver, example_sender, '100', loss],
    env : example_env, suite : 'examples', timeout : 300,
    depends : wf_gst_plugin, is_parallel : false)
endforeach
test('example_ply', example_ply, args : [meson.current_build_dir() / 'ply'],
  env : example_env, suite : 'examples', timeout : 300, depends : wf_gst_plugin)

# The Python pair, through gi on Debian's python3-gi (/usr/bin/python3).
gi_python = find_program('/usr/bin/python3', required : false)
if gstwireframe_gir.length() > 0 and gi_python.found() and run_command(gi_python, '-c',
    'import gi; gi.require_version("Gst", "1.0"); gi.require_version("GstApp", "1.0")',
    check : false).returncode() == 0
  py_cmd = gi_python.full_path() + ' ' + meson.current_source_dir()
  foreach loss : ['0', '10']
    test('example_python_loss' + loss, run_pair,
      args : [py_cmd / 'receiver.py', py_cmd / 'sender.py', '100', loss],
      env : example_env, suite : 'examples', timeout : 300,
      depends : [wf_gst_plugin, gstwireframe_gir], is_parallel : false)
  endforeach
endif
