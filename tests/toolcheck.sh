# Sourced by the tool tests (tests/test_*_tool.sh, test_wfloss*.sh):
#   . "$(dirname "$0")/toolcheck.sh"; need_tools wfcodec wfloss
# gives $build, the tools' paths ($wfcodec, ...), a scratch $tmp removed on
# exit, fail() to count a failed check, column() to read a CSV column and
# finish to exit 0, or 1 when a check failed.
build=${WF_BUILD_DIR:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

# Sets $NAME to build/tools/NAME for each NAME, or skips the test (77).
need_tools() {
  for t in "$@"; do
    if [ ! -x "$build/tools/$t" ]; then
      echo "$t not built in $build" >&2
      exit 77
    fi
    eval "$t=\$build/tools/\$t"
  done
}

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# Prints column $2 of the CSV rows of file $1 that match the awk condition $3
# (columns by header name, e.g. 'c["key_int"] == 8').
column() {
  awk -F, -v want="$2" '
    NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { for (k in h) c[k] = $h[k]; if ('"${3:-1}"') print $h[want] }' "$1"
}

finish() {
  [ "$failures" -eq 0 ] || { echo "$failures check(s) failed" >&2; exit 1; }
  exit 0
}
