# Tests, grouped by subject. Core tests are plain executables (exit 0 pass,
# 1 fail, 77 skip); add one by adding a line to its subject's dict. Test
# names and suites are what CI and people select by: keep them.
data_dir = meson.project_source_root() / '..' / 'shared' / 'data'
test_env = environment()
test_env.set('WF_DATA_DIR', data_dir)
test_env.set('WF_BUILD_DIR', meson.project_build_root())
test_env.set('WF_SOURCE_DIR', meson.project_source_root())

# --- codec: the coder, its profiles and rate control, the model and its
# serialisation, the .wfc container, the metrics (codec/, wfcore only)
codec_tests = {
  'rangecoder' : files('test_rangecoder.c'),
  'frames' : files('test_frames.c'),
  'profile' : files('test_profile.c'),
  'ratecontrol' : files('test_ratecontrol.c'),
  'container' : files('test_container.c'),
  'metrics' : files('test_metrics.c'),
}

# --- simulation in the core: synthetic sources, the Gilbert loss model
simulation_tests = {
  'synth' : files('test_synth.c'),
  'gilbert' : files('test_gilbert.c'),
}

# --- RTP payload format and receiver in the core (codec/rtppayload.c)
rtp_tests = {
  'rtppayload' : files('test_rtppayload.c'),
}

foreach name, src : codec_tests + simulation_tests + rtp_tests
  exe = executable('test_' + name, src, dependencies : wfcore_dep)
  test(name, exe, env : test_env, suite : name in ['container', 'metrics'] ? 'io' : 'core',
    timeout : 300)
endforeach

# --- meshio: mesh files, sequences, glTF in and out, hostile files (the
# model test reads and writes model files through meshio too)
meshio_tests = {
  'scene' : files('test_scene.c'),
  'meshio' : files('test_meshio.c'),
  'meshio_data' : files('test_meshio_data.c'),
  'meshio_gltf' : files('test_meshio_gltf.c'),
  'gltf_writer' : files('test_gltf_writer.c'),
  'sequence' : files('test_sequence.c'),
  'meshio_hostile' : files('test_meshio_hostile.c'),
}
foreach name, src : meshio_tests
  exe = executable('test_' + name, src, dependencies : [wfcore_dep, wfmeshio_dep])
  test(name, exe, env : test_env, suite : 'io', timeout : 300)
endforeach

# --- rendering (render/wfraster.h)
render_tests = {
  'raster' : files('test_raster.c'),
}
foreach name, src : render_tests
  exe = executable('test_' + name, src, dependencies : wfraster_dep)
  test(name, exe, env : test_env, suite : 'render', timeout : 300)
endforeach

# --- fuzz targets: replayed from tests/fuzz/corpus by a plain main
subdir('fuzz')

# Under -Db_sanitize the plugin is built with ASan/UBSan: GStreamer must load
# it in-process (no forked, uninstrumented plugin scanner), and programs that
# are not instrumented (gst-launch-1.0, the shell) need the runtimes preloaded.
# Their own exit-time allocations are not ours, so leak checking stays with
# the instrumented test executables.
wf_sanitize_vars = {}
wf_launch_sanitize_vars = {}
if get_option('b_sanitize') != 'none'
  wf_sanitize_vars = {
    'GST_REGISTRY_FORK' : 'no',
    'ASAN_OPTIONS' : 'detect_leaks=1:fast_unwind_on_malloc=0:abort_on_error=1',
    'LSAN_OPTIONS' : 'suppressions=' + meson.current_source_dir() / 'gst' / 'lsan.supp' + ':print_suppressions=0',
  }
  preload = []
  foreach rt : ['asan', 'ubsan']
    if get_option('b_sanitize').contains(rt == 'asan' ? 'address' : 'undefined')
      preload += run_command(cc, '-print-file-name=lib@0@.so'.format(rt), check : true).stdout().strip()
    endif
  endforeach
  wf_launch_sanitize_vars = wf_sanitize_vars + {
    'LD_PRELOAD' : ' '.join(preload),
    'ASAN_OPTIONS' : 'detect_leaks=0:abort_on_error=1',
  }
endif

# --- elements, RTP, rendering, embedding and network tests (tests/gst)
if gst_dep.found()
  subdir('gst')
endif

# --- tools and the scripts of pipelines/: wfcodec bench on the talking head
# and the shared sequences (77 without them), .wfc between the tools and the
# elements (MDD out, progress, plots), loss experiments (tools/wfloss.c,
# short sweeps checked for behaviour), the pipelines/ scripts headless
test('bench_data', find_program('test_bench.sh'), env : test_env, suite : 'tools',
  timeout : 300, depends : [wfcodec])
if gst_dep.found()
  files_env = environment(wf_launch_sanitize_vars)
  files_env.set('WF_BUILD_DIR', meson.project_build_root())
  files_env.set('WF_SOURCE_DIR', meson.project_source_root())
  files_env.set('GST_PLUGIN_PATH_1_0', wf_gst_plugin_dir)
  files_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'registry-files-tools.bin')
  test('files_tools', find_program('test_files_tools.sh'), env : files_env, suite : 'tools',
    timeout : 300, depends : [wfloss, wfcodec, wf_gst_plugin])
endif
test('wfloss', find_program('test_wfloss.sh'), env : test_env, suite : 'tools',
  timeout : 120, depends : [wfloss, wfcodec])
if gst_dep.found()
  # The real scripts of pipelines/, headless, on short inputs.
  foreach script : ['demo', 'render', 'equal']
    pipeline_env = environment(wf_launch_sanitize_vars)
    pipeline_env.set('WF_DATA_DIR', data_dir)
    pipeline_env.set('WF_BUILD_DIR', meson.project_build_root())
    pipeline_env.set('WF_SOURCE_DIR', meson.project_source_root())
    test('pipeline_' + script, find_program('test_pipelines.sh'), args : [script],
      env : pipeline_env, suite : 'pipelines', timeout : 300, is_parallel : false,
      depends : [wfcodec])
  endforeach
endif

# --- embedding and installation: install, out-of-tree build of the C
# examples with pkg-config only, the pair against the installed plugin,
# exported symbols (libgstwireframe-1.0 as an application uses it: tests/gst)
if gst_dep.found() and get_option('b_sanitize') == 'none'
  test('install_out_of_tree', find_program('test_install.sh'), env : test_env,
    suite : 'examples', timeout : 300, is_parallel : false,
    depends : [wf_gst_plugin, wfcore_shared, gstwireframe_lib])
endif

# --- encoder settings (codec/encoder.c): getters and live levels changes
settings_exe = executable('test_settings', files('test_settings.c'), dependencies : wfcore_dep)
test('settings', settings_exe, env : test_env, suite : 'core', timeout : 300)

# --- whole sequences through meshio (wf_sequence_load) and the metrics'
# changed-node rule as the tools use it
test('sequence_load', executable('test_sequence_load', 'test_sequence_load.c',
    dependencies : [wfcore_dep, wfmeshio_dep]), env : test_env, suite : 'io', timeout : 300)
test('metrics_changed', executable('test_metrics_changed', 'test_metrics_changed.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- the segment mode (codec/segment.c): round trips within the bound, loss
# of basis and frame units, truncated and corrupt units, old decoders
test('segment', executable('test_segment', 'test_segment.c', dependencies : wfcore_dep),
  env : test_env, suite : 'core', timeout : 300)
test('segment_tool', find_program('test_segment_tool.sh'), env : test_env, suite : 'tools',
  timeout : 300, depends : [wfcodec])

# --- range coder fast paths (codec/rangecoder.h): the reference calls'
# bytes, values and costs, exactly
test('rc_fast', executable('test_rc_fast', 'test_rc_fast.c', dependencies : wfcore_dep),
  env : test_env, suite : 'core', timeout : 300)

# --- the low-delay profile's modes and previous-motion state (codec/lowdelay.c)
test('lowdelay_modes', executable('test_lowdelay_modes', 'test_lowdelay_modes.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- rate control under loss: a lost step change and its repeats, the
# bucket and the 1 s windows (codec/ratecontrol.c)
test('ratecontrol_loss', executable('test_ratecontrol_loss', 'test_ratecontrol_loss.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- the peer benchmark (tools/bench_rd.py, docs/peers.md) on the first
# frames of horse-gallop: tables, JSON and KG figures checked (77 without the
# shared data or a peer's library)
test('bench_peers', find_program('test_peers.sh'), env : test_env, suite : 'tools',
  timeout : 600, depends : [wfcodec] + bench_peer_exes)

# --- the segment encoder's search: both sides of the estimate's threshold,
# a basis where it pays and none where it cannot
test('segment_search', executable('test_segment_search', 'test_segment_search.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- the low-delay profile on quads, scrambled triangles, a non-manifold
# fan: the bound, the decoder equal to the encoder's loop, slices, a loss
test('lowdelay_shapes', executable('test_lowdelay_shapes', 'test_lowdelay_shapes.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- the segment mode over RTP: access units (a basis prefixed to its first
# frame), the receiver's checks and order, late join, a lost basis, hostile
# units (tests/test_segment_rtp.c)
test('segment_rtp', executable('test_segment_rtp', 'test_segment_rtp.c',
    dependencies : wfcore_dep), env : test_env, suite : 'core', timeout : 300)

# --- every command of the README's Examples block as written, in order
# (tests/test_readme.sh; its fixed ports 5000, 5002 and 8554 on 127.0.0.1)
if gst_dep.found() and rtspserver_dep.found()
  readme_env = environment(wf_launch_sanitize_vars)
  readme_env.set('WF_BUILD_DIR', meson.project_build_root())
  readme_env.set('WF_SOURCE_DIR', meson.project_source_root())
  test('readme_examples', find_program('test_readme.sh'), env : readme_env,
    suite : 'pipelines', timeout : 300,
    depends : [wfcodec, wfrtspserver, wf_gst_plugin])
endif

# --- rate control of the segment mode: a segment coded again, the rate of
# every segment and 1 s window, a bitrate change applied to the segment held
# (tests/test_ratecontrol_segment.c)
test('ratecontrol_segment', executable('test_ratecontrol_segment',
    'test_ratecontrol_segment.c', dependencies : wfcore_dep), env : test_env, suite : 'core',
  timeout : 300)

# --- wfcodec --profile segment --bitrate: encode, decode, the bench's window
# and segment figures, a ceiling (tests/test_segrate_tool.sh)
test('segrate_tool', find_program('test_segrate_tool.sh'), env : test_env, suite : 'tools',
  timeout : 300, depends : [wfcodec])

# --- the access-unit layer (codec/access.c): one peek and one decoder for
# coded frames and segment-mode access units, concealment of both kinds
test('access', executable('test_access', 'test_access.c', dependencies : wfcore_dep),
  env : test_env, suite : 'core', timeout : 300)

# --- bench_pca --window: a window of the whole sequence codes what the
# baseline codes, short windows are reassembled in order, a negative one is
# refused (77 without the shared data or bench_pca's libraries)
test('bench_pca_window', find_program('test_pca_window.sh'), env : test_env, suite : 'tools',
  timeout : 300, depends : bench_peer_exes)

# --- wfloss --profile: the loss experiments for every profile, decoded
# through the access-unit layer (tests/test_wfloss_profiles.sh)
test('wfloss_profiles', find_program('test_wfloss_profiles.sh'), env : test_env,
  suite : 'tools', timeout : 300, depends : [wfloss, wfcodec])
