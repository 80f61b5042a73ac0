#!/usr/bin/env bash
# The main job on the embedded default: synthetic 3-camera captures of 30 random faces
# -> aam25d-calib -> aam25d-build -> aam25d-inspect -> comparison with the ground truth
# -> aam25d-fit of camera 1's images from the default start (dlib, else Viola-Jones; ESFA), with
# overlays -> the fits against the exact truth (aam25d-check-synthetic --fits).
# Usage: scripts/demo.sh [OUT_DIR]   (default: out/demo)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/demo}
bash scripts/setup.sh build
BIN=build/bin
rm -rf "$OUT" && mkdir -p "$OUT"

echo "== rendering synthetic captures into $OUT/captures"
"$BIN/aam25d-synth" -o "$OUT/captures" --faces 30 --cameras 3 --noise 0.5 --seed 7
echo "== calibrating the rig from the rendered chessboards"
"$BIN/aam25d-calib" --cam "$OUT/captures/calib/cam1" --cam "$OUT/captures/calib/cam2" \
  --cam "$OUT/captures/calib/cam3" --board 9x6 --square 25 -o "$OUT/rig.yml"
echo "== building the 3D shape model"
"$BIN/aam25d-build" --stereo "$OUT/captures/faces/cam1" "$OUT/captures/faces/cam2" \
  "$OUT/captures/faces/cam3" --calib "$OUT/rig.yml" -o "$OUT/face.aam25d"
echo "== inspecting the model"
"$BIN/aam25d-inspect" "$OUT/face.aam25d"
echo "== comparing with the ground truth"
"$BIN/aam25d-check-synthetic" --truth "$OUT/captures/truth.json" --model "$OUT/face.aam25d"
echo "== fitting the model to camera 1's images (dlib or Viola-Jones + PnP start, ESFA, MAP priors)"
"$BIN/aam25d-fit" --model "$OUT/face.aam25d" "$OUT/captures/faces/cam1" -o "$OUT/fits" --overlay
"$BIN/aam25d-check-synthetic" --truth "$OUT/captures/truth.json" --fits "$OUT/fits"
echo "== done: fits, 3D shapes and overlays in $OUT/fits"
