#!/usr/bin/env bash
# wfrtspserver binds where it says and asks for a login when told to:
# - with --user/--password, rtspsrc with the right user-id/user-pw decodes
#   frames, a wrong password and no credentials get 401 Unauthorized;
# - every UDP socket of the server (its media: RTP and RTCP of both
#   streams) is bound to 127.0.0.1, none to 0.0.0.0 or [::] (before: the
#   media sockets were on both wildcards although it said 127.0.0.1);
# - --address refuses wildcards and --user without --password.
# Exit 0 pass, 1 fail, 77 skip.
set -u
build=${WF_BUILD_DIR:-build}
server=$build/tools/wfrtspserver
play=$build/tools/wfplay
if [ ! -x "$server" ] || [ ! -x "$play" ] || ! command -v ss >/dev/null; then
  echo "wfrtspserver, wfplay or ss missing" >&2
  exit 77
fi
export GST_PLUGIN_PATH="$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
tmp=$(mktemp -d)
spid=
trap '[ -n "$spid" ] && kill "$spid" 2>/dev/null; rm -rf "$tmp"' EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# client NAME USER PASSWORD: plays 3 s; exit status of wfplay
client() {
  local creds=()
  [ -n "$2" ] && creds=(user-id="$2" user-pw="$3")
  "$play" --timeout 3 --eos-on m --eos-on a -- \
    rtspsrc location="$url" latency=200 "${creds[@]}" name=s \
    s. ! application/x-rtp,media=application ! rtpwfdepay ! wfdec ! \
      wfsink name=m location="$tmp/$1.pc2" \
    s. ! application/x-rtp,media=audio ! rtpopusdepay ! opusdec ! fakesink name=a \
    >"$tmp/$1.log" 2>&1
}

frames() {
  od -A n -t d4 -j 28 -N 4 "$tmp/$1.pc2" 2>/dev/null | tr -d ' '
}

for bad in "--address 0.0.0.0" "--address ::" "--address 224.1.1.1" "--user wf" \
           "--password x" "--user a:b --password x"; do
  # shellcheck disable=SC2086
  "$server" $bad --seconds 1 >/dev/null 2>&1
  [ $? -eq 2 ] || fail "wfrtspserver $bad was not refused"
done

fifo="$tmp/url"
mkfifo "$fifo"
"$server" --address 127.0.0.1 --user wf --password 's3cret pass' --seconds 60 >"$fifo" &
spid=$!
read -r url <"$fifo"
case "$url" in rtsp://127.0.0.1:*/wireframe) ;; *) fail "URL $url" ;; esac

# the right login, and the server's sockets while it streams
client good wf 's3cret pass' &
cpid=$!
: >"$tmp/sockets"
while kill -0 "$cpid" 2>/dev/null; do
  ss -Huanp 2>/dev/null | grep "pid=$spid," >>"$tmp/sockets"
  sleep 0.2
done
wait "$cpid" || fail "client with the right password: $(tail -2 "$tmp/good.log")"
n=$(frames good)
[ "${n:-0}" -ge 10 ] || fail "client with the right password decoded ${n:-0} frames"
udp=$(awk '{print $4}' "$tmp/sockets" | sort -u)
count=$(printf '%s\n' "$udp" | grep -c . || true)
[ "$count" -ge 4 ] || fail "saw $count UDP sockets of the server, expected RTP+RTCP of 2 streams"
wild=$(printf '%s\n' "$udp" | grep -v '^127\.0\.0\.1:' || true)
[ -z "$wild" ] || fail "UDP sockets not on 127.0.0.1: $wild"
echo "server UDP sockets: $(echo $udp)"

client wrong wf 'wrong' && fail "a wrong password was let in"
grep -q "Unauthorized" "$tmp/wrong.log" || fail "wrong password: no 401 ($(tail -1 "$tmp/wrong.log"))"
[ "$(frames wrong)" = "" ] || [ "$(frames wrong)" = 0 ] || fail "a wrong password got frames"
client anon "" "" && fail "no credentials were let in"
grep -q "Unauthorized" "$tmp/anon.log" || fail "no credentials: no 401"

kill "$spid" 2>/dev/null
wait "$spid" 2>/dev/null
spid=
echo "good: $n frames; wrong and anonymous: 401"
[ "$failures" -eq 0 ]
