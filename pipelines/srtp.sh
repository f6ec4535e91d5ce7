#!/usr/bin/env bash
# SRTP: srtpenc after the sender's rtpbin (RTP and RTCP), srtpdec before the
# receiver's (its key handed out on request-key), AES-128-ICM + HMAC-SHA1-80.
# Then a receiver with the wrong key: it must decode nothing and not crash.
#   pipelines/srtp.sh [SECONDS]
set -eu
. "$(dirname "$0")/net-common.sh"
seconds=${1:-4}
key=000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d
bad=ff0102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d
echo "== the right key"
"$build/tools/wfnetlab" run --seconds "$seconds" --srtp-key $key --expect-min-decoded 60
echo "== the wrong key"
"$build/tools/wfnetlab" run --seconds "$seconds" --srtp-key $key --srtp-rx-key $bad --expect-max-decoded 0
