#!/usr/bin/env bash
# detect_cli.sh SPARKSIM SOURCE_DIR WORK_DIR
# End-to-end checks of `sparksim detect`:
#  1. the oracle on a labels-only dataset: detections and KITTI files for every frame,
#     byte-identical for 1 and 2 threads;
#  2. an earlier run's detections are refused without --force;
#  3. bad input exits 2 naming the culprit: an unknown preset, an oracle YAML with an unknown
#     key (file:line:key), a missing model, the ONNX detector on frames without images;
#  4. the ONNX detector runs on rendered frames (the test fixture model, and stock Ultralytics
#     exports with nothing but their metadata).
source "$(dirname "$0")/lib.sh" "$@"
asset=(--asset "$src/assets/eav24/eav24.glb")

"$sparksim" dataset --random "$src/scenarios/random_default.yaml" "${asset[@]}" --frames 40 \
  --seed 3 --format yolo,kitti --labels-only --out "$work/ds" 2>/dev/null || fail "dataset"

# 1. Determinism over thread counts.
for t in 1 2; do
  "$sparksim" detect --frames "$work/ds" "${asset[@]}" --detector oracle:paper_like --threads $t \
    --out "$work/det$t" 2>/dev/null || fail "detect --threads $t"
done
[ "$(ls "$work/det1/detections" | wc -l)" -eq 40 ] || fail "expected 40 detection files"
[ "$(ls "$work/det1/kitti" | wc -l)" -eq 40 ] || fail "expected 40 KITTI files"
diff -r "$work/det1/detections" "$work/det2/detections" >/dev/null || fail "detections differ with threads"
diff -r "$work/det1/kitti" "$work/det2/kitti" >/dev/null || fail "KITTI files differ with threads"
grep -q '"detector": "oracle:paper_like"' "$work/det1/summary.json" || fail "summary"
awk 'NF != 16 { exit 1 }' "$work"/det1/kitti/*.txt || fail "KITTI detection lines need 16 columns"

# 2. Refusal and --force.
"$sparksim" detect --frames "$work/ds" "${asset[@]}" --out "$work/det1" >/dev/null 2>&1 \
  && fail "an earlier run's detections were overwritten without --force"
"$sparksim" detect --frames "$work/ds" "${asset[@]}" --out "$work/det1" --force 2>/dev/null \
  || fail "--force"
grep -q '"detector": "oracle:exact"' "$work/det1/summary.json" || fail "--force did not replace"

# 3. Bad input: exit 2 and a message naming the culprit.
expect2() {  # PATTERN COMMAND...
  local pattern=$1; shift
  local out; out=$("$@" 2>&1); local code=$?
  [ $code -eq 2 ] || fail "expected exit 2, got $code: $* -> $out"
  printf '%s' "$out" | grep -Eq -- "$pattern" || fail "message of $* lacks /$pattern/: $out"
}
expect2 "unknown oracle preset 'paper'" "$sparksim" detect --frames "$work/ds" "${asset[@]}" \
  --detector oracle:paper --out "$work/bad"
printf 'name: mine\npixel_sigma: 1.0\n' > "$work/mine.yaml"
expect2 "mine.yaml:2: key 'pixel_sigma'" "$sparksim" detect --frames "$work/ds" "${asset[@]}" \
  --detector "oracle:$work/mine.yaml" --out "$work/bad"
expect2 "/nonexistent/m.onnx" "$sparksim" detect --frames "$work/ds" "${asset[@]}" \
  --detector onnx:/nonexistent/m.onnx --out "$work/bad"
expect2 "needs the frame's image" "$sparksim" detect --frames "$work/ds" "${asset[@]}" \
  --detector "onnx:$src/tests/fixtures/onnx/yolo_pose_fixture.onnx" --out "$work/bad"
expect2 "no frames" "$sparksim" detect --frames "$work/det1" "${asset[@]}" --out "$work/bad"
expect2 "--pnp" "$sparksim" detect --frames "$work/ds" "${asset[@]}" --pnp p3p --out "$work/bad"
expect2 "--subset" "$sparksim" detect --frames "$work/ds" "${asset[@]}" --subset hood \
  --out "$work/bad"

# 4. The network on rendered images.
"$sparksim" render --scenario "$src/scenarios/approach_120m.yaml" "${asset[@]}" --frames 0:2 \
  --resolution-scale 0.25 --out "$work/frames" 2>/dev/null || fail "render"
"$sparksim" detect --frames "$work/frames" "${asset[@]}" \
  --detector "onnx:$src/tests/fixtures/onnx/yolo_pose_fixture.onnx" --out "$work/onnx" 2>/dev/null \
  || fail "detect with the ONNX fixture"
[ -s "$work/onnx/detections/000000.json" ] && [ -e "$work/onnx/kitti/000001.txt" ] \
  || fail "ONNX detections missing"
grep -q '"detector": "onnx:' "$work/onnx/detections/000000.json" || fail "ONNX detector name"
# Stock Ultralytics exports (tests/fixtures/ultralytics/) run unchanged, no flags: the input
# size, classes and keypoints come from their metadata (a 960 and a 384x640 model on 480x270
# frames); keypoints2d/ has every 2D detection, detections/ only those PnP lifted. (The
# fixtures' weights are random, their scores calibrated on full-size frames: a lower threshold
# gives these small frames detections to write.)
for m in yolo11t_pose_960 yolov8t_pose_384x640_opset12; do
  "$sparksim" detect --frames "$work/frames" "${asset[@]}" --confidence 0.1 \
    --detector "onnx:$src/tests/fixtures/ultralytics/$m.onnx" --out "$work/$m" 2>/dev/null \
    || fail "detect with the stock export $m"
  [ -s "$work/$m/keypoints2d/000000.json" ] || fail "$m: keypoints2d missing"
  raw=$(grep -c '"score"' "$work/$m/keypoints2d/000000.json")
  lifted=$(grep -c '"score"' "$work/$m/detections/000000.json")
  [ "$raw" -ge 1 ] && [ "$raw" -ge "$lifted" ] || fail "$m: $raw 2D and $lifted 3D detections"
done
expect2 "key '--class'.*no class 'truck'.*0 'car'" "$sparksim" detect --frames "$work/frames" \
  "${asset[@]}" --detector "onnx:$src/tests/fixtures/ultralytics/yolov8t_pose_640.onnx" \
  --class truck --out "$work/badclass"
expect2 "fixed at 960 x 960.*640 x 640" "$sparksim" detect --frames "$work/frames" "${asset[@]}" \
  --detector "onnx:$src/tests/fixtures/ultralytics/yolov8t_pose_960.onnx" --input-size 640 \
  --out "$work/badsize"
# A model with another keypoint count fails at its first output: bad input, not a crash.
expect2 "17 keypoints" "$sparksim" detect --frames "$work/frames" "${asset[@]}" \
  --detector "onnx:$src/tests/fixtures/onnx/yolo_pose_17kp.onnx" --out "$work/bad17"
# 5. `sparksim eval` on the KITTI files: exact keypoints are exact (ATE 0), detections without
#    scores are refused.
"$sparksim" detect --frames "$work/ds" "${asset[@]}" --detector oracle:exact --out "$work/exact" \
  2>/dev/null || fail "detect exact"
out=$("$sparksim" eval --gt "$work/ds/kitti/label_2" --det "$work/exact/kitti" --out "$work/eval") \
  || fail "eval"
printf '%s' "$out" | grep -q "ATE 0.000 m, AOE 0.0000 rad" || fail "exact keypoints not exact: $out"
grep -q '"kitti_bev_ap_r40"' "$work/eval/metrics.json" || fail "metrics.json"
mkdir -p "$work/noscore" && cp "$work/ds/kitti/label_2/000001.txt" "$work/noscore/"
[ -s "$work/noscore/000001.txt" ] || cp "$(ls "$work"/ds/kitti/label_2/*.txt | head -1)" "$work/noscore/000001.txt"
expect2 "score" "$sparksim" eval --gt "$work/ds/kitti/label_2" --det "$work/noscore" --out "$work/bad"
# A detection with a negative dimension names file, line and column; a detection file without
# a ground-truth frame is refused by name.
mkdir -p "$work/negdim" "$work/orphan"
printf 'Car 0 0 0 1 2 3 4 1.1 1.9 5.2 1 1.5 20 0 0.9\nCar 0 0 0 1 2 3 4 1.1 1.9 -5.2 1 1.5 20 0 0.9\n' \
  >"$work/negdim/000001.txt"
expect2 "000001.txt:2: key 'l'.*negative" "$sparksim" eval --gt "$work/ds/kitti/label_2" \
  --det "$work/negdim" --out "$work/bad"
cp "$work/negdim/000001.txt" "$work/orphan/frame_999999.txt"
expect2 "no ground-truth frame.*frame_999999.txt" "$sparksim" eval \
  --gt "$work/ds/kitti/label_2" --det "$work/orphan" --out "$work/bad"
[ ! -e "$work/bad/metrics.json" ] || fail "eval left metrics after bad input"
# 6. `detect --eval` scores as `eval` on the files it wrote: the ground truth of both is the
#    dataset's rectified KITTI camera (kitti/gt, cropped here), so every figure agrees.
"$sparksim" dataset --random "$src/scenarios/random_default.yaml" "${asset[@]}" --frames 60 \
  --seed 3 --format kitti --kitti-crop --labels-only --out "$work/ds_crop" 2>/dev/null \
  || fail "dataset --kitti-crop"
"$sparksim" detect --frames "$work/ds_crop" "${asset[@]}" --detector oracle:paper_like --eval \
  --out "$work/det_crop" >/dev/null 2>&1 || fail "detect --eval"
"$sparksim" eval --gt "$work/ds_crop/kitti/label_2" --det "$work/det_crop/kitti" \
  --out "$work/eval_crop" >/dev/null || fail "eval of detect's files"
aps() {  # the KITTI APs (overall, easy, moderate, hard) and nuScenes AP, 3 decimals
  tr -d ' \n' <"$1/metrics.json" | sed 's/"bins".*//' |
    grep -o '"\(kitti_bev_ap_r40\|kitti_bev_ap_r40_easy_moderate_hard\|nuscenes_ap\)":[^a-z"]*' |
    sed 's/\([0-9]\.[0-9]\{3\}\)[0-9]*/\1/g'
}
[ "$(aps "$work/det_crop")" = "$(aps "$work/eval_crop")" ] ||
  fail "detect --eval and eval disagree: $(aps "$work/det_crop" | tr '\n' ' ') vs $(aps "$work/eval_crop" | tr '\n' ' ')"
echo "detect: all checks passed"
