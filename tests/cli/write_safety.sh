#!/usr/bin/env bash
# write_safety.sh SPARKSIM SOURCE_DIR WORK_DIR
# The write-safety model of `sparksim dataset` and `detect` (docs/datasets.md, "Safety"), under
# the faults a careless user or an unlucky cluster causes:
#  1. --force refuses a directory sparksim did not make, and a dataset holding foreign files,
#     and deletes nothing; it clears a dataset of its own;
#  2. detect never writes into its input, and --force replaces only a detect run's output;
#  3. damaged frames (truncated labels, a truncated image, a damaged journal line) are found by
#     --resume, made again, and the result is byte-identical; `dataset merge` names them;
#  4. SIGTERM and SIGINT leave no temporary file, exit 143 / 130, and resume exactly; kill -9 at
#     random points, resumed, gives the same bytes;
#  5. a full disk (a small tmpfs; a file-size limit where mounting is not allowed) ends in exit 2
#     naming a file, leaves no temporary and no torn file, and a resume after freeing space is
#     byte-identical; a labels-only run on a full disk is exit 2, not an internal error;
#  6. a second writer on the same output or shard is refused while the first runs, and so is
#     --force on a directory whose shards run;
#  7. a run killed while writing dataset.json resumes;
#  8. an output on a read-only file system (a read-only tmpfs; a directory without write
#     permission where mounting is not allowed) is exit 2 naming the path, for dataset, detect,
#     run and render.
source "$(dirname "$0")/lib.sh" "$@"

common=(--random "$src/scenarios/random_default.yaml" --asset "$src/assets/eav24/eav24.glb"
        --format yolo,kitti,coco --resolution-scale 0.2 --seed 5)

no_temporaries() { ! find "$1" -name '.tmp.*' | grep -q .; }
expect_exit() {  # expect_exit CODE LOG command...
  local code=$1 log=$2; shift 2
  "$@" >"$log" 2>&1; local rc=$?
  [ "$rc" -eq "$code" ] || { cat "$log"; fail "exit $rc, expected $code: $*"; }
}

"$sparksim" dataset "${common[@]}" --frames 24 --out "$work/straight" 2>/dev/null || fail "straight run"

# 1. --force on directories sparksim did not make.
mkdir -p "$work/thesis/chapters" && echo "years of work" >"$work/thesis/thesis.tex"
expect_exit 2 "$work/force_foreign.log" "$sparksim" dataset "${common[@]}" --frames 4 --force \
  --out "$work/thesis"
grep -q "thesis.tex" "$work/force_foreign.log" || fail "the refusal does not name what it would delete"
[ -f "$work/thesis/thesis.tex" ] && [ -d "$work/thesis/chapters" ] || fail "--force deleted a foreign file"
[ -e "$work/thesis/.sparksim" ] && fail "a refused directory was written into"
cp -r "$work/straight" "$work/with_notes" && echo "notes" >"$work/with_notes/notes.txt"
expect_exit 2 "$work/force_notes.log" "$sparksim" dataset "${common[@]}" --frames 24 --force \
  --out "$work/with_notes"
grep -q "notes.txt" "$work/force_notes.log" || fail "the refusal does not name the foreign file"
[ -f "$work/with_notes/notes.txt" ] && [ -f "$work/with_notes/manifest.json" ] ||
  fail "--force on a dataset with foreign files deleted something"
cp -r "$work/straight" "$work/forced"
"$sparksim" dataset "${common[@]}" --frames 20 --force --out "$work/forced" 2>/dev/null ||
  fail "--force on a dataset of sparksim's own"
[ -e "$work/forced/gt/000023.json" ] && fail "--force kept the old dataset's frames"
[ -e "$work/forced/gt/000019.json" ] || fail "--force made no new dataset"
echo "force: foreign directories refused, own dataset replaced"

# 2. detect: the output is never the input; --force replaces only a detect run's output.
kitti_before=$(find "$work/straight/kitti" -type f | wc -l)
expect_exit 2 "$work/detect_self.log" "$sparksim" detect --frames "$work/straight" \
  --detector oracle:paper_like --asset "$src/assets/eav24/eav24.glb" --out "$work/straight" --force
grep -q "is the input directory" "$work/detect_self.log" || fail "detect into its input: unclear refusal"
[ "$(find "$work/straight/kitti" -type f | wc -l)" -eq "$kitti_before" ] || fail "detect deleted the dataset's kitti/"
expect_exit 2 "$work/detect_parent.log" "$sparksim" detect --frames "$work/straight" \
  --detector oracle:paper_like --asset "$src/assets/eav24/eav24.glb" --out "$work" --force
grep -q "holds the input directory" "$work/detect_parent.log" || fail "detect into a parent of its input"
mkdir -p "$work/userdir/detections" "$work/userdir/kitti" && touch "$work/userdir/detections/mine.txt"
expect_exit 2 "$work/detect_foreign.log" "$sparksim" detect --frames "$work/straight" \
  --detector oracle:paper_like --asset "$src/assets/eav24/eav24.glb" --out "$work/userdir" --force
grep -q "no summary.json of a detect run" "$work/detect_foreign.log" || fail "detect --force: unclear refusal"
[ -f "$work/userdir/detections/mine.txt" ] || fail "detect --force deleted a foreign detections/"
"$sparksim" detect --frames "$work/straight" --detector oracle:paper_like --asset "$src/assets/eav24/eav24.glb" --out "$work/det" >/dev/null 2>&1 &&
  "$sparksim" detect --frames "$work/straight" --detector oracle:paper_like --asset "$src/assets/eav24/eav24.glb" --out "$work/det" --force \
    >/dev/null 2>&1 || fail "detect --force on its own output"
echo "detect: input protected"

# 3. Damaged frames.
cp -r "$work/straight" "$work/damaged"
truncate -s 100 "$work/damaged/gt/000004.json"
img=$(ls "$work"/damaged/images/*/000009.jpg)
[ -f "$img" ] || fail "no image of frame 9"
truncate -s 2000 "$img"
truncate -s 0 "$work/damaged/kitti/label_2/000013.txt"
expect_exit 0 "$work/damaged.log" "$sparksim" dataset "${common[@]}" --frames 24 --resume \
  --out "$work/damaged"
grep -q "frame 4: gt/000004.json" "$work/damaged.log" || { cat "$work/damaged.log"; fail "damaged gt not named"; }
grep -q "frame 9: images/" "$work/damaged.log" || fail "damaged image not named"
grep -q "3 of them damaged" "$work/damaged.log" || fail "not all damage found"
same_tree "$work/straight" "$work/damaged" || fail "resume after damage differs"
# A same-size change (a flipped byte) is found by the checksum.
printf 'X' | dd of="$work/damaged/gt/000002.json" bs=1 seek=10 conv=notrunc 2>/dev/null
"$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$work/damaged" 2>"$work/flip.log" ||
  fail "resume after a flipped byte"
grep -q "frame 2: gt/000002.json: its checksum" "$work/flip.log" || fail "a flipped byte went unnoticed"
same_tree "$work/straight" "$work/damaged" || fail "resume after a flipped byte differs"
# A journal line that does not check (a byte changed in it): its frame is made again, alone.
# Frame 20's line: its only record (frames 2, 4, 9 and 13 have later ones, which would win).
journal=$(find "$work/damaged/.sparksim" -name 'journal.*' ! -name '*.lock' | head -1)
grep -q '^U 20 1 ' "$journal" || fail "no journal line of frame 20"
sed -i 's/^U 20 1 /V 20 1 /' "$journal"
"$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$work/damaged" 2>"$work/journal.log" ||
  fail "resume after a damaged journal line"
grep -q ": 1 frames written" "$work/journal.log" || { cat "$work/journal.log"; fail "a damaged journal line"; }
same_tree "$work/straight" "$work/damaged" || fail "resume after a damaged journal line differs"
# Merge of shards names a damaged frame and writes no manifest.
for i in 0 1; do
  "$sparksim" dataset "${common[@]}" --frames 24 --shard $i/2 --out "$work/shards" 2>/dev/null || fail "shard $i"
done
label7=$(find "$work/shards/labels" -name 000007.txt)
[ -f "$label7" ] || fail "no YOLO label of frame 7"
truncate -s 50 "$label7"
expect_exit 2 "$work/merge_damaged.log" "$sparksim" dataset merge "$work/shards"
grep -q "frame 7: labels/" "$work/merge_damaged.log" || { cat "$work/merge_damaged.log"; fail "merge did not name the damaged frame"; }
[ -e "$work/shards/manifest.json" ] && fail "a failed merge wrote the manifest"
"$sparksim" dataset "${common[@]}" --frames 24 --shard 1/2 --resume --out "$work/shards" 2>/dev/null ||
  fail "shard resume"
"$sparksim" dataset merge "$work/shards" >/dev/null 2>&1 || fail "merge after the resume"
same_tree "$work/straight" "$work/shards" || fail "repaired shards differ"
echo "damage: found by resume and merge, repaired identically"

# 4. Signals.
for sig in TERM INT; do
  rm -rf "$work/sig"
  "$sparksim" dataset "${common[@]}" --frames 24 --out "$work/sig" 2>"$work/sig.log" &
  pid=$!
  for _ in $(seq 100); do [ -n "$(ls "$work/sig/gt" 2>/dev/null)" ] && break; sleep 0.1; done
  kill -$sig $pid
  wait $pid; rc=$?
  want=$([ $sig = TERM ] && echo 143 || echo 130)
  [ $rc -eq "$want" ] || { cat "$work/sig.log"; fail "SIG$sig: exit $rc, expected $want"; }
  no_temporaries "$work/sig" || fail "SIG$sig left temporary files"
  "$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$work/sig" 2>/dev/null || fail "resume after SIG$sig"
  same_tree "$work/straight" "$work/sig" || fail "resume after SIG$sig differs"
done
rm -rf "$work/k9"
for attempt in 1 2 3; do
  "$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$work/k9" 2>/dev/null &
  pid=$!
  sleep "0.$((RANDOM % 9 + 1))"
  kill -9 $pid 2>/dev/null
  wait $pid 2>/dev/null
done
"$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$work/k9" 2>/dev/null || fail "resume after kill -9"
same_tree "$work/straight" "$work/k9" || fail "resume after kill -9 differs"
echo "signals: no temporaries, exact resume"

# 5. A full disk.
disk="$work/disk"
mkdir -p "$disk"
if mount -t tmpfs -o size=600k tmpfs "$disk" 2>/dev/null; then
  full=(env)
  free_space() { mount -o remount,size=64m "$disk"; }
  how="a 600 KiB tmpfs"
else
  # No mount here: a file-size limit makes the first large write fail (EFBIG).
  full=(bash -c 'trap "" XFSZ; ulimit -f 20; exec "$@"' limit)
  free_space() { :; }
  how="a 20 KiB file-size limit"
fi
expect_exit 2 "$work/full.log" "${full[@]}" "$sparksim" dataset "${common[@]}" --frames 24 --out "$disk/d"
grep -q "cannot write $disk/d/" "$work/full.log" || { cat "$work/full.log"; fail "the full disk's error names no file"; }
no_temporaries "$disk/d" || fail "a full disk left temporary files"
free_space
"$sparksim" dataset "${common[@]}" --frames 24 --resume --out "$disk/d" 2>/dev/null || fail "resume after freeing space"
same_tree "$work/straight" "$disk/d" || fail "resume after a full disk differs"
rm -rf "$disk/d"
if [ "$how" = "a 600 KiB tmpfs" ]; then
  mount -o remount,size=40k "$disk"
  expect_exit 2 "$work/full_labels.log" "$sparksim" dataset "${common[@]}" --frames 400 --labels-only --out "$disk/l"
  umount "$disk"
else
  expect_exit 2 "$work/full_labels.log" bash -c 'trap "" XFSZ; ulimit -f 1; exec "$@"' limit \
    "$sparksim" dataset "${common[@]}" --frames 400 --labels-only --format coco --pack 400 --out "$disk/l"
fi
grep -q "internal error" "$work/full_labels.log" && fail "a full disk is an internal error"
echo "disk full ($how): exit 2 with the file, exact resume"

# 6. Concurrent writers.
rm -rf "$work/conc"
"$sparksim" dataset "${common[@]}" --frames 60 --shard 0/2 --out "$work/conc" 2>/dev/null &
pid=$!
for _ in $(seq 100); do [ -e "$work/conc/dataset.json" ] && break; sleep 0.1; done
expect_exit 2 "$work/conc_same.log" "$sparksim" dataset "${common[@]}" --frames 60 --shard 0/2 --out "$work/conc"
grep -q "another sparksim process" "$work/conc_same.log" || fail "the second writer's refusal is unclear"
expect_exit 2 "$work/conc_force.log" "$sparksim" dataset "${common[@]}" --frames 60 --force --out "$work/conc"
wait $pid || fail "the first writer failed while another was refused"
"$sparksim" dataset "${common[@]}" --frames 60 --shard 1/2 --out "$work/conc" 2>/dev/null || fail "shard 1/2"
"$sparksim" dataset merge "$work/conc" >/dev/null 2>&1 || fail "merge after concurrent attempts"
echo "concurrent writers: refused, the first unharmed"

# 7. Killed while writing dataset.json: only its temporary is there.
mkdir -p "$work/cfg" && echo '{"form' >"$work/cfg/.tmp.12345.dataset.json"
"$sparksim" dataset "${common[@]}" --frames 24 --out "$work/cfg" 2>/dev/null || fail "a run after a torn dataset.json"
same_tree "$work/straight" "$work/cfg" || fail "run after a torn dataset.json differs"
echo "torn dataset.json: the run starts afresh"

# 8. A read-only output.
ro="$work/ro"
mkdir -p "$ro"
if mount -t tmpfs -o size=1m,ro tmpfs "$ro" 2>/dev/null; then
  ro_how="a read-only tmpfs"
elif [ "$(id -u)" -ne 0 ]; then
  chmod a-w "$ro"
  ro_how="a directory without write permission"
else
  ro_how=""
fi
if [ -n "$ro_how" ]; then
  asset=(--asset "$src/assets/eav24/eav24.glb")
  expect_exit 2 "$work/ro_dataset.log" "$sparksim" dataset "${common[@]}" --frames 4 --out "$ro/d"
  expect_exit 2 "$work/ro_detect.log" "$sparksim" detect --frames "$work/straight" "${asset[@]}" \
    --detector oracle:exact --out "$ro/det"
  expect_exit 2 "$work/ro_run.log" "$sparksim" run "$src/scenarios/side_by_side.yaml" --labels-only \
    "${asset[@]}" --out "$ro/run"
  expect_exit 2 "$work/ro_render.log" "$sparksim" render --scene "$src/scenes/yas_marina_straight.yaml" \
    --camera "$src/assets/cameras/eav24_front_left.yaml" "${asset[@]}" --resolution-scale 0.1 \
    --out "$ro/render"
  for log in dataset detect run render; do
    grep -q "$ro/" "$work/ro_$log.log" || { cat "$work/ro_$log.log"; fail "$log on $ro_how names no path"; }
    grep -q "internal error" "$work/ro_$log.log" && fail "$log on $ro_how is an internal error"
  done
  if [ "$ro_how" = "a read-only tmpfs" ]; then umount "$ro"; else chmod u+w "$ro"; fi
  echo "read-only output ($ro_how): exit 2 naming the path"
else
  echo "read-only output: not checked (root without mount: no way to make a read-only directory)"
fi
echo "all write-safety checks passed"
