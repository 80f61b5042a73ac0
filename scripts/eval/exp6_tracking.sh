#!/usr/bin/env bash
# Experiment 6: tracking the talking-face video (the paper's section 6.5 and figure 13).
#
#   scripts/eval/exp6_tracking.sh [--quick] [OUT_DIR]
#
# Model: an ibug68 model whose 3D shapes come from the IMM persons (dlib's 68 points on the
# full-resolution images, images and points letterboxed to the video's 360x288 so that the model
# camera has the video's size, --multiview), plus every 100th video frame as --monocular training
# images with dlib's points: the person's own textures, as the paper adds a few annotated TF
# frames to each model. The whole video is then tracked by every algorithm in ALGOS
# (aam25d-fit on the video: each frame starts from the previous one, re-detected when a fit
# fails). Reference: dlib's 68 points on every 50th frame (quick: 25th), an independent detector, NOT ground
# truth; the multiples of 100 are the model's own training frames and are reported apart.
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp6-tracking[-quick]): frames.csv (one row
# per frame and algorithm), summary.md, exp6-*.png, commands.txt, timings.tsv, machine.txt,
# logs/.
# --quick: 5 IMM persons (focal fixed at 3200 px), the first 300 frames (re-encoded MJPG clip),
#    ESFA only; asserts bounds
#    (QUICK_BOUNDS below) and exits 1 when one is violated.
# Environment: BIN (default build/bin: aam25d-build, -fit, -landmark, -eval-video-tool),
# AAM25D_DATA (default ../shared/data), MAX_ITERATIONS (aam25d-fit --max-iterations),
# FIT_OPTIONS (more aam25d-fit options for the tracks, space-separated, e.g. "--tracking-prior
# 300"), ALGOS (space-separated, overrides the list below).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp6-tracking "$@"
PY=("$PYTHON" "$ROOT/scripts/eval/exp6_tracking.py")
FIT_OPTS=()
[[ -z ${MAX_ITERATIONS:-} ]] || FIT_OPTS=(--max-iterations "$MAX_ITERATIONS")
if [[ -n ${FIT_OPTIONS:-} ]]; then
  read -r -a EXTRA_FIT_OPTS <<<"$FIT_OPTIONS"
  FIT_OPTS+=("${EXTRA_FIT_OPTS[@]}")
fi
VT=$BIN/aam25d-eval-video-tool
require_tools aam25d-build aam25d-fit aam25d-landmark aam25d-eval-video-tool
require_data imm talking-face

ALGOS_GIVEN=${ALGOS:+1}
TRAIN_STEP=100  # every 100th frame is a training image of the model
REF_STEP=50     # dlib's reference on every 50th frame (quick: 25th)
if [[ $QUICK == 1 ]]; then
  ALGOS=(${ALGOS:-esfa})
  TF_PERSONS=($(persons 1 5))
  MAX_FRAMES=300
  # 5 persons leave the bundle adjustment's focal length unconstrained (20551 px, the mean face
  # 28 m away, which aam25d-build refuses as degenerate): fix it near what 30 persons give.
  MV_OPTS=(--focal 3200)
  REF_STEP=25  # 12 reference frames, 9 of them not training frames
  # Bounds asserted in quick mode, with a margin on what was measured (299/300 tracked, 2.94 px
  # mean vs dlib, 21-39 ms median per frame at load 7; docs/results/exp6-tracking.md).
  QUICK_BOUNDS=(--min-tracked 0.95 --max-mean-rms 6.0 --max-median-ms 250)
else
  # The 2.5D algorithms of figure 13 (the robust ones are not in the paper's figure). The 2D
  # baselines po2d and sic2d are added below when aam25d-build can build a 2D model.
  ALGOS=(${ALGOS:-esfa sfa enfa nfa})
  TF_PERSONS=($(persons 1 30))
  MAX_FRAMES=0
  MV_OPTS=()
  QUICK_BOUNDS=()
fi

# ------------------------------------------------------------------------------------------
part_start model
T=$OUT/talking-face
rm -rf "$T" && mkdir -p "$T"
VIDEO=$DATA/talking-face/franck.mp4
read -r VW VH VN VFPS < <("$VT" info "$VIDEO")
echo "   $VIDEO: ${VW}x$VH, $VN frames, $VFPS fps" >&2
if ((MAX_FRAMES > 0)); then
  mkdir -p "$T/clip"
  run clip.log "$VT" clip "$VIDEO" "$T/clip/franck.avi" "$MAX_FRAMES"
  VIDEO=$T/clip/franck.avi
fi
# IMM persons with dlib's 68 points (at full resolution), letterboxed to the video's size.
mkdir -p "$T/imm_full" "$T/imm_small"
for p in "${TF_PERSONS[@]}"; do cp "$DATA/imm/$p"-*.jpg "$T/imm_full/"; done
chmod u+w "$T/imm_full/"*
run imm_landmark.log "$BIN/aam25d-landmark" "$T/imm_full"
for f in "$T/imm_full/"*.jpg; do
  b=$(basename "${f%.jpg}")
  "$VT" letterbox "$f" "$T/imm_small/$b.png" "$VW" "$VH"
done
run letterbox.log "${PY[@]}" letterbox-pts "$T/imm_full" "$T/imm_small" 640 480 "$VW" "$VH"
# Every 100th frame of the whole video with dlib's landmarks: the person's own textures.
run train_frames.log "$VT" frames "$DATA/talking-face/franck.mp4" "$T/train_frames" "$TRAIN_STEP"
run train_landmark.log "$BIN/aam25d-landmark" "$T/train_frames"
run build.log "$BIN/aam25d-build" --multiview "$T/imm_small" --views 1,3,4,5 "${MV_OPTS[@]}" \
  --monocular "$T/train_frames" -o "$T/franck.aam25d" --report "$T/report.json"
part_end model

# ------------------------------------------------------------------------------------------
# 2D baselines (po2d, sic2d). >>> The 2D model is built and fitted HERE, once aam25d-build has
# --2d (another engineer's work: `aam25d-build --2d DIR [--2d DIR...] -o face2d.aam25d`, a 2D AAM
# from annotated images, fitted by `aam25d-fit --model face2d.aam25d --algorithm po2d|sic2d`
# with the same JSON output). Same training images as the 2.5D model: the letterboxed IMM
# images and the every-100th video frames, with dlib's points.
MODEL_2D=""
# The help text is read whole first: grep -q would close the pipe early and, under pipefail, a
# SIGPIPE of the tool would read as "no --2d".
build_help=$("$BIN/aam25d-build" --help 2>&1 || true)
if grep -q -- '--2d' <<<"$build_help"; then
  part_start model-2d
  # --nrsfm: the 3D shapes of the combined 2D+3D AAM (po2d3d, sic2d3d) from the same shapes.
  run build_2d.log "$BIN/aam25d-build" --2d "$T/imm_small" --2d "$T/train_frames" --nrsfm \
    -o "$T/face2d.aam25d"
  MODEL_2D=$T/face2d.aam25d
  if [[ $QUICK == 0 && -z ${ALGOS_GIVEN:-} ]]; then ALGOS+=(po2d sic2d po2d3d sic2d3d); fi
  part_end model-2d
else
  echo "   aam25d-build has no --2d: the 2D baselines po2d/sic2d are skipped" >&2
fi
# <<< 2D baselines

# ------------------------------------------------------------------------------------------
tracks=()
TIME_CMD=()
[[ ! -x /usr/bin/time ]] || TIME_CMD=(/usr/bin/time -f 'cpu_seconds %U %S')
for a in "${ALGOS[@]}"; do
  part_start "track-$a"
  model=$T/franck.aam25d
  if is_2d_algorithm "$a"; then
    [[ -n $MODEL_2D ]] || { echo "$a needs a 2D model: aam25d-build has no --2d" >&2; exit 1; }
    model=$MODEL_2D
  fi
  # /usr/bin/time: the CPU time per frame, which (unlike the wall time aam25d-fit records per
  # frame) does not grow with the load of a shared machine.
  run "track_$a.log" "${TIME_CMD[@]}" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$model" \
    --algorithm "$a" "$VIDEO" -o "$T/track_$a"
  tracks+=("$a=$T/track_$a/$(basename "${VIDEO%.*}").json")
  part_end "track-$a"
done

# ------------------------------------------------------------------------------------------
part_start reference-and-report
run ref_frames.log "$VT" frames "$VIDEO" "$T/ref_frames" "$REF_STEP"
run ref_landmark.log "$BIN/aam25d-landmark" "$T/ref_frames"
{
  echo "video: $(basename "$VIDEO"), ${VW}x$VH, $VFPS fps, $VN frames in franck.mp4$( ((MAX_FRAMES > 0)) && echo ", the first $MAX_FRAMES tracked")"
  grep -E '^multiview|^monocular fits|^shape model|^appearance|detector box:|^mean shape' \
    "$OUT/logs/build.log" || true
} >"$OUT/model.txt"
rc=0
"${PY[@]}" report --out "$OUT" --quick "$QUICK" --ref "$T/ref_frames" --train-step "$TRAIN_STEP" \
  --model "$OUT/model.txt" --machine "$OUT/machine.txt" --timings "$OUT/timings.tsv" \
  --logs "$OUT/logs" \
  "${QUICK_BOUNDS[@]}" "${tracks[@]}" >"$OUT/logs/report.log" || rc=$?
part_end reference-and-report
echo "done: $OUT/summary.md ($SECONDS s)" >&2
exit $rc
