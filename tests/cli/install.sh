#!/usr/bin/env bash
# install.sh SPARKSIM SOURCE_DIR WORK_DIR CMAKE BUILD_DIR [PYTHON PYTHON_DIR]
# `CMAKE --install BUILD_DIR` into a prefix, the prefix moved to another path, and the installed
# binary run from an unrelated directory on the installed data with its defaults (the car, the
# plot script, model check's scenario) found beside it: a sweep with its plots and a scenario
# (labels only) give the build tree's results, and a missing file given by hand still exits 2
# naming it. With PYTHON (the module is built),
# the module installed in PREFIX/PYTHON_DIR imports from the moved prefix and makes a frame
# with its default camera and car. The logs stay in WORK_DIR.
source "$(dirname "$0")/lib.sh" "$@"
built=$(readlink -f "$sparksim")  # the build tree's binary, for the reference results
src=$(readlink -f "$src")
work=$(readlink -f "$work")
cmake=$4
build=$5
python=${6:-}
python_dir=${7:-}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/sparksim_install.XXXXXX") || fail "mktemp"
trap 'rm -rf "$tmp"' EXIT
unset SPARKSIM_DATA_DIR

"$cmake" --install "$build" --prefix "$tmp/prefix" >"$work/install.log" 2>&1 ||
  fail "cmake --install (see $work/install.log)"
mv "$tmp/prefix" "$tmp/moved" || fail "mv"
prefix=$tmp/moved
data=$prefix/share/sparksim
for f in bin/sparksim share/sparksim/assets/eav24/eav24.glb \
  share/sparksim/assets/cameras/eav24_front_left.yaml share/sparksim/assets/models/spark_tiny.onnx \
  share/sparksim/assets/models/spark_tiny.yaml share/sparksim/assets/models/spark_tiny.md \
  share/sparksim/assets/models/spark_tiny.metrics.json share/sparksim/detector/presets/paper_like.yaml \
  share/sparksim/scenes/yas_marina_straight.yaml share/sparksim/scenarios/sweep_range_heading.yaml \
  share/sparksim/scenarios/sensor_study/random_still.yaml share/sparksim/tools/plot_sweep.py \
  share/sparksim/tools/plot_coverage.py; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done
/usr/bin/python3 -c 'import matplotlib' 2>/dev/null ||
  fail "the plots need /usr/bin/python3 with matplotlib (python3-matplotlib, in DEVELOPERS.md)"

mkdir "$tmp/elsewhere" && cd "$tmp/elsewhere" || fail "cd"
sparksim=$prefix/bin/sparksim

# The sweep: the build tree's sweep.csv (its binary on the source tree's files) and the four
# plots of tools/plot_sweep.py.
"$sparksim" sweep "$data/scenarios/sweep_range_heading.yaml" --quiet --out sweep \
  >"$work/sweep.txt" 2>&1 || fail "sweep (see $work/sweep.txt)"
"$built" sweep "$src/scenarios/sweep_range_heading.yaml" --asset "$src/assets/eav24/eav24.glb" \
  --no-plots --quiet --out "$work/sweep_built" >/dev/null 2>&1 || fail "the build tree's sweep"
cmp sweep/sweep.csv "$work/sweep_built/sweep.csv" || fail "sweep.csv differs from the build tree's"
for plot in error_vs_range yaw_vs_heading heatmap_range_heading detection_rate; do
  [ -s "sweep/plots/$plot.png" ] || fail "no plot $plot.png (see $work/sweep.txt)"
done

# A scenario, labels only: it passes, with the build tree's report (less the latencies).
"$sparksim" run "$data/scenarios/approach_120m.yaml" --labels-only --quiet --out run \
  >"$work/run.txt" 2>&1 || fail "run (see $work/run.txt)"
grep -q '=> passed' "$work/run.txt" || fail "the scenario did not pass"
"$built" run "$src/scenarios/approach_120m.yaml" --asset "$src/assets/eav24/eav24.glb" \
  --labels-only --quiet --out "$work/run_built" >/dev/null 2>&1 || fail "the build tree's run"
timeless() { grep -v '_ms\|_us' "$1" | sed 's/[0-9.]* + [0-9.]* |$/|/'; }
for f in report.json report.md; do
  diff <(timeless "run/$f") <(timeless "$work/run_built/$f") || fail "run/$f differs from the build tree's"
done

# The shipped network and its sidecar checked on the default frame: frame 0 of the installed
# scenarios/network_near.yaml.
"$sparksim" model check "$data/assets/models/spark_tiny.onnx" >"$work/model_check.txt" 2>&1 ||
  fail "model check (see $work/model_check.txt)"
grep -q "frame 0 of $data/scenarios/network_near.yaml" "$work/model_check.txt" ||
  fail "model check did not render the installed scenarios/network_near.yaml"

# A file given by hand that exists nowhere: exit 2, the message naming it as given.
"$sparksim" run "$data/scenarios/approach_120m.yaml" --asset assets/eav24/missing.glb \
  --labels-only --out missing >"$work/missing.txt" 2>&1
code=$?
[ $code -eq 2 ] || fail "a missing --asset exits $code, not 2"
grep -q 'assets/eav24/missing.glb' "$work/missing.txt" || fail "the error does not name the file"

if [ -n "$python" ]; then
  PYTHONPATH="$prefix/$python_dir" PYTHONDONTWRITEBYTECODE=1 "$python" - "$prefix" "$data" \
    <<'EOF' >"$work/python.txt" 2>&1 || fail "the installed module (see $work/python.txt)"
import sys

import sparksim

prefix, data = sys.argv[1:]
assert sparksim.__file__.startswith(prefix + "/"), sparksim.__file__
# The default camera and car, found beside the module: the frame made with them named.
scene = data + "/scenes/yas_marina_straight.yaml"
common = dict(ego={"s": 100}, cars=["s=115.6,d=1.5"], resolution_scale=0.25)
f = sparksim.Frames(scene=scene, **common).frame(0)
named = sparksim.Frames(scene=scene, camera=data + "/assets/cameras/eav24_front_left.yaml",
                        asset=data + "/assets/eav24/eav24.glb", **common).frame(0)
assert f.rgb.shape == (270, 480, 3), f.rgb.shape
assert f.labels["cars"][0]["num_visible"] >= 4, f.labels["cars"]
assert f.labels_json == named.labels_json and (f.rgb == named.rgb).all()
print("frame with the default camera and car from", sparksim.__file__)
EOF
fi
echo "installed and moved: sweep and plots, run, model check${python:+, the Python module}"
