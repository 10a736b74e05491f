#!/usr/bin/env bash
# annotation.sh SPARKSIM SOURCE_DIR WORK_DIR
# Annotation noise on the evaluation (`detect --annotation`): a known answer, the labels boxes
# displaced 0.2 m along every car (a 20 ms LiDAR offset at 10 m/s) give the exact oracle ATE
# 0.200 m and AOE 0 with every AP at 100 %; the shipped `paper` preset lowers the APs and names
# itself in the reports; `exact` writes what no flag writes; a bad annotation file is an error
# naming the file, the line and the key (exit 2) and leaves no metrics behind.
source "$(dirname "$0")/lib.sh" "$@"
asset="$src/assets/eav24/eav24.glb"
"$sparksim" dataset --random "$src/scenarios/random_paper_testset.yaml" --frames 60 --seed 4 \
  --labels-only --asset "$asset" --out "$work/frames" --force >/dev/null 2>&1 || fail "dataset"
field() { sed -n "s/.*\"$2\": \([0-9.e-]*\).*/\1/p" "$1/metrics.json" | head -1; }
detector=oracle:exact
detect() {  # detect NAME ARGS...: $detector with --eval and the >= 4 policy
  local name=$1
  shift
  "$sparksim" detect --frames "$work/frames" --detector "$detector" --eval --force -q \
    --asset "$asset" --gt-min-visible 4 --out "$work/$name" "$@" >"$work/$name.txt" 2>&1
}
cat >"$work/offset.yaml" <<'YAML'
annotation:
  name: offset_20ms
  time_offset_bias_ms: 20
  relative_speed_mean_mps: 10
YAML
detect offset --annotation "$work/offset.yaml" || fail "detect --annotation offset.yaml"
ate=$(field "$work/offset" ate_m); aoe=$(field "$work/offset" aoe_rad)
kitti=$(field "$work/offset" kitti_bev_ap_r40); nus=$(field "$work/offset" nuscenes_ap)
awk -v a="$ate" 'BEGIN { exit !(a > 0.1999 && a < 0.2001) }' || fail "ATE $ate m, not 0.200"
awk -v a="$aoe" 'BEGIN { exit !(a < 1e-9) }' || fail "AOE $aoe rad, not 0"
awk -v a="$kitti" -v b="$nus" 'BEGIN { exit !(a > 99.999 && b > 99.999) }' ||
  fail "KITTI $kitti / nuScenes $nus % with a 0.2 m shift, not 100"
grep -q 'the labels annotated as `offset_20ms`' "$work/offset/metrics.md" ||
  fail "metrics.md does not name the annotation"

# The `paper` preset, keypoints ranked by box height (with one score for all, the devkit's ATE
# is one detection's error): the ATE it was fitted to (0.165 m on 1,000 frames) within the
# spread of 60 frames, and misses at 0.5 m.
printf 'name: ground_truth\nscore_half_height_px: 100\n' >"$work/ground_truth.yaml"
detector="oracle:$work/ground_truth.yaml" detect paper --annotation paper ||
  fail "detect --annotation paper"
ate=$(field "$work/paper" ate_m); nus=$(field "$work/paper" nuscenes_ap)
awk -v a="$ate" -v b="$nus" 'BEGIN { exit !(a > 0.12 && a < 0.22 && b < 99.0) }' ||
  fail "paper annotation: ATE $ate m, nuScenes $nus %"
grep -q '"annotation": "paper"' "$work/paper/summary.json" || fail "summary.json does not name it"

detect none || fail "detect without --annotation"
detect exact --annotation exact || fail "detect --annotation exact"
# Timings aside (metrics.json, summary.json), the same files.
for f in metrics.json summary.json; do
  diff <(grep -v '_ms\|_us' "$work/none/$f") <(grep -v '_ms\|_us' "$work/exact/$f") >/dev/null ||
    fail "--annotation exact: $f differs from no flag"
done
diff -r -x metrics.json -x summary.json "$work/none" "$work/exact" >/dev/null ||
  fail "--annotation exact differs from no flag"

printf 'annotation:\n  pixel_sigma_px: 0.1\n  yaw_sigma: 0.001\n' >"$work/bad.yaml"
detect bad --annotation "$work/bad.yaml"
[ $? -eq 2 ] || fail "unknown key: exit code not 2"
grep -q "bad.yaml:3.*yaw_sigma" "$work/bad.txt" || fail "unknown key: $(cat "$work/bad.txt")"
[ ! -e "$work/bad" ] || fail "an annotation error left output behind"
printf 'annotation:\n  pixel_sigma_px: -0.1\n' >"$work/negative.yaml"
detect negative --annotation "$work/negative.yaml"
[ $? -eq 2 ] || fail "negative sigma: exit code not 2"
grep -q "negative.yaml:2.*pixel_sigma_px.*>= 0" "$work/negative.txt" ||
  fail "negative sigma: $(cat "$work/negative.txt")"
echo "annotation: a 0.2 m offset scores ATE 0.200 m; paper preset ATE $ate m, nuScenes $nus %"
