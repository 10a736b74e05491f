#!/usr/bin/env bash
# gt_policy.sh SPARKSIM SOURCE_DIR WORK_DIR
# The ground-truth policy: the exact oracle (exact keypoints and visibility -> SQPnP) on 60
# random labels-only frames scores 100 % nuScenes AP when only the cars with at least 4 visible
# keypoints count (the others DontCare), and less with every car in view (the cars it cannot
# lift are misses); both reports name their policy.
source "$(dirname "$0")/lib.sh" "$@"
"$sparksim" dataset --random "$src/scenarios/random_default.yaml" --frames 60 --seed 4 \
  --labels-only --asset "$src/assets/eav24/eav24.glb" --out "$work/frames" --force >/dev/null \
  2>&1 || fail "dataset"
field() { sed -n "s/.*\"$2\": \([0-9.]*\).*/\1/p" "$1/metrics.json" | head -1; }
for policy in 0 4; do
  "$sparksim" detect --frames "$work/frames" --detector oracle:exact --eval --force \
    --asset "$src/assets/eav24/eav24.glb" --gt-min-visible $policy --out "$work/detect_$policy" > "$work/detect_$policy.txt" 2>&1 \
    || fail "detect --gt-min-visible $policy"
done
all=$(field "$work/detect_0" nuscenes_ap); four=$(field "$work/detect_4" nuscenes_ap)
awk -v a="$four" 'BEGIN { exit !(a > 99.999) }' || fail "nuScenes AP $four with the >= 4 policy, not 100"
awk -v a="$all" 'BEGIN { exit !(a < 99.0) }' || fail "nuScenes AP $all with every car: expected misses"
grep -q '"ground_truth_policy": "all cars in view"' "$work/detect_0/metrics.json" ||
  fail "metrics.json does not name the policy"
grep -q 'cars with at least 4 visible keypoints (the others DontCare)' "$work/detect_4/metrics.md" ||
  fail "metrics.md does not name the policy"
grep -q 'ground truth: cars with at least 4' "$work/detect_4.txt" || fail "stdout does not name the policy"
echo "ground-truth policy: nuScenes AP $all with every car in view, $four with >= 4 visible"
