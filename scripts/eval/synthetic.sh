# shellcheck shell=bash
# Synthetic 3-camera captures with exact truth, as experiments 4 and 8 use them (source after
# common.sh):
#   syn_prepare DIR FACES TRAIN   aam25d-synth renders FACES random faces seen by 3 cameras
#                                 (0.5 px landmark noise, seed 7; DIR/captures, truth.json and
#                                 rig_truth.yml in it), links the first TRAIN faces' images and
#                                 landmark files into DIR/train/cam{1,2,3} and the others' into
#                                 DIR/test/cam{1,2,3}, and builds the --stereo model
#                                 DIR/model.aam25d against the exact rig (report: DIR/report.json)
# Logs through `run` (commands.txt, logs/syn_*.log).
syn_prepare() {
  local S=$1 faces=$2 train=$3 i c name part
  rm -rf "$S" && mkdir -p "$S"
  run syn_render.log "$BIN/aam25d-synth" -o "$S/captures" --faces "$faces" --boards 0 \
    --cameras 3 --noise 0.5 --seed 7
  for c in cam1 cam2 cam3; do mkdir -p "$S/train/$c" "$S/test/$c"; done
  for ((i = 0; i < faces; i++)); do
    name=$(printf 'face_%03d' "$i")
    part=test
    ((i >= train)) || part=train
    for c in cam1 cam2 cam3; do ln -sf "$S/captures/faces/$c/$name".{png,pts} "$S/$part/$c/"; done
  done
  run syn_build.log "$BIN/aam25d-build" --stereo "$S/train/cam1" "$S/train/cam2" \
    "$S/train/cam3" --calib "$S/captures/rig_truth.yml" -o "$S/model.aam25d" \
    --report "$S/report.json"
}
