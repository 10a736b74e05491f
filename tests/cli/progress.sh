#!/usr/bin/env bash
# progress.sh SPARKSIM SOURCE_DIR WORK_DIR
# The progress line of long commands (sparksim/core/progress.h), on stderr only:
#  1. on a terminal (a pty made by script(1)) `sparksim dataset` redraws one line in place
#     ("\r" ... "\e[K") with the rate and the ETA, at most a few times a second, and ends it
#     with a newline; stdout stays clean;
#  2. with stderr a file there is no "\r" and no escape, only the closing line (and with
#     SPARKSIM_PROGRESS_EVERY the periodic ones); a resumed run counts its frames as resumed;
#  3. --quiet (and SPARKSIM_PROGRESS=off) leave no progress, only the summary;
#  4. the datasets made under a terminal, a file and --quiet are byte-identical;
#  5. render --frames, run, detect and sweep show theirs (run's report on stdout stays clean);
#  6. a bad SPARKSIM_PROGRESS is bad input (exit 2, naming the variable).
source "$(dirname "$0")/lib.sh" "$@"
command -v script >/dev/null || fail "script(1) (util-linux) is needed for the terminal checks"
asset=(--asset "$src/assets/eav24/eav24.glb")
# Small images, so that the run lasts long enough for a few redraws on a fast machine too.
n=300
dataset=(dataset --random "$src/scenarios/random_default.yaml" "${asset[@]}" --format yolo,kitti
         --resolution-scale 0.1 --edge-spp 1 --seed 5 --frames $n)
cr=$'\r'
esc=$'\e'

# on_tty LOG COMMAND...: runs COMMAND with stderr on a pseudo-terminal, its stdout into
# LOG.stdout; what the terminal showed goes into LOG (the pty turns "\n" into "\r\n").
on_tty() {
  local log=$1; shift
  local command
  command="$(printf '%q ' "$@") >$(printf '%q' "$log.stdout")"
  script -qec "$command" /dev/null >"$log" </dev/null
}
# count PATTERN FILE: occurrences of an extended regex (lines may hold several).
count() { grep -aoE -- "$1" "$2" | wc -l; }

# 1. A terminal.
start=$(date +%s.%N)
on_tty "$work/tty.log" "$sparksim" "${dataset[@]}" --out "$work/tty" || fail "dataset on a pty"
elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
[ -s "$work/tty.stdout" ] && fail "dataset wrote to stdout: $(head -c 300 "$work/tty.stdout")"
grep -aq "${cr}dataset 0/$n frames 0%, 0s elapsed${esc}\[K" "$work/tty.log" \
  || fail "no progress line at the start: $(head -c 300 "$work/tty.log" | od -c | head)"
running=$(count "${cr}dataset [0-9]+/$n frames [0-9]+%, [0-9.]+ frames/s, [0-9ms]+ elapsed, ETA [0-9ms]+${esc}\[K" "$work/tty.log")
[ "$running" -ge 1 ] || fail "no redrawn line with a rate and an ETA (the run took $elapsed s)"
grep -aqE "${cr}dataset $n/$n frames in [0-9ms]+, [0-9.]+ frames/s${esc}\[K${cr}\$" "$work/tty.log" \
  || fail "the closing line is not redrawn in place and ended: $(tail -c 300 "$work/tty.log" | od -c)"
# At most four redraws a second (one at the start, one at the end), not one a frame.
redraws=$(count "${cr}dataset " "$work/tty.log")
limit=$(awk -v t="$elapsed" 'BEGIN { printf "%d", 4 * t + 3 }')
[ "$redraws" -le "$limit" ] || fail "$redraws redraws in $elapsed s (at most $limit)"
[ "$redraws" -lt $((n / 4)) ] || fail "$redraws redraws for $n frames: not throttled"
# The summary follows on a line of its own.
grep -aqE "^dataset $work/tty: $n frames written" "$work/tty.log" || fail "summary line"
echo "terminal: $redraws redraws ($running with a rate and an ETA) in $elapsed s"

# 2. A file: plain lines only.
"$sparksim" "${dataset[@]}" --out "$work/file" 2>"$work/file.err" | cat >"$work/file.stdout" \
  || fail "dataset with stderr to a file"
[ -s "$work/file.stdout" ] && fail "dataset wrote to stdout"
grep -q "$cr" "$work/file.err" && fail "a carriage return in a log: $(od -c "$work/file.err" | head)"
grep -q "$esc" "$work/file.err" && fail "an escape sequence in a log"
grep -qE "^dataset $n/$n frames in [0-9ms]+, [0-9.]+ frames/s\$" "$work/file.err" \
  || fail "no closing line: $(cat "$work/file.err")"
[ "$(wc -l <"$work/file.err")" -eq 2 ] || fail "more than the closing line and the summary: $(cat "$work/file.err")"
SPARKSIM_PROGRESS_EVERY=0.2 "$sparksim" "${dataset[@]}" --out "$work/every" 2>"$work/every.err" \
  || fail "dataset with SPARKSIM_PROGRESS_EVERY"
grep -q "$cr" "$work/every.err" && fail "a carriage return in a log"
periodic=$(grep -cE "^dataset [0-9]+/$n frames [0-9]+%, [0-9.]+ frames/s, [0-9ms]+ elapsed, ETA [0-9ms]+\$" "$work/every.err")
[ "$periodic" -ge 1 ] || fail "no periodic line every 0.2 s: $(cat "$work/every.err")"
# A resumed run counts what it finds complete apart: no rate, nothing made.
"$sparksim" "${dataset[@]}" --resume --out "$work/file" 2>"$work/resume.err" || fail "--resume"
grep -qE "^dataset $n/$n frames \($n resumed\) in [0-9]+s\$" "$work/resume.err" \
  || fail "resume: $(cat "$work/resume.err")"
echo "file: the closing line alone; $periodic periodic lines at SPARKSIM_PROGRESS_EVERY=0.2"

# 3. --quiet, SPARKSIM_PROGRESS=off.
on_tty "$work/quiet.log" "$sparksim" "${dataset[@]}" --quiet --out "$work/quiet" || fail "--quiet"
grep -aq "frames/s" "$work/quiet.log" && fail "--quiet showed progress: $(head -c 300 "$work/quiet.log")"
grep -aq "$esc" "$work/quiet.log" && fail "--quiet drew on the terminal"
grep -aqE "^dataset $work/quiet: $n frames written" "$work/quiet.log" || fail "--quiet lost the summary"
SPARKSIM_PROGRESS=off "$sparksim" "${dataset[@]}" --force --out "$work/quiet" 2>"$work/off.err" \
  || fail "SPARKSIM_PROGRESS=off"
[ "$(wc -l <"$work/off.err")" -eq 1 ] || fail "SPARKSIM_PROGRESS=off: $(cat "$work/off.err")"

# 4. The same files whatever the display.
same_tree "$work/tty" "$work/file" || fail "the terminal's dataset differs from the file's"
same_tree "$work/tty" "$work/quiet" || fail "the terminal's dataset differs from --quiet's"
echo "outputs identical under a terminal, a file and --quiet"

# 5. The other commands.
on_tty "$work/render.log" "$sparksim" render --scenario "$src/scenarios/approach_120m.yaml" \
  "${asset[@]}" --frames 0:3 --resolution-scale 0.1 --edge-spp 1 --out "$work/render" \
  || fail "render --frames on a pty"
grep -aq "${cr}render 0/3 frames 0%" "$work/render.log" || fail "render: no progress line"
grep -aq "${cr}${esc}\[Kframe 2: " "$work/render.log" || fail "render: the frame's line is not above the progress line"
grep -aqE "${cr}render 3/3 frames in " "$work/render.log" || fail "render: no closing line"
"$sparksim" render --scenario "$src/scenarios/approach_120m.yaml" "${asset[@]}" --frame 0 \
  --resolution-scale 0.1 --edge-spp 1 --out "$work/render1" 2>"$work/render1.err" || fail "render --frame"
grep -q "render " "$work/render1.err" && fail "a single --frame shows progress: $(cat "$work/render1.err")"

on_tty "$work/run.log" "$sparksim" run "$src/scenarios/approach_120m.yaml" --labels-only \
  "${asset[@]}" --out "$work/run" || fail "run on a pty"
grep -aq "${cr}run approach_120m: dataset " "$work/run.log" || fail "run: no frames progress"
grep -aqE "${cr}run approach_120m: detect [0-9]+/[0-9]+ frames in " "$work/run.log" \
  || fail "run: no detect progress"
grep -q "=> passed" "$work/run.log.stdout" || fail "run: the report is not on stdout"
grep -q "$cr\|$esc\|frames/s" "$work/run.log.stdout" && fail "run: progress on stdout"

"$sparksim" detect --frames "$work/file" "${asset[@]}" --out "$work/detect" 2>"$work/detect.err" \
  || fail "detect"
grep -qE "^detect $n/$n frames in " "$work/detect.err" || fail "detect: $(cat "$work/detect.err")"

cat >"$work/sweep.yaml" <<EOF
scene: $src/scenes/yas_marina_straight.yaml
camera: $src/assets/cameras/eav24_front_left.yaml
range_m: [10, 30]
heading_deg: [0, 90, 180]
repeats: 1
EOF
"$sparksim" sweep "$work/sweep.yaml" "${asset[@]}" --no-plots --out "$work/sweep" \
  2>"$work/sweep.err" || fail "sweep"
grep -qE "^sweep 6/6 frames in " "$work/sweep.err" || fail "sweep: $(cat "$work/sweep.err")"
"$sparksim" sweep "$work/sweep.yaml" "${asset[@]}" --no-plots --quiet --out "$work/sweep_quiet" \
  2>"$work/sweep_quiet.err" || fail "sweep --quiet"
grep -q "frames in" "$work/sweep_quiet.err" && fail "sweep --quiet: $(cat "$work/sweep_quiet.err")"
cmp -s "$work/sweep/sweep.csv" "$work/sweep_quiet/sweep.csv" || fail "sweep.csv differs with --quiet"
echo "render --frames, run, detect, sweep: progress on stderr"

# 6. Bad input.
out=$(SPARKSIM_PROGRESS=tty "$sparksim" "${dataset[@]}" --out "$work/bad" 2>&1)
[ $? -eq 2 ] || fail "SPARKSIM_PROGRESS=tty: expected exit 2"
echo "$out" | grep -q "SPARKSIM_PROGRESS.*'tty'" || fail "message: $out"
echo "PASS"
