#!/usr/bin/env bash
# Installs what is missing, configures, builds and runs the whole test suite.
#   tests/run.sh            normal build in ./build
#   tests/run.sh --asan     ASan+UBSan build in ./build-asan
# Both build with warnings as errors (WF_WERROR=false: not).
# Extra arguments after the options go to `meson test` (e.g. a test name).
# Ends with one line "N passed, N failed, N skipped" from meson's testlog.json.
set -u
top=$(cd "$(dirname "$0")/.." && pwd)
. "$top/tests/deps.sh"
wf_install_deps || { echo "could not install the build dependencies"; exit 1; }

build="${WF_BUILD_DIR:-$top/build}"
# Warnings are errors here (and so in CI); WF_WERROR=false turns that off for
# a compiler newer than the project's (a plain `meson setup` never has it).
setup_args=(-Dwerror="${WF_WERROR:-true}")
if [ "${1:-}" = "--asan" ]; then
  shift
  build="${WF_BUILD_DIR:-$top/build-asan}"
  setup_args+=(-Db_sanitize=address,undefined -Db_lundef=false)
fi
# More meson options from the environment, e.g. WF_MESON_ARGS=-Dgst=disabled.
read -r -a extra_args <<< "${WF_MESON_ARGS:-}"
setup_args+=("${extra_args[@]}")

if [ -f "$build/build.ninja" ]; then
  meson setup --reconfigure "$build" "$top" "${setup_args[@]}" >/dev/null || exit 1
else
  meson setup "$build" "$top" "${setup_args[@]}" || exit 1
fi
ninja -C "$build" || exit 1

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
meson test -C "$build" --print-errorlogs --num-processes 2 "$@"
rc=$?

python3 - "$build/meson-logs/testlog.json" <<'PY'
import json, sys
passed = failed = skipped = 0
try:
    with open(sys.argv[1]) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            r = json.loads(line).get("result")
            if r in ("OK", "EXPECTEDFAIL"):
                passed += 1
            elif r == "SKIP":
                skipped += 1
            else:
                failed += 1
except OSError:
    failed += 1
print(f"{passed} passed, {failed} failed, {skipped} skipped")
PY
exit $rc
