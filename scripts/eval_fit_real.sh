#!/usr/bin/env bash
# shellcheck disable=SC2207,SC2046,SC2016  # word splitting of seq/pkg-config output is intended
# The fitting checks on the real data in ../shared/data (results: docs/fitting-real-data.md).
#
#   scripts/eval_fit_real.sh [--quick] [OUT_DIR]
#
# 1. IMM: a --multiview model of persons 01-30 fits those persons' 180 images from the
#    detector's initial estimate with each of the 8 algorithms; share within 7.5 px point RMS
#    of the 58 ground-truth landmarks (the paper's figure 10 table). The shared data holds only
#    persons 01-30, so the unseen-person table is a 5-fold cross-validation over persons
#    (models of 24 persons, each tested on the 6 left out).
# 2. UTwente 3-camera captures (calibration2, 10 mm squares, dlib landmarks): 5 folds, fold k
#    leaves the k-th frame of every subject out of the model; the held-out frames' camera-1
#    (left) images are fitted and the 3D shapes compared in mm with the stereo triangulation
#    of the same frame (eq. 50), plus the 2D RMS against dlib's points.
# 3. Talking face (franck.mp4): an ibug68 model from the IMM persons (dlib landmarks, images
#    letterboxed to the video's 360x288 so that the model camera has the video's size) plus
#    every 100th video frame as monocular training images (dlib landmarks); the whole video
#    is tracked with ESFA; agreement with dlib on every 50th frame.
# --quick: 5 IMM persons (unseen: persons 26-30 against the same model), ESFA and ERSFA, one
#    UTwente fold, the first 300 video frames (re-encoded MJPG clip); about 2-3 minutes.
#
# Environment: BIN (tool folder, default build/bin: aam25d-build, -fit, -landmark, -calib),
# AAM25D_DATA (default ../shared/data), MAX_ITERATIONS (aam25d-fit --max-iterations; default:
# the tool's 40). Needs g++ and OpenCV's pkg-config (a small frame extractor is compiled
# into OUT_DIR) and python3 (standard library only).
# Everything runs one process at a time (2-core machine). Outputs in OUT_DIR (default
# ${TMPDIR:-/tmp}/aam25d-eval-fit-real[-quick]): summary.md (all tables), commands.txt,
# timings.tsv, logs/, and the fit outputs of every part.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
QUICK=0
usage() { sed -n '3,/^set -e/{/^set -e/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --quick) QUICK=1; shift ;;
    -h | --help) usage; exit 0 ;;
    -*) echo "unknown option $1" >&2; usage >&2; exit 2 ;;
    *) break ;;
  esac
done
[[ $# -le 1 ]] || { usage >&2; exit 2; }
SUFFIX=""
if [[ $QUICK == 1 ]]; then SUFFIX=-quick; fi
OUT=${1:-${TMPDIR:-/tmp}/aam25d-eval-fit-real$SUFFIX}
cd "$ROOT"
BIN=$(cd "${BIN:-build/bin}" && pwd)
DATA=$(cd "${AAM25D_DATA:-../shared/data}" && pwd)
PY=(python3 "$ROOT/scripts/eval_fit_summary.py")
FIT_OPTS=()  # MAX_ITERATIONS=N: aam25d-fit --max-iterations N everywhere (the tool's default is 40)
[[ -z ${MAX_ITERATIONS:-} ]] || FIT_OPTS=(--max-iterations "$MAX_ITERATIONS")
for t in aam25d-build aam25d-fit aam25d-landmark aam25d-calib; do
  [[ -x $BIN/$t ]] || { echo "no $BIN/$t (set BIN)" >&2; exit 1; }
done
for d in imm utwente-3cam talking-face; do
  [[ -d $DATA/$d ]] || { echo "no $DATA/$d (set AAM25D_DATA)" >&2; exit 1; }
done

mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
mkdir -p "$OUT/logs"
: >"$OUT/commands.txt"
printf 'part\tseconds\n' >"$OUT/timings.tsv"
SUMMARY=$OUT/summary.md
{
  echo "# aam25d fitting on real data$([[ $QUICK == 1 ]] && echo ' (quick)')"
  echo
  echo "$(date -u +%Y-%m-%dT%H:%MZ), aam25d-fit ${FIT_OPTS[*]:-with default options}, $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')), tools in $BIN (aam25d-fit built $(date -u -r "$BIN/aam25d-fit" +%Y-%m-%dT%H:%MZ)), source tree at git $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo '?')"
  echo
} >"$SUMMARY"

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
part_start() { PART_T0=$SECONDS; echo "== $1" >&2; printf '\n# --- %s\n' "$1" >>"$OUT/commands.txt"; }
part_end() {
  local dt=$((SECONDS - PART_T0))
  printf '%s\t%d\n' "$1" "$dt" >>"$OUT/timings.tsv"
  echo "   $1: ${dt} s" >&2
}
section() { printf '\n## %s\n\n' "$1" >>"$SUMMARY"; }
code() { printf '```\n%s\n```\n\n' "$*" >>"$SUMMARY"; }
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

if [[ $QUICK == 1 ]]; then
  ALGOS=(esfa ersfa)
  UT_ALGOS=(esfa ersfa)
  UT_FOLDS=(4)
  SEEN=($(persons 1 5))
else
  ALGOS=(esfa sfa enfa nfa ersfa rsfa ernfa rnfa)
  UT_ALGOS=(esfa sfa enfa nfa ersfa rsfa ernfa rnfa)
  UT_FOLDS=(0 1 2 3 4)
  SEEN=($(persons 1 30))
fi

# ------------------------------------------------------------------------------------------
# 1. IMM
part_start "imm-seen"
I=$OUT/imm
rm -rf "$I" && mkdir -p "$I"
link_persons "$I/train" "${SEEN[@]}"
run imm_build.log "$BIN/aam25d-build" --multiview "$I/train" --views 1,3,4,5 -o "$I/model.aam25d" \
  --fits "$I/fits.json" --report "$I/report.json"
args=()
for a in "${ALGOS[@]}"; do
  run "imm_fit_$a.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$I/model.aam25d" \
    --algorithm "$a" "$I/train" -o "$I/fit_$a"
  args+=("$a=$I/fit_$a")
done
if [[ $QUICK == 0 ]]; then
  # The same model from the ground-truth landmarks (PnP on them): what the detector costs.
  run imm_fit_esfa_landmarks.log "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$I/model.aam25d" \
    --init landmarks "$I/train" -o "$I/fitlm_esfa"
  args+=("esfa-from-gt-landmarks=$I/fitlm_esfa")
fi
section "1. IMM, model of persons ${SEEN[0]}-${SEEN[-1]}, tested on the same persons (all their images)"
code "$(grep -E '^multiview|^shape model|^appearance|^detector box|^mean shape' "$OUT/logs/imm_build.log")"
"${PY[@]}" imm --gt "$DATA/imm" --json "$I/summary_seen.json" \
  --title "Detector initialisation (Viola-Jones + PnP), 7.5 px threshold on the 58-point RMS:" \
  "${args[@]}" >>"$SUMMARY"
part_end "imm-seen"

part_start "imm-unseen"
args=()
if [[ $QUICK == 1 ]]; then
  link_persons "$I/unseen" $(persons 26 30)
  for a in "${ALGOS[@]}"; do
    run "imm_unseen_$a.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$I/model.aam25d" \
      --algorithm "$a" "$I/unseen" -o "$I/unseen_$a"
    args+=("$a=$I/unseen_$a")
  done
  title="Unseen persons 26-30 against the model of persons ${SEEN[0]}-${SEEN[-1]}:"
else
  declare -A dirs=()
  for f in 0 1 2 3 4; do
    test_p=($(persons $((6 * f + 1)) $((6 * f + 6))))
    train_p=()
    for p in "${SEEN[@]}"; do [[ " ${test_p[*]} " == *" $p "* ]] || train_p+=("$p"); done
    F=$I/cv$f
    link_persons "$F/train" "${train_p[@]}"
    link_persons "$F/test" "${test_p[@]}"
    run "imm_cv${f}_build.log" "$BIN/aam25d-build" --multiview "$F/train" --views 1,3,4,5 \
      -o "$F/model.aam25d"
    for a in "${ALGOS[@]}"; do
      run "imm_cv${f}_fit_$a.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$F/model.aam25d" \
        --algorithm "$a" "$F/test" -o "$F/fit_$a"
      dirs[$a]+="$F/fit_$a,"
    done
  done
  for a in "${ALGOS[@]}"; do args+=("$a=${dirs[$a]}"); done
  title="Unseen persons: 5-fold cross-validation over persons (model of 24 persons, tested on the other 6; all 180 images once):"
fi
section "1b. IMM, unseen persons"
"${PY[@]}" imm --gt "$DATA/imm" --json "$I/summary_unseen.json" --title "$title" "${args[@]}" \
  >>"$SUMMARY"
part_end "imm-unseen"

# ------------------------------------------------------------------------------------------
# 2. UTwente 3-camera captures
part_start "utwente"
U=$OUT/utwente
rm -rf "$U" && mkdir -p "$U"
SUBJECTS=(subject1 subject2 subject4)
CAMS=(left middle right)
lm_dirs=()
for s in "${SUBJECTS[@]}"; do
  for c in "${CAMS[@]}"; do
    mkdir -p "$U/lm/$s/$c"
    cp "$DATA/utwente-3cam/$s/$c/"* "$U/lm/$s/$c/"
    chmod u+w "$U/lm/$s/$c/"*
    lm_dirs+=("$U/lm/$s/$c")
  done
done
run ut_landmark.log "$BIN/aam25d-landmark" "${lm_dirs[@]}"
CAL=$DATA/utwente-3cam/calibration2
run ut_calib.log "$BIN/aam25d-calib" --cam "$CAL/left" --cam "$CAL/middle" --cam "$CAL/right" \
  --board 9x6 --square 10 -o "$U/rig.yml"
frame_of() { local n=${1##*_}; echo "${n%.*}"; }
folds=()
for k in "${UT_FOLDS[@]}"; do
  F=$U/fold$k
  stereo=()
  mkdir -p "$F/test"
  for s in "${SUBJECTS[@]}"; do
    frames=($(for f in "$U/lm/$s/left/"*.jpg; do frame_of "$f"; done | sort -n))
    held=${frames[$k]}
    for c in "${CAMS[@]}"; do
      mkdir -p "$F/train/$s/$c"
      for img in "$U/lm/$s/$c/"*.jpg; do
        n=$(frame_of "$img")
        # subject1's middle camera numbers its frames 1-4 lower than left/right: a frame within
        # 5 of the held-out one is the same moment and stays out too.
        if ((n >= held - 5 && n <= held + 5)); then
          if [[ $c == left ]]; then ln -sf "$img" "${img%.jpg}.pts" "$F/test/"; fi
          continue
        fi
        ln -sf "$img" "$F/train/$s/$c/"
        [[ -e ${img%.jpg}.pts ]] && ln -sf "${img%.jpg}.pts" "$F/train/$s/$c/"
      done
    done
    stereo+=(--stereo "$F/train/$s/left" "$F/train/$s/middle" "$F/train/$s/right")
  done
  run "ut_fold${k}_build.log" "$BIN/aam25d-build" "${stereo[@]}" --partial-frames --calib "$U/rig.yml" \
    -o "$F/model.aam25d" --report "$F/report.json"
  for a in "${UT_ALGOS[@]}"; do
    for init in detector landmarks; do
      run "ut_fold${k}_fit_${a}_$init.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$F/model.aam25d" \
        --algorithm "$a" --init "$init" "$F/test" -o "$F/fit_${a}_$init"
    done
  done
  folds+=("$F")
done
section "2. UTwente 3-camera captures (calibration2, 10 mm squares), held-out frames"
code "$(grep -E '^overall RMS' "$OUT/logs/ut_calib.log")
$(for k in "${UT_FOLDS[@]}"; do echo "fold $k: $(grep -E '^shape model|^appearance' "$OUT/logs/ut_fold${k}_build.log" | tr '\n' ' ')"; done)"
"${PY[@]}" utwente --rig "$U/rig.yml" --lm "$U/lm" --json "$U/summary.json" "${folds[@]}" >>"$SUMMARY"
part_end "utwente"

# ------------------------------------------------------------------------------------------
# 3. Talking face
part_start "talking-face-model"
T=$OUT/talking-face
rm -rf "$T" && mkdir -p "$T"
cat >"$T/vidtool.cpp" <<'EOF'
// vidtool info VIDEO | frames VIDEO DIR STEP [MAX] | clip VIDEO OUT N | letterbox IN OUT W H
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const std::string mode = argv[1];
  if (mode == "letterbox" && argc == 6) {  // scaled to fit WxH, centred, black borders
    const cv::Mat in = cv::imread(argv[2], cv::IMREAD_COLOR);
    if (in.empty()) return 1;
    const int W = std::atoi(argv[4]), H = std::atoi(argv[5]);
    const double s = std::min(double(W) / in.cols, double(H) / in.rows);
    const int w = int(std::lround(in.cols * s)), h = int(std::lround(in.rows * s));
    cv::Mat small, out;
    cv::resize(in, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::copyMakeBorder(small, out, (H - h) / 2, H - h - (H - h) / 2, (W - w) / 2,
                       W - w - (W - w) / 2, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    return cv::imwrite(argv[3], out) ? 0 : 1;
  }
  cv::VideoCapture cap(argv[2]);
  if (!cap.isOpened()) { std::fprintf(stderr, "cannot open %s\n", argv[2]); return 1; }
  cv::Mat f;
  int i = 0, written = 0;
  if (mode == "info") {
    while (cap.read(f) && !f.empty()) ++i;
    cap.open(argv[2]);
    cap.read(f);
    std::printf("%d %d %d %.3f\n", f.cols, f.rows, i, cap.get(cv::CAP_PROP_FPS));
    return 0;
  }
  if (argc < 5) return 2;
  if (mode == "frames") {  // every STEP-th frame below MAX as DIR/<stem>_NNNNNN.png
    const int step = std::atoi(argv[4]), max = argc > 5 ? std::atoi(argv[5]) : 1 << 30;
    std::string stem = argv[2];
    stem = stem.substr(stem.find_last_of('/') + 1);
    stem = stem.substr(0, stem.find_last_of('.'));
    for (; i < max && cap.read(f) && !f.empty(); ++i) {
      if (i % step) continue;
      char name[256];
      std::snprintf(name, sizeof name, "/%s_%06d.png", stem.c_str(), i);
      if (!cv::imwrite(std::string(argv[3]) + name, f)) return 1;
      ++written;
    }
  } else if (mode == "clip") {  // the first N frames, MJPG at quality 100
    const int n = std::atoi(argv[4]);
    const double fps = cap.get(cv::CAP_PROP_FPS);
    cv::VideoWriter w;
    for (; i < n && cap.read(f) && !f.empty(); ++i, ++written) {
      if (!w.isOpened()) {
        w.open(argv[3], cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps > 0 ? fps : 25, f.size());
        if (!w.isOpened()) return 1;
        w.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
      }
      w.write(f);
    }
  } else {
    return 2;
  }
  std::printf("%d frames read, %d written\n", i, written);
  return written > 0 ? 0 : 1;
}
EOF
run tf_vidtool.log g++ -O2 -o "$T/vidtool" "$T/vidtool.cpp" $(pkg-config --cflags opencv4) \
  -lopencv_videoio -lopencv_imgcodecs -lopencv_imgproc -lopencv_core
VIDEO=$DATA/talking-face/franck.mp4
read -r VW VH VN VFPS < <("$T/vidtool" info "$VIDEO")
echo "   $VIDEO: ${VW}x$VH, $VN frames, $VFPS fps" >&2
if [[ $QUICK == 1 ]]; then
  mkdir -p "$T/clip"
  run tf_clip.log "$T/vidtool" clip "$VIDEO" "$T/clip/franck.avi" 300
  VIDEO=$T/clip/franck.avi
  TF_PERSONS=("${SEEN[@]}")
else
  TF_PERSONS=($(persons 1 30))
fi
# IMM persons with dlib's 68 points (at full resolution), letterboxed to the video's size.
mkdir -p "$T/imm_full" "$T/imm_small"
for p in "${TF_PERSONS[@]}"; do cp "$DATA/imm/$p"-*.jpg "$T/imm_full/"; done
chmod u+w "$T/imm_full/"*
run tf_imm_landmark.log "$BIN/aam25d-landmark" "$T/imm_full"
for f in "$T/imm_full/"*.jpg; do
  b=$(basename "${f%.jpg}")
  "$T/vidtool" letterbox "$f" "$T/imm_small/$b.png" "$VW" "$VH"
done
run tf_letterbox.log "${PY[@]}" letterbox-pts "$T/imm_full" "$T/imm_small" 640 480 "$VW" "$VH"
# Every 100th frame of the whole video with dlib's landmarks: the person's own textures.
mkdir -p "$T/train_frames" "$T/ref_frames"
run tf_frames.log "$T/vidtool" frames "$DATA/talking-face/franck.mp4" "$T/train_frames" 100
run tf_train_landmark.log "$BIN/aam25d-landmark" "$T/train_frames"
run tf_build.log "$BIN/aam25d-build" --multiview "$T/imm_small" --views 1,3,4,5 \
  --monocular "$T/train_frames" -o "$T/franck.aam25d" --fits "$T/fits.json" --report "$T/report.json"
part_end "talking-face-model"

part_start "talking-face-track"
run tf_track.log "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$T/franck.aam25d" --algorithm esfa \
  "$VIDEO" -o "$T/track"
part_end "talking-face-track"

part_start "talking-face-dlib"
run tf_ref_frames.log "$T/vidtool" frames "$VIDEO" "$T/ref_frames" 50
run tf_ref_landmark.log "$BIN/aam25d-landmark" "$T/ref_frames"
section "3. Talking face ($(basename "$VIDEO"), ${VW}x$VH, $VFPS fps), ESFA tracking"
code "$(grep -E '^multiview|^monocular fits|^shape model|^appearance|^detector box|^mean shape' "$OUT/logs/tf_build.log")"
"${PY[@]}" video --track "$T/track/franck.json" --ref "$T/ref_frames" --train-step 100 \
  --json "$T/summary.json" >>"$SUMMARY"
part_end "talking-face-dlib"

section "Timings (s)"
{
  echo "| part | seconds |"
  echo "|---|---|"
  tail -n +2 "$OUT/timings.tsv" | awk -F'\t' '{print "| " $1 " | " $2 " |"}'
} >>"$SUMMARY"
echo "done: $SUMMARY" >&2
