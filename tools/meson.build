# Command-line tools and benchmark programs.
# What they share: clocks, median of runs, JSON output, progress (toolutil.h).
wftools_lib = static_library('wftools', 'toolutil.c', dependencies : libm)
wftools_dep = declare_dependency(link_with : wftools_lib,
  include_directories : include_directories('.'))

wfcodec = executable('wfcodec', 'wfcodec.c',
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep, libm],
  install : true)

# The paper's loss experiments (Figure 5, Table 2) at the codec level.
wfloss = executable('wfloss', 'wfloss.c',
  c_args : ['-DWF_PLOT_SCRIPT="@0@"'.format(meson.current_source_dir() / 'plot_results.py')],
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep, libm, dependency('threads')],
  install : true)

# --- engineer "net": network experiments (RTP sessions in one process)
# The pipelines are the recipes in pipelines/ (tools/recipe.h), shared with
# pipelines/sender.sh and receiver.sh, which run them in wfplay.
if gst_dep.found()
  recipe_install_dir = get_option('datadir') / 'gst-wireframe' / 'pipelines'
  install_data('../pipelines/sender.pipeline', '../pipelines/sender-audio.pipeline',
    '../pipelines/receiver.pipeline', '../pipelines/receiver-audio.pipeline',
    install_dir : recipe_install_dir)
  recipe_args = ['-DWF_RECIPE_DIR="@0@"'.format(meson.project_source_root() / 'pipelines'),
                 '-DWF_RECIPE_INSTALL_DIR="@0@"'.format(get_option('prefix') / recipe_install_dir)]
  recipe_lib = static_library('wfrecipe', 'recipe.c',
    c_args : recipe_args,
    dependencies : [gst_dep])
  wfnetlab = executable('wfnetlab', 'wfnetlab.c', 'lipsync.c', 'onsets.c',
    link_with : recipe_lib,
    dependencies : [wfcore_dep, gst_dep, gstrtp_dep, dependency('gstreamer-app-1.0'), libm],
    install : true)
  wfplay = executable('wfplay', 'wfplay.c',
    link_with : recipe_lib,
    dependencies : [gst_dep],
    install : true)
endif

# --- engineer "synth": the study behind the predictive profile (docs/profile-study.md)
profile_study = executable('profile_study', 'profile_study.c',
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep, libm])

# --- engineer "frames2": frame codec speed, bits and slices on a PC2 sequence
executable('bench_frames', 'bench_frames.c',
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep])

# --- engineer "net": RTSP server of the talking head (pay0 audio, pay1 mesh)
rtspserver_dep = dependency('gstreamer-rtsp-server-1.0', version : '>= 1.22',
  required : false)
if gst_dep.found() and rtspserver_dep.found()
  wfrtspserver = executable('wfrtspserver', 'wfrtspserver.c',
    dependencies : [gst_dep, rtspserver_dep, dependency('gio-2.0')],
    install : true)
endif

# Peer benchmark (tools/bench_rd.py, docs/peers.md): meshoptimizer + zstd on the
# same frames; built only when both libraries are installed (tests/deps.sh).
meshopt_lib = cc.find_library('meshoptimizer', required : false)
zstd_dep = dependency('libzstd', required : false)
# What the peers share: input options, wf_metrics, the JSON line (bench_peer.h).
bench_peer_lib = static_library('benchpeer', 'bench_peer.c',
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep])
bench_peer_exes = []
bench_peer_dep = declare_dependency(link_with : bench_peer_lib,
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep])
if meshopt_lib.found() and zstd_dep.found() and cc.has_header('meshoptimizer.h')
  bench_peer_exes += executable('bench_peers', 'bench_peers.c',
    dependencies : [bench_peer_dep, meshopt_lib, zstd_dep, libm])
endif
# The other peers, each built when its libraries are installed (tests/deps.sh):
# grid + temporal deltas + xz, Draco per frame, whole-sequence PCA + xz.
lzma_dep = dependency('liblzma', required : false)
if lzma_dep.found()
  bench_peer_exes += executable('bench_xz', 'bench_xz.c',
    dependencies : [bench_peer_dep, lzma_dep, libm])
endif
draco_dep = dependency('draco', required : false)
if draco_dep.found()
  bench_peer_exes += executable('bench_draco', 'bench_draco.cpp',
    dependencies : [bench_peer_dep, draco_dep])
endif
eigen_dep = dependency('eigen3', required : false, include_type : 'system')
if eigen_dep.found() and lzma_dep.found()
  bench_peer_exes += executable('bench_pca', 'bench_pca.cpp',
    dependencies : [bench_peer_dep, eigen_dep, lzma_dep])
endif

# --- the hostile campaign against the receiver (a short run is in the suite)
if gst_dep.found()
  wfcampaign = executable('wfcampaign', 'wfcampaign.c',
    dependencies : [wfcore_dep, wfmeshio_dep, gstwireframe_dep, gst_dep, gstrtp_dep, libm,
                    dependency('gstreamer-app-1.0')],
    include_directories : include_directories('../gst'))
endif

# --- once per stream: model parse, checksum, encoder and decoder creation
executable('bench_setup', 'bench_setup.c',
  dependencies : [wfcore_dep, wfmeshio_dep, wftools_dep])
