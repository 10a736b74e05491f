#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ from the shipped scenes, camera and car:
#   tools/make_docs_images.sh [build/sim/sparksim]
# Scenes and close-ups are 960x540 JPEGs rendered through the default camera (its image
# size and intrinsics halved); the labelled frames are the overlays of the same renders.
set -euo pipefail
cd "$(dirname "$0")/.."
S=${1:-build/sim/sparksim}
OUT=docs/images
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$OUT"
render() {  # name, then render arguments
  local name=$1
  shift
  "$S" render --resolution-scale 0.5 --format jpg --jpeg-quality 85 --out "$TMP/$name" "$@" 2>/dev/null
}
# The three scenes, cars at several ranges and headings.
render yas --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=115.6,d=1.5 \
  --car s=145.6,d=-2,yaw_deg=25,livery=blue --car s=210.6,d=-3.5,yaw_deg=-10,livery=yellow
render oval --scene scenes/banked_oval.yaml --ego s=520 --car s=535,d=2 \
  --car s=560,d=-3,livery=blue --car s=600,d=1,livery=yellow --car s=640,d=-1,livery=green
render esses --scene scenes/esses.yaml --ego s=150,d=-2 --car s=200 \
  --car s=245,d=1,livery=blue --car s=300,livery=yellow
for n in yas oval esses; do cp "$TMP/$n/rgb.jpg" "$OUT/scene_$n.jpg"; done
# Close-ups of the car: the camera's own view of a car 7 m ahead.
render front --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=108.2,yaw_deg=180
render rear --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=108.2
render side --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=108.2,d=0.2,yaw_deg=90
render threequarter --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=107.8,yaw_deg=145
for n in front rear side threequarter; do cp "$TMP/$n/rgb.jpg" "$OUT/car_$n.jpg"; done
# Labelled frames for three hard cases: a car train (mutual occlusion), a car behind the inside
# wall of the esses, and a car alongside, half out of the image.
render train --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=112,d=0.8 \
  --car s=121,d=-0.3,livery=blue --car s=131,d=0.5,livery=yellow
render wall --scene scenes/esses.yaml --ego s=150,d=-2 --car s=200 --car s=245,d=1,livery=blue
render alongside --scene scenes/yas_marina_straight.yaml --ego s=100 --car s=103.5,d=4,yaw_deg=8
for n in train wall alongside; do cp "$TMP/$n/overlay.jpg" "$OUT/labels_$n.jpg"; done
# The first frame of every shipped scenario, and a dataset frame with its labels drawn.
for scenario in scenarios/*.yaml; do
  name=$(basename "$scenario" .yaml)
  case "$name" in random*|*sweep*|ablation) continue ;; esac  # not scenarios
  render "scenario_$name" --scenario "$scenario" --frame 0
  cp "$TMP/scenario_$name/overlay.jpg" "$OUT/scenario_$name.jpg"
done
"$S" dataset --random scenarios/random_default.yaml --frames 4 --seed 3 --format yolo \
  --overlay --resolution-scale 0.5 --jpeg-quality 85 --out "$TMP/dataset" 2>/dev/null
cp "$(ls "$TMP"/dataset/overlays/*/000002.jpg)" "$OUT/dataset_overlay.jpg"
# The shipped keypoint network on two frames of the rendered test set of docs/results.md
# (random_default, seed 2026): frame 17 (cars at 10 and 19 m), frame 29 (two cars side by side).
for k in 17 29; do
  "$S" render --random scenarios/random_default.yaml --seed 2026 --frame "$k" --format jpg \
    --out "$TMP/net_$k" 2>/dev/null
  "$S" detect --frames "$TMP/net_$k" --detector onnx:assets/models/spark_tiny.onnx \
    --out "$TMP/net_det_$k" 2>/dev/null
done
/usr/bin/python3 tools/draw_detections.py "$TMP/net_17/rgb.jpg" "$TMP/net_17/labels.json" \
  "$TMP/net_det_17/detections/frame.json" "$OUT/network_detections_near.jpg"
/usr/bin/python3 tools/draw_detections.py "$TMP/net_29/rgb.jpg" "$TMP/net_29/labels.json" \
  "$TMP/net_det_29/detections/frame.json" "$OUT/network_detections_pair.jpg"
# Day, dusk and night on the straight under the physically based model (docs/shading.md):
# Preetham's sky with the sun 38 deg up (the scene's) and 5 deg up (a fifth of its light: the
# exposure a camera would choose), then the scene at night
# under its 58 floodlights; and the car close up (paint under its clear coat, carbon, rubber)
# by day and at night. The frames are 960x540; the strip is three 640x360 thirds. By day with
# ambient occlusion (4 rays a hit) and 4 samples a pixel, so the occlusion is not grainy.
sed -e 's/^  haze_density: 0.0006$/  haze_density: 0.0006\n  shading: pbr\n  model: preetham/' \
  scenes/yas_marina_straight.yaml >"$TMP/day.yaml"
sed -e 's/elevation_deg: 38/elevation_deg: 5\n  intensity: 0.6/' "$TMP/day.yaml" >"$TMP/dusk.yaml"
CARS=(--ego s=100 --car s=115.6,d=1.5 --car s=145.6,d=-2,yaw_deg=25,livery=blue
  --car s=210.6,d=-3.5,yaw_deg=-10,livery=yellow)
render day --scene "$TMP/day.yaml" "${CARS[@]}" --ao 4 --spp 4
render dusk --scene "$TMP/dusk.yaml" "${CARS[@]}" --ao 4 --spp 4
render night --scene "$TMP/day.yaml" "${CARS[@]}" --night
for n in day dusk night; do
  cp "$TMP/$n/rgb.jpg" "$OUT/time_$n.jpg"
  oiiotool "$TMP/$n/rgb.jpg" --resize 640x360 -o "$TMP/$n/third.png"
done
oiiotool "$TMP/day/third.png" "$TMP/dusk/third.png" "$TMP/night/third.png" --mosaic 3x1 \
  --quality 85 -o "$OUT/day_dusk_night.jpg"
cp "$TMP/day.yaml" "$TMP/textured.yaml"
printf 'surfaces: {textures: true, seed: 3}\n' >>"$TMP/textured.yaml"
render textured --scene "$TMP/textured.yaml" "${CARS[@]}" --ao 4 --spp 4
cp "$TMP/textured/rgb.jpg" "$OUT/textures_road.jpg"
# Eight frames of the randomised appearance (scenarios/random_appearance.yaml, seed 5).
"$S" dataset --random scenarios/random_appearance.yaml --frames 8 --seed 5 --format yolo \
  --resolution-scale 0.5 --jpeg-quality 85 --out "$TMP/appearance" 2>/dev/null
# shellcheck disable=SC2046  # one word per image, in frame order (by file name, over splits)
oiiotool $(ls "$TMP"/appearance/images/*/*.jpg | awk -F/ '{print $NF, $0}' | sort | cut -d' ' -f2) \
  --mosaic 4x2 --resize 1920x540 --quality 85 -o "$OUT/random_appearance.jpg"
render car_day --scene "$TMP/day.yaml" --ego s=100 --car s=107.8,yaw_deg=145 --ao 4 --spp 4
render car_night --scene "$TMP/day.yaml" --ego s=100 --car s=107.8,yaw_deg=145 --night
for n in car_day car_night; do cp "$TMP/$n/rgb.jpg" "$OUT/$n.jpg"; done
echo "wrote $OUT/"
