#!/usr/bin/env bash
# aam25d-fit's resident memory over a whole video and over the same video K times in a row
# (default 3): sampled every second from /proc/PID/status (VmRSS). Memory must not grow with the
# frames: after the first 10 % of each run, max - min RSS stays within LIMIT_MB (default 20).
#
#   scripts/eval/long_video_memory.sh MODEL VIDEO [OUT_DIR]
#
# MODEL: a model whose camera has the video's aspect ratio (experiment 6 builds one for the
# talking-face video: OUT/talking-face/franck.aam25d). Outputs in OUT_DIR (default
# ${TMPDIR:-/tmp}/aam25d-long-video-memory): rss-1x.tsv and rss-Kx.tsv (seconds, RSS MiB),
# summary.md, the fits (fit-1x/, fit-Kx/). Environment: BIN (default build/bin), K, LIMIT_MB,
# FIT_OPTS (extra aam25d-fit options). Exits 1 when a run's spread exceeds the limit.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BIN=${BIN:-$ROOT/build/bin}
K=${K:-3}
LIMIT_MB=${LIMIT_MB:-20}
[[ $# -ge 2 ]] || { sed -n '2,13p' "$0" >&2; exit 2; }
MODEL=$1 VIDEO=$2 OUT=${3:-${TMPDIR:-/tmp}/aam25d-long-video-memory}
for f in "$MODEL" "$VIDEO" "$BIN/aam25d-fit" "$BIN/aam25d-eval-video-tool"; do
  [[ -e $f ]] || { echo "long_video_memory.sh: '$f': no such file" >&2; exit 1; }
done
mkdir -p "$OUT"
"$BIN/aam25d-eval-video-tool" repeat "$VIDEO" "$OUT/long.mp4" "$K" >&2

# One run of aam25d-fit on $1, its RSS sampled into $2; prints frames, seconds and the figures.
measure() {
  local video=$1 tsv=$2 fit_dir=$3
  rm -rf "$fit_dir"
  "$BIN/aam25d-fit" --model "$MODEL" ${FIT_OPTS:-} --quiet "$video" -o "$fit_dir" >/dev/null &
  local pid=$! t=0
  : >"$tsv"
  while kill -0 "$pid" 2>/dev/null; do
    local kb
    kb=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [[ -z $kb ]] || awk -v t="$t" -v kb="$kb" 'BEGIN { printf "%d\t%.1f\n", t, kb / 1024 }' >>"$tsv"
    sleep 1
    t=$((t + 1))
  done
  wait "$pid"
  awk -F'\t' -v limit="$LIMIT_MB" '
    { t[NR] = $1; r[NR] = $2 }
    END {
      first = int(NR / 10) + 1; lo = 1e18; hi = 0
      for (i = first; i <= NR; ++i) { if (r[i] < lo) lo = r[i]; if (r[i] > hi) hi = r[i] }
      printf "%d s, RSS at 10 %%: %.1f MiB, after it: min %.1f, max %.1f, spread %.1f MiB (limit %d), final %.1f MiB\n",
        t[NR], r[first], lo, hi, hi - lo, limit, r[NR]
      exit (hi - lo > limit) ? 1 : 0
    }' "$tsv"
}

status=0
summary=$OUT/summary.md
{
  echo "# aam25d-fit's memory on long videos"
  echo
  echo "model: $MODEL; video: $VIDEO ($("$BIN/aam25d-eval-video-tool" info "$VIDEO"))"
  echo "command: aam25d-fit --model MODEL ${FIT_OPTS:-}--quiet VIDEO -o DIR, VmRSS every second"
  echo
} >"$summary"
line=$(measure "$VIDEO" "$OUT/rss-1x.tsv" "$OUT/fit-1x") || status=1
echo "- 1x: $line" >>"$summary"
frames=$("$BIN/aam25d-eval-video-tool" info "$OUT/long.mp4" | awk '{print $3}')
line=$(measure "$OUT/long.mp4" "$OUT/rss-${K}x.tsv" "$OUT/fit-${K}x") || status=1
echo "- ${K}x ($frames frames): $line" >>"$summary"
cat "$summary"
exit $status
