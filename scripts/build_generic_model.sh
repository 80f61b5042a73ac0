#!/usr/bin/env bash
# The generic 68-point 2.5D model for faces in the wild (issue 39), from the shared data:
#   1. dlib's 68 points on the 180 IMM images (aam25d-landmark), in a scratch folder;
#   2. aam25d-build --multiview on them (30 lab persons' metric 3D shapes and their lifted
#      expressions) with --photos on the 2,012 wild68-train photographs: each photograph fitted
#      with its focal length unknown, its landmarks lifted into the PDM, its texture into the
#      appearance.
# Then fits a held-back photograph of the set with aam25d-fit's defaults and prints its NME (the
# 300-W measure) against the annotation, and dlib's.
#
#   scripts/build_generic_model.sh OUT.aam25d [SCRATCH_DIR]
#
# Environment: BIN (the tools, default build/bin), AAM25D_DATA (default ../shared/data),
# FEATURES (aam25d-build --features, default grey), PHOTOS_EVERY (use every Nth photograph,
# default 1). The model is written atomically; SCRATCH_DIR (default a temporary folder, removed
# at the end) holds the landmarks, the logs and the example fit.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[[ $# -ge 1 && $# -le 2 && $1 != -* ]] || {
  sed -n '2,/^set -e/{/^set -e/d;s/^# \{0,1\}//;p}' "$0" >&2
  exit 2
}
OUT_MODEL=$1
BIN=$(cd "${BIN:-$ROOT/build/bin}" && pwd)
DATA=$(cd "${AAM25D_DATA:-$ROOT/../shared/data}" && pwd)
FEATURES=${FEATURES:-grey}
PHOTOS_EVERY=${PHOTOS_EVERY:-1}
for t in aam25d-landmark aam25d-build aam25d-fit; do
  [[ -x $BIN/$t ]] || { echo "build_generic_model: $BIN/$t is missing (scripts/setup.sh build)" >&2; exit 1; }
done
for d in imm wild68-train; do
  [[ -d $DATA/$d ]] || { echo "build_generic_model: $DATA/$d is missing" >&2; exit 1; }
done
if [[ $# -eq 2 ]]; then
  SCRATCH=$2
  mkdir -p "$SCRATCH"
else
  SCRATCH=$(mktemp -d)
  trap 'rm -rf "$SCRATCH"' EXIT
fi
SCRATCH=$(cd "$SCRATCH" && pwd)
start=$(date +%s)

# The example photograph is held back from the training set: the first AFW one.
EXAMPLE=$(find "$DATA/wild68-train" -maxdepth 1 -name 'afw_*.pts' -printf '%f\n' | sort | head -1)
EXAMPLE=${EXAMPLE%.pts}
echo "== dlib's 68 points on the IMM images"
rm -rf "$SCRATCH/imm68" "$SCRATCH/imm68-dlib" "$SCRATCH/photos"
mkdir -p "$SCRATCH/imm68" "$SCRATCH/photos"
for f in "$DATA"/imm/*.jpg; do ln -s "$f" "$SCRATCH/imm68/"; done
"$BIN/aam25d-landmark" "$SCRATCH/imm68" -o "$SCRATCH/imm68-dlib" >"$SCRATCH/landmark.log" 2>&1
cp "$SCRATCH"/imm68-dlib/imm68/*.pts "$SCRATCH/imm68/"
i=0
for f in "$DATA"/wild68-train/*.pts; do
  stem=$(basename "$f" .pts)
  if [[ $stem != "$EXAMPLE" ]] && ((i % PHOTOS_EVERY == 0)); then
    ln -s "$DATA/wild68-train/$stem.jpg" "$f" "$SCRATCH/photos/"
  fi
  i=$((i + 1))
done
echo "== building $OUT_MODEL from 30 IMM persons and $(find "$SCRATCH/photos" -name '*.jpg' | wc -l) photographs"
"$BIN/aam25d-build" --multiview "$SCRATCH/imm68" --photos "$SCRATCH/photos" \
  --features "$FEATURES" -o "$OUT_MODEL" 2>"$SCRATCH/build.err" | tee "$SCRATCH/build.log"
echo "   (photographs left out: $(grep -c 'left out' "$SCRATCH/build.err" || true); see $SCRATCH/build.err)"
echo "== built in $(($(date +%s) - start)) s"

echo "== fitting the held-back photograph $EXAMPLE.jpg (aam25d-fit's defaults)"
rm -rf "$SCRATCH/example" && mkdir -p "$SCRATCH/example"
ln -s "$DATA/wild68-train/$EXAMPLE.jpg" "$SCRATCH/example/"
"$BIN/aam25d-fit" --model "$OUT_MODEL" "$SCRATCH/example/$EXAMPLE.jpg" -o "$SCRATCH/example-fit"
"$BIN/aam25d-landmark" "$SCRATCH/example" -o "$SCRATCH/example-dlib" >/dev/null 2>&1 || true
python3 - "$DATA/wild68-train/$EXAMPLE.pts" "$SCRATCH/example-fit/$EXAMPLE.pts" \
  "$SCRATCH/example-dlib/example/$EXAMPLE.pts" <<'PY'
import math, os, sys
def pts(path):
    text = open(path).read()
    v = [float(t) for t in text[text.index("{") + 1:text.index("}")].split()]
    return [(v[i], v[i + 1]) for i in range(0, len(v), 2)]
truth = pts(sys.argv[1])
ocular = math.dist(truth[36], truth[45])
for name, path in (("aam25d-fit", sys.argv[2]), ("dlib", sys.argv[3])):
    if not os.path.exists(path):
        print("%-10s no fit" % name)
        continue
    fit = pts(path)
    nme = sum(math.dist(a, b) for a, b in zip(fit, truth)) / len(truth) / ocular
    print("%-10s NME %.4f (mean point error %.2f px, outer eye corners %.1f px apart)"
          % (name, nme, nme * ocular, ocular))
PY
