# Fuzz target for the core's untrusted-input readers (models, frames) and an
# encoder round trip. `meson test` replays the committed corpus through a
# plain main; with clang (and option fuzz not disabled) the libFuzzer binaries
# are built too:  ./tests/fuzz/fuzz_decode -max_total_time=600 CORPUS_DIR
# (and fuzz_rtp with corpus-rtp)
# fuzz_gen_corpus regenerates the seed corpus (not built by default).
fuzz_dir = meson.current_source_dir()

fuzz_replay = executable('fuzz_replay', 'fuzz_decode.c', 'replay.c',
  dependencies : wfcore_dep)
test('fuzz_replay', fuzz_replay, args : [fuzz_dir / 'corpus'],
  env : test_env, suite : 'core', timeout : 120)

executable('fuzz_gen_corpus', 'gen_corpus.c', dependencies : wfcore_dep,
  build_by_default : false)
# The generated frame-sequence seeds must still decode (not stale).
fuzz_seeds = ['frames-2', 'frames-256', 'frames-65536-key3', 'frames-adaptive-lost',
  'frames-fixed-lost', 'frames-sliced-128', 'frames-sliced-adaptive-lost',
  'frames-predictive-256', 'frames-predictive-65536-key3-lost', 'frames-predictive-sliced',
  'frames-lowdelay-256', 'frames-lowdelay-65536-key3-lost', 'frames-lowdelay-sliced',
  'segment-4', 'segment-4-key1-lost', 'segment-5-delta-lost']
fuzz_seedcheck = executable('fuzz_seedcheck', 'seedcheck.c', dependencies : wfcore_dep)
fuzz_seed_files = []
foreach seed : fuzz_seeds
  fuzz_seed_files += files('corpus' / seed)
endforeach
test('fuzz_seeds_valid', fuzz_seedcheck, args : fuzz_seed_files,
  env : test_env, suite : 'core', timeout : 60)

# Second target: the RTP payload format core (headers, empty runs, fragment,
# config and slice reassembly), seeds in corpus-rtp (fuzz_gen_rtp_corpus).
fuzz_rtp_replay = executable('fuzz_rtp_replay', 'fuzz_rtp.c', 'replay.c',
  dependencies : wfcore_dep)
test('fuzz_rtp_replay', fuzz_rtp_replay, args : [fuzz_dir / 'corpus-rtp'],
  env : test_env, suite : 'core', timeout : 120)
executable('fuzz_gen_rtp_corpus', 'gen_rtp_corpus.c', dependencies : wfcore_dep,
  build_by_default : false)

fuzz_opt = get_option('fuzz')
if fuzz_opt.enabled() and cc.get_id() != 'clang'
  error('option fuzz=enabled needs clang as the C compiler (CC=clang)')
endif
if cc.get_id() == 'clang' and not fuzz_opt.disabled()
  # The core is compiled into the target so that libFuzzer's coverage
  # instrumentation and ASan/UBSan see it.
  fuzz_flags = ['-fsanitize=fuzzer,address,undefined', '-fno-sanitize-recover=undefined']
  executable('fuzz_decode', 'fuzz_decode.c', wfcore_sources,
    include_directories : wfcore_inc,
    dependencies : libm,
    c_args : fuzz_flags,
    link_args : fuzz_flags)
  executable('fuzz_rtp', 'fuzz_rtp.c', wfcore_sources,
    include_directories : wfcore_inc,
    dependencies : libm,
    c_args : fuzz_flags,
    link_args : fuzz_flags)
endif
