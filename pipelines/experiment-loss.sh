#!/usr/bin/env bash
# The loss experiment: mean PSNR of the talking head over RTP at 0, 5, 10,
# 20% Gilbert loss (b = 3) for I-frames never / every 30 / every 8 frames,
# with and without keyframe requests (PLI) and ULP FEC 100%. Each cell is
# SEEDS sessions with loss seeds 1..SEEDS, printed as mean +- sd, then the
# CSV of every session. 48 x SEEDS sessions, 8 at a time: with the defaults
# (12 s, 5 seeds) about 7 minutes on 2 cores.
# The result is also plotted (tools/plot_results.py --netlab) to
# $PLOT (default experiment-loss.png in the current folder; PLOT= for none)
# when /usr/bin/python3 (or python3) has matplotlib; otherwise the script
# says how to install it and plot the kept CSV later.
#   pipelines/experiment-loss.sh [SECONDS_PER_SESSION [SEEDS]]   (default 12 5)
set -eu -o pipefail
. "$(dirname "$0")/net-common.sh"
plot="${PLOT-experiment-loss.png}"
if [ -z "$plot" ]; then
  exec "$build/tools/wfnetlab" table --seconds "${1:-12}" --seeds "${2:-5}" --fec 100
fi
csv="${plot%.png}.csv"
rc=0
"$build/tools/wfnetlab" table --seconds "${1:-12}" --seeds "${2:-5}" --fec 100 | tee "$csv" ||
  rc=$?
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
if "$python" -c "import matplotlib" 2>/dev/null; then
  if "$python" "$top/tools/plot_results.py" --netlab "$csv" --out "$plot"; then
    echo "plot: $plot (table: $csv)" >&2
  else
    echo "no plot written ($python tools/plot_results.py --netlab $csv failed)" >&2
  fi
else
  echo "no plot: $python has no matplotlib (apt-get install python3-matplotlib, or" \
    "pip install matplotlib), then: tools/plot_results.py --netlab $csv --out $plot" >&2
fi
exit "$rc"
