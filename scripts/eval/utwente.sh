# shellcheck shell=bash
# The UTwente 3-camera captures as experiments 4 and 8 use them (source after common.sh):
#   ut_prepare DIR    copies subject1/2/4's left/middle/right images to DIR/lm, landmarks them
#                     (aam25d-landmark: dlib, iBUG-68) and calibrates the 3-camera rig from
#                     calibration2 (9x6 corners, 10 mm squares) into DIR/rig.yml
#   ut_fold DIR K     leave-one-frame-out fold K (0-4): the K-th frame of every subject out of a
#                     --stereo model DIR/foldK/model.aam25d built from the others; the held-out
#                     frames' left images (+ .pts) in DIR/foldK/test, and all three cameras' in
#                     DIR/foldK/views/SUBJECT/{left,middle,right}, each named SUBJECT_FRAME.jpg
#                     after the left camera's frame number, so that the views pair by it
# Both log through `run` (commands.txt, logs/ut_*.log).
UT_SUBJECTS=(subject1 subject2 subject4)
UT_CAMS=(left middle right)

ut_frame_of() {
  local n=${1##*_}
  echo "${n%.*}"
}

ut_prepare() {
  local U=$1 s c
  local lm_dirs=()
  for s in "${UT_SUBJECTS[@]}"; do
    for c in "${UT_CAMS[@]}"; do
      mkdir -p "$U/lm/$s/$c"
      cp "$DATA/utwente-3cam/$s/$c/"* "$U/lm/$s/$c/"
      chmod u+w "$U/lm/$s/$c/"*
      lm_dirs+=("$U/lm/$s/$c")
    done
  done
  run ut_landmark.log "$BIN/aam25d-landmark" "${lm_dirs[@]}"
  local CAL=$DATA/utwente-3cam/calibration2
  run ut_calib.log "$BIN/aam25d-calib" --cam "$CAL/left" --cam "$CAL/middle" --cam "$CAL/right" \
    --board 9x6 --square 10 -o "$U/rig.yml"
}

ut_fold() {
  local U=$1 k=$2 s c img n held
  local F=$U/fold$k
  local stereo=()
  mkdir -p "$F/test"
  for s in "${UT_SUBJECTS[@]}"; do
    mapfile -t frames < <(for f in "$U/lm/$s/left/"*.jpg; do ut_frame_of "$f"; done | sort -n)
    held=${frames[$k]}
    for c in "${UT_CAMS[@]}"; do
      mkdir -p "$F/train/$s/$c" "$F/views/$s/$c"
      for img in "$U/lm/$s/$c/"*.jpg; do
        n=$(ut_frame_of "$img")
        # subject1's middle camera numbers its frames 1-4 lower than left/right: a frame within
        # 5 of the held-out one is the same moment and stays out too.
        if ((n >= held - 5 && n <= held + 5)); then
          if [[ $c == left ]]; then ln -sf "$img" "${img%.jpg}.pts" "$F/test/"; fi
          ln -sf "$img" "$F/views/$s/$c/${s}_$held.jpg"
          [[ ! -e ${img%.jpg}.pts ]] || ln -sf "${img%.jpg}.pts" "$F/views/$s/$c/${s}_$held.pts"
          continue
        fi
        ln -sf "$img" "$F/train/$s/$c/"
        [[ ! -e ${img%.jpg}.pts ]] || ln -sf "${img%.jpg}.pts" "$F/train/$s/$c/"
      done
    done
    stereo+=(--stereo "$F/train/$s/left" "$F/train/$s/middle" "$F/train/$s/right")
  done
  run "ut_fold${k}_build.log" "$BIN/aam25d-build" "${stereo[@]}" --partial-frames \
    --calib "$U/rig.yml" -o "$F/model.aam25d" --report "$F/report.json"
}
