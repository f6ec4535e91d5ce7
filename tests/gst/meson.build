# GStreamer element tests: gst-check (libcheck) executables run against the
# plugin in the build tree, plus real gst-launch-1.0 lines, grouped by
# subject: elements, rendering, RTP, embedding, network.
#
# Every test gets GST_PLUGIN_PATH_1_0 = the plugin's build dir (the system
# plugin path is kept: rtpbin, fakesink, ... are needed), its own registry
# file in the build dir, and CK_DEFAULT_TIMEOUT. Add a test by adding a line
# to its subject's dict below: name : files('source.c').
# Run under valgrind: meson test -C <build> --setup valgrind --suite gst
gstcheck_dep = dependency('gstreamer-check-1.0', version : gst_req, required : false)
gst_launch = find_program('gst-launch-1.0', required : false)

gst_test_vars = {
  'GST_PLUGIN_PATH_1_0' : wf_gst_plugin_dir,
  'CK_DEFAULT_TIMEOUT' : '120',
  'GST_DEBUG' : '*:1',
  'WF_DATA_DIR' : data_dir,
  'WF_BUILD_DIR' : meson.project_build_root(),
  'WF_SOURCE_DIR' : meson.project_source_root(),
}

# --- elements: wftestsrc, wfsrc, wfenc, wfdec (recovery, rate), wfsink,
# wfcompare, the .wfc elements, gilbertloss (the caps helpers come from
# libgstwireframe-1.0, in gst_test_deps)
gst_tests_elements = {
  'wfcodec' : files('test_wfcodec.c'),
  'wfsrc' : files('test_wfsrc.c'),
  'wfcompare' : files('test_wfcompare.c'),
  'wfcfile' : files('test_wfcfile.c'),
  'wffiles' : files('test_wffiles.c'),
  'wfdec_recovery' : files('test_wfdec_recovery.c'),
  'wfrate' : files('test_wfrate.c'),
  'gilbertloss' : files('test_gilbertloss.c'),
}

# --- rendering: wfrender
gst_tests_render = {
  'wfrender' : files('test_wfrender.c'),
}

# --- RTP: rtpwfpay, rtpwfdepay
gst_tests_rtp = {
  'rtpwf' : files('test_rtpwf.c', 'test_rtpwf_loss.c', 'test_rtpwf_timing.c',
                  'test_rtpwf_slices.c', 'rtpwftest.c'),
}

gst_test_deps = [gst_dep, gstcheck_dep, gstbase_dep, gstvideo_dep, gstrtp_dep,
                 wfcore_dep, wfmeshio_dep, gstwireframe_dep,
                 dependency('gstreamer-app-1.0', version : gst_req)]
if gstcheck_dep.found()
  foreach name, src : gst_tests_elements + gst_tests_render + gst_tests_rtp
    vars = gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-@0@.bin'.format(name),
    }
    exe = executable('gst_' + name, src,
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst'))
    test(name, exe, env : environment(vars), suite : 'gst', timeout : 300,
      depends : wf_gst_plugin)
  endforeach
endif

# --- elements: real gst-launch-1.0 lines (name : arguments); exit 0 = the
# pipeline reached EOS
gst_launch_tests = {
  'launch_roundtrip' : ['wftestsrc', 'num-buffers=120', '!', 'wfenc', 'key-int-max=30',
                        '!', 'wfdec', '!', 'fakesink'],
  'launch_compare' : ['wftestsrc', 'num-buffers=60', '!', 'tee', 'name=t',
                      't.', '!', 'queue', '!', 'c.sink_ref',
                      't.', '!', 'queue', '!', 'wfenc', '!', 'wfdec', '!', 'c.sink',
                      'wfcompare', 'name=c', '!', 'fakesink'],
}
if gst_launch.found()
  foreach name, args : gst_launch_tests
    vars = gst_test_vars + wf_launch_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-@0@.bin'.format(name),
    }
    test(name, gst_launch, args : ['-q'] + args, env : environment(vars),
      suite : 'gst', timeout : 300, depends : wf_gst_plugin)
  endforeach
endif

# --- elements under hostile input, short: every area, 25 cases each
# (tools/wfcampaign)
if is_variable('wfcampaign')
  test('campaign_short', wfcampaign, args : ['--cases', '25', '--seed', '1'],
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-campaign.bin'}),
    suite : 'gst', timeout : 180, depends : wf_gst_plugin)
endif

# --- embedding: libgstwireframe-1.0 (gst-libs/gst/wireframe) as an
# application uses it: its own headers and library only
gst_tests_embed = {
  'wflib' : files('test_wflib.c'),
}
if gstcheck_dep.found()
  foreach name, src : gst_tests_embed
    vars = gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-@0@.bin'.format(name),
    }
    exe = executable('gst_' + name, src, dependencies : [gstwireframe_dep, gstcheck_dep, libm])
    test(name, exe, env : environment(vars), suite : 'gst', timeout : 300,
      depends : wf_gst_plugin)
  endforeach
endif

# Leak checking with memcheck (GStreamer's suppressions are not installed on
# Debian, so only definite and indirect leaks fail a test). CK_FORK=no keeps
# the test bodies in the process valgrind watches.
valgrind = find_program('valgrind', required : false)
if valgrind.found()
  add_test_setup('valgrind',
    exe_wrapper : [valgrind, '--leak-check=full',
                   '--errors-for-leak-kinds=definite,indirect',
                   '--error-exitcode=1', '--num-callers=30',
                   '--suppressions=' + meson.current_source_dir() / 'valgrind.supp'],
    env : {'G_SLICE' : 'always-malloc', 'G_DEBUG' : 'gc-friendly',
           'CK_FORK' : 'no', 'CK_DEFAULT_TIMEOUT' : '1200'},
    timeout_multiplier : 20)
endif

# --- network: sessions over UDP on 127.0.0.1 (free ports),
# each bounded to a few seconds. wfnetlab runs sender and receiver in one
# process and asserts with --expect-*; the scripts are the pipelines/ ones.
net_vars = gst_test_vars + wf_sanitize_vars + {'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-net.bin'}
# The scripts run their pipelines in wfplay (and rtsp.sh the server);
# the preloaded runtimes also cover the uninstrumented bash around them.
net_script_vars = gst_test_vars + wf_launch_sanitize_vars + {'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-net.bin'}
if is_variable('wfnetlab')
  net_key = '000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d'
  net_tests = {
    # mesh path 100 ms later than the audio, 20 ms jitter: within a frame
    # (and wfdec keeps every decoded frame's PTS)
    # rtpbin's default buffer-mode (slave): the steady state within 5 ms; the
    # first second settles with the jitterbuffer's skew estimate (15-36 ms
    # off on a quiet machine, up to 65 ms on a loaded one), held to the
    # ITU-R BT.1359 acceptability limit of 90 ms
    'net_lipsync' : ['run', '--seconds', '7', '--audio', '--delay', '100',
                     '--jitter', '20', '--latency', '300', '--expect-max-sync', '90',
                     '--expect-max-sync-steady', '5', '--expect-exact-pts'],
    # the audio path the slower one (the case that drifted 23-55 ms before
    # frames kept the jitterbuffer's PTS), NTP-64 rapid sync on both streams
    'net_lipsync_audio_slower' : ['run', '--seconds', '7', '--audio', '--audio-delay', '100',
                                  '--audio-jitter', '10', '--jitter', '10', '--latency', '300',
                                  '--expect-max-sync', '90', '--expect-max-sync-steady', '5',
                                  '--expect-exact-pts'],
    # both asymmetries at 300 ms and a late joiner, 10 ms jitter on both
    # paths, with the clocks in step (one host: buffer-mode=synced): every
    # onset from the first decoded frame within 5 ms
    'net_lipsync_mesh300' : ['run', '--seconds', '6', '--audio', '--delay', '300', '--jitter', '10',
                             '--audio-jitter', '10', '--latency', '500', '--buffer-mode', 'synced',
                             '--expect-max-sync', '5'],
    'net_lipsync_audio300' : ['run', '--seconds', '6', '--audio', '--audio-delay', '300',
                              '--audio-jitter', '10', '--jitter', '10', '--latency', '500',
                              '--buffer-mode', 'synced', '--expect-max-sync', '5'],
    # a receiver joining 5.5 s in (mid-GOP) on plain UDP with sender.sh's
    # defaults (I-frame + config every 30 frames): decoding within a second
    # plus the jitterbuffer's 200 ms, in sync from the first onset
    'net_lipsync_join' : ['run', '--seconds', '9', '--audio', '--join-at', '5.5', '--key-int', '30',
                          '--jitter', '10', '--audio-jitter', '10', '--buffer-mode', 'synced',
                          '--expect-max-sync', '5', '--expect-max-join', '1300'],
    # late join with PLI only (no periodic I-frames): RTT + a few frames
    'net_join_pli' : ['run', '--seconds', '8', '--join-at', '5.5', '--pli',
                      '--expect-max-join', '500', '--expect-min-decoded', '30'],
    # a 200 ms burst: PLI brings an I-frame within the burst + a few frames
    'net_keyframe_pli' : ['run', '--seconds', '4', '--drop-at', '2', '--drop-ms', '200',
                          '--pli', '--expect-max-recovery', '500'],
    'net_keyframe_periodic' : ['run', '--seconds', '4', '--drop-at', '2', '--drop-ms', '200',
                               '--key-int', '30', '--expect-max-recovery', '1200'],
    'net_fec' : ['run', '--seconds', '4', '--loss', '10', '--fec', '100',
                 '--expect-fec-recovery', '--expect-min-decoded', '60'],
    'net_srtp' : ['run', '--seconds', '3', '--srtp-key', net_key, '--expect-min-decoded', '60',
                  '--expect-min-psnr', '40'],
    'net_srtp_wrong_key' : ['run', '--seconds', '3', '--srtp-key', net_key, '--srtp-rx-key',
                            'ff' + net_key.substring(2), '--expect-max-decoded', '0'],
    # 10% loss with and without RTX at once (same seed): packets come back in
    # time and the PSNR is higher with RTX
    'net_rtx' : ['run', '--seconds', '4', '--loss', '10', '--rtx', '--key-int', '30',
                 '--latency', '300', '--expect-rtx-recovery', '--expect-min-decoded', '60'],
    'net_loss_table' : ['table', '--seconds', '3', '--losses', '10', '--seeds', '2',
                        '--parallel', '12', '--expect-min-decoded', '30'],
  }
  foreach name, args : net_tests
    test(name, wfnetlab, args : args, env : environment(net_vars), suite : ['gst', 'net'],
      timeout : 60, is_parallel : false, depends : wf_gst_plugin)
  endforeach
endif
bash = find_program('bash', required : false)
if bash.found() and is_variable('wfrtspserver') and is_variable('wfplay')
  test('net_rtsp_10_clients', bash,
    args : [meson.project_source_root() / 'pipelines' / 'rtsp.sh', '-n', '10', '-t', '4',
            '-m', '30', meson.current_build_dir() / 'net-rtsp'],
    env : environment(net_script_vars), suite : ['gst', 'net'], timeout : 60, is_parallel : false,
    depends : [wf_gst_plugin, wfrtspserver, wfplay])
endif
if bash.found() and is_variable('wfrtspserver') and is_variable('wfplay')
  test('net_rtsp_auth_bind', bash,
    args : [meson.project_source_root() / 'tests' / 'test_rtsp_server.sh'],
    env : environment(net_script_vars), suite : ['gst', 'net'], timeout : 90, is_parallel : false,
    depends : [wf_gst_plugin, wfrtspserver, wfplay])
endif
if bash.found() and is_variable('wfplay')
  test('net_loopback', bash,
    args : [meson.project_source_root() / 'pipelines' / 'loopback.sh', '-n', '90', '-l', '5',
            meson.current_build_dir() / 'net-loopback'],
    env : environment(net_script_vars), suite : ['gst', 'net'], timeout : 60, is_parallel : false,
    depends : [wf_gst_plugin, wfplay])
endif

# One route per value: a wfenc levels change sends no config; caps <-> enum
# table; WfGstInfo for coded caps (tests/gst/test_config_route.c)
if gstcheck_dep.found()
  test('config_route', executable('gst_config_route', files('test_config_route.c'),
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst')),
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-config_route.bin'}),
    suite : 'gst', timeout : 300, depends : wf_gst_plugin)
endif

# A live wftestsrc and the pipelines' tick source in
# step at the sender, started at random running times (PTS only)
if gstcheck_dep.found()
  live_sync_exe = executable('gst_live_sync', files('test_live_sync.c'),
    dependencies : gst_test_deps,
    include_directories : include_directories('../../gst'))
  test('live_sync', live_sync_exe, suite : 'gst', timeout : 300,
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-live_sync.bin'}),
    depends : wf_gst_plugin)
endif

# wfenc and wfdec output buffers come from pools and are recycled
# (tests/gst/test_wfpool.c)
if gstcheck_dep.found()
  test('wfpool', executable('gst_wfpool', files('test_wfpool.c'),
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst')),
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-wfpool.bin'}),
    suite : 'gst', timeout : 300, depends : wf_gst_plugin)
endif

# wfenc's rate control while playing: the properties as gst-inspect shows
# them, a bitrate change followed within a second, a lost step change in
# front of wfdec (tests/gst/test_wfrate_live.c)
if gstcheck_dep.found()
  test('wfrate_live', executable('gst_wfrate_live', files('test_wfrate_live.c'),
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst')),
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-wfrate_live.bin'}),
    suite : 'gst', timeout : 300, depends : wf_gst_plugin)
endif

# wfenc profile=segment through rtpwfpay ! rtpwfdepay ! wfdec: PTS of every
# frame, the error bound, EOS, latency, key units, late join, a lost basis
# (tests/gst/test_segment_gst.c)
if gstcheck_dep.found()
  test('segment_gst', executable('gst_segment_gst', files('test_segment_gst.c'),
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst')),
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-segment_gst.bin'}),
    suite : 'gst', timeout : 300, depends : wf_gst_plugin)
endif

# wfenc profile=segment with bitrate: a change while playing applies to the
# segment held, bitrate from 0 and back (tests/gst/test_segrate_live.c)
if gstcheck_dep.found()
  test('segrate_live', executable('gst_segrate_live', files('test_segrate_live.c'),
      dependencies : gst_test_deps,
      include_directories : include_directories('../../gst')),
    env : environment(gst_test_vars + wf_sanitize_vars + {
      'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-segrate_live.bin'}),
    suite : 'gst', timeout : 300, depends : wf_gst_plugin)
endif
