#!/usr/bin/env bash
# kitti_classes.sh SPARKSIM SOURCE_DIR WORK_DIR
# `sparksim eval` treats KITTI classes as the devkit does for cars (tests/fixtures/kitti_classes):
# type names case-insensitively, a detection on a Van or on a DontCare region neither TP nor FP,
# other classes left out. With the rules KITTI AP is that of the car alone (100 % over 41
# frames); counted as false positives the two excused detections would give 33 %.
source "$(dirname "$0")/lib.sh" "$@"
fixture="$src/tests/fixtures/kitti_classes"
mkdir -p "$work/gt" "$work/det" "$work/det_car_only"
for i in $(seq -w 1 41); do
  cp "$fixture/label_2_000001.txt" "$work/gt/0000$i.txt"
  cp "$fixture/detections_000001.txt" "$work/det/0000$i.txt"
  grep '^car ' "$fixture/detections_000001.txt" > "$work/det_car_only/0000$i.txt"
done
ap() { sed -n 's/.*"kitti_bev_ap_r40": \([0-9.]*\).*/\1/p' "$1/metrics.json" | head -1; }
"$sparksim" eval --gt "$work/gt" --det "$work/det" --out "$work/eval" >/dev/null || fail "eval"
"$sparksim" eval --gt "$work/gt" --det "$work/det_car_only" --out "$work/eval_car" >/dev/null \
  || fail "eval car only"
with=$(ap "$work/eval"); alone=$(ap "$work/eval_car")
[ -n "$with" ] && [ "$with" = "$alone" ] || fail "KITTI AP $with with the excused detections, $alone without"
awk -v a="$with" 'BEGIN { exit !(a > 99.99) }' || fail "KITTI AP of the exact car is $with, not 100"
grep -q '"ground_truth": 41,' "$work/eval/metrics.json" || fail "41 cars expected (Van, others left out)"
echo "kitti classes: KITTI AP $with with Van and DontCare detections, $alone without"
