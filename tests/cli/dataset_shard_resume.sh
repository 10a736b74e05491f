#!/usr/bin/env bash
# dataset_shard_resume.sh SPARKSIM SOURCE_DIR WORK_DIR
# End-to-end checks of `sparksim dataset` (issue: sharded and resumable datasets):
#  1. shards 0/2 and 1/2 into one directory, merged, are byte-identical to the unsharded run;
#  2. a run killed with SIGKILL mid-way and resumed is byte-identical to an uninterrupted run,
#     and the killed run left no torn file under a final name;
#  3. a non-empty output directory is refused without --resume or --force.
source "$(dirname "$0")/lib.sh" "$@"

common=(--random "$src/scenarios/random_default.yaml" --asset "$src/assets/eav24/eav24.glb"
        --format yolo,kitti,coco --resolution-scale 0.2)

# 1. Shards.
"$sparksim" dataset "${common[@]}" --seed 11 --frames 10 --overlay --out "$work/full" || fail "unsharded run"
"$sparksim" dataset "${common[@]}" --seed 11 --frames 10 --overlay --shard 0/2 --out "$work/sharded" \
  || fail "shard 0/2"
[ -e "$work/sharded/manifest.json" ] && fail "a shard wrote the manifest"
"$sparksim" dataset merge "$work/sharded" >/dev/null 2>&1 && fail "merge of an incomplete run passed"
"$sparksim" dataset "${common[@]}" --seed 11 --frames 10 --overlay --shard 1/2 --out "$work/sharded" \
  || fail "shard 1/2"
"$sparksim" dataset merge "$work/sharded" || fail "merge"
same_tree "$work/full" "$work/sharded" || fail "sharded + merged differs from the unsharded run"
n=$(find "$work/full" -type f | wc -l)
[ "$n" -gt 60 ] || fail "only $n files in the dataset"
echo "shards: $n files identical"

# 2. Kill and resume.
"$sparksim" dataset "${common[@]}" --seed 11 --frames 48 --out "$work/straight" || fail "uninterrupted run"
"$sparksim" dataset "${common[@]}" --seed 11 --frames 48 --out "$work/killed" &
pid=$!
for _ in $(seq 1 400); do
  done_frames=$(ls "$work/killed/gt" 2>/dev/null | grep -c '^[0-9]*\.json$')
  [ "$done_frames" -ge 6 ] && break
  sleep 0.02
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[ -e "$work/killed/manifest.json" ] && fail "the run finished before it was killed"
done_frames=$(ls "$work/killed/gt" | grep -c '^[0-9]*\.json$')
[ "$done_frames" -lt 48 ] || fail "all frames done before the kill"
# No torn file under a final name: every file the killed run left (temporaries aside) is
# byte-identical to the uninterrupted run's.
while IFS= read -r f; do
  cmp -s "$f" "$work/straight/${f#"$work/killed/"}" || fail "torn or different file $f"
done < <(find "$work/killed" -type f ! -name '.tmp.*' ! -path '*/.sparksim/*')
"$sparksim" dataset "${common[@]}" --seed 11 --frames 48 --out "$work/killed" >/dev/null 2>&1 \
  && fail "a non-empty output directory was accepted without --resume or --force"
"$sparksim" dataset "${common[@]}" --seed 11 --frames 48 --out "$work/killed" --resume 2>&1 | tee "$work/resume.log" \
  || fail "resume"
grep -q "already complete" "$work/resume.log" || fail "resume redid every frame"
same_tree "$work/straight" "$work/killed" || fail "killed + resumed differs from the uninterrupted run"
[ -z "$(find "$work/killed" -name '.tmp.*')" ] || fail "temporary files left after resume"
echo "resume: killed after $done_frames of 48 frames, resumed run identical"

# 3. Another configuration in the same directory is refused, naming the differing key.
out=$("$sparksim" dataset "${common[@]}" --seed 12 --frames 48 --out "$work/killed" --resume 2>&1)
[ $? -eq 2 ] || fail "another seed on --resume: expected exit 2"
echo "$out" | grep -q "dataset.json.*seed" || fail "message does not name dataset.json and seed: $out"
echo "PASS"
