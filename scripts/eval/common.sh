# shellcheck shell=bash
# Shared by the experiment drivers in scripts/eval/ (source it after setting USAGE_LINES):
#   source "$(dirname "${BASH_SOURCE[0]}")/common.sh"; eval_init NAME "$@"
# Gives: QUICK (0/1), OUT (absolute output folder), BIN (tools), DATA (../shared/data),
# PYTHON (a Python 3 with matplotlib: Debian's python3-matplotlib), ROOT (the repository);
# run LOG CMD... (command to commands.txt, output to logs/LOG, stop on failure);
# part_start/part_end NAME (timings.tsv); machine_line (what the numbers ran on);
# require_tools TOOL... and require_data FOLDER... (exit 1 naming what is missing).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

eval_usage() { sed -n '2,/^set -e\|^source/{/^set -e\|^source/d;s/^# \{0,1\}//;p}' "$0"; }

# eval_init NAME ARGS...: parses [--quick] [OUT_DIR] and prepares OUT_DIR (default
# ${TMPDIR:-/tmp}/aam25d-NAME[-quick]).
eval_init() {
  local name=$1
  shift
  QUICK=0
  while [[ $# -gt 0 ]]; do
    case $1 in
      --quick) QUICK=1; shift ;;
      -h | --help) eval_usage; exit 0 ;;
      -*) echo "unknown option $1" >&2; eval_usage >&2; exit 2 ;;
      *) break ;;
    esac
  done
  [[ $# -le 1 ]] || { eval_usage >&2; exit 2; }
  local suffix=""
  [[ $QUICK == 0 ]] || suffix=-quick
  OUT=${1:-${TMPDIR:-/tmp}/aam25d-$name$suffix}
  BIN=$(cd "${BIN:-$ROOT/build/bin}" && pwd)
  DATA=$(cd "${AAM25D_DATA:-$ROOT/../shared/data}" && pwd)
  PYTHON=${PYTHON:-$(eval_find_python)}
  mkdir -p "$OUT/logs"
  OUT=$(cd "$OUT" && pwd)
  : >"$OUT/commands.txt"
  printf 'part\tseconds\n' >"$OUT/timings.tsv"
  machine_line >"$OUT/machine.txt"
}

# Debian installs matplotlib for /usr/bin/python3; a pyenv or venv python3 earlier on PATH
# does not see it.
eval_find_python() {
  local p
  for p in python3 /usr/bin/python3; do
    if command -v "$p" >/dev/null && "$p" -c 'import matplotlib' 2>/dev/null; then
      command -v "$p"
      return
    fi
  done
  echo "no python3 with matplotlib (Debian: python3-matplotlib; scripts/setup.sh installs it)" >&2
  exit 1
}

machine_line() {
  echo "$(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')), load $(cut -d' ' -f1 /proc/loadavg), tools in $BIN, git $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo '?')"
}

# run LOG CMD...: the command line goes to commands.txt, its output to logs/LOG; on failure the
# tail of the log is shown and the script stops.
run() {
  local log=$OUT/logs/$1
  shift
  printf '%q ' "$@" >>"$OUT/commands.txt"
  echo >>"$OUT/commands.txt"
  if ! "$@" >"$log" 2>&1; then
    echo "FAILED (see $log): $*" >&2
    tail -20 "$log" >&2
    exit 1
  fi
}

PART_T0=0
part_start() {
  PART_T0=$SECONDS
  echo "== $1" >&2
  printf '\n# --- %s\n' "$1" >>"$OUT/commands.txt"
}
part_end() {
  local dt=$((SECONDS - PART_T0))
  printf '%s\t%d\n' "$1" "$dt" >>"$OUT/timings.tsv"
  echo "   $1: ${dt} s" >&2
}

# require_tools TOOL...: each must be an executable in $BIN.
require_tools() {
  local t
  for t in "$@"; do
    [[ -x $BIN/$t ]] || { echo "no $BIN/$t (set BIN)" >&2; exit 1; }
  done
}

# require_data FOLDER...: each must be a folder of $DATA.
require_data() {
  local d
  for d in "$@"; do
    [[ -d $DATA/$d ]] || { echo "no $DATA/$d (set AAM25D_DATA)" >&2; exit 1; }
  done
}

persons() { seq -f '%02g' "$1" "$2"; }

# link_persons DIR NN...: the IMM images and .dat files of those persons, as symlinks.
link_persons() {
  local dir=$1 p f
  shift
  mkdir -p "$dir"
  for p in "$@"; do
    for f in "$DATA/imm/$p"-*; do ln -sf "$f" "$dir/"; done
  done
}

# is_2d_algorithm ALG: true for the algorithms that fit 2D models (aam25d-build --2d): the 2D
# AAM baselines and the combined 2D+3D AAM.
is_2d_algorithm() { [[ $1 == po2d || $1 == sic2d || $1 == po2d3d || $1 == sic2d3d ]]; }
