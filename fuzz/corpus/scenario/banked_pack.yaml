# banked_pack: banking. The ego runs in a pack of four opponents through the first turn of
# the banked oval (radius 200 m, banked 10 deg; fully banked for s = 460 to 968 m, the ego
# covers s = 520 to 760 m): one ahead on the left at about 10 m (truncated at the left image
# edge towards the end), one ahead on the right at about 20 m, one ahead towards the inside
# at about 30 m and one about 45 m ahead, 1 to 2 m right of the ego's line; the pack
# shuffles slowly. Every car,
# the ego included, stands on the banked surface, so the ground plane is tilted by 10 deg in
# the world and the cars further round the turn are yawed towards the left. Tests PnP and
# ground-plane assumptions on banking and several cars in one frame. Keys:
# sim/scene/include/sparksim/scene/scenario.h and docs/scenarios.md.
name: banked_pack
description: >-
  Four opponents around the ego in the banked turn of the oval: ahead left and right at 10
  and 20 m, towards the inside at 30 m and just right of the ego's line at 45 m.
scene: ../scenes/banked_oval.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 4.0                  # 81 frames

ego: {s: 520, d: -2.0, speed_mps: 60}
opponents:
  - name: left
    livery: red
    relative_to: ego
    keyframes: [{t: 0, s: 12, d: 4.0}, {t: 4, s: 9, d: 4.5}]
  - name: right
    livery: blue
    relative_to: ego
    keyframes: [{t: 0, s: 18, d: -3.5}, {t: 2, s: 21, d: -3.8}, {t: 4, s: 25, d: -3.5}]
  - name: inside
    livery: yellow
    relative_to: ego
    keyframes: [{t: 0, s: 32, d: 5.0}, {t: 4, s: 29, d: 4.5}]
  - name: far
    livery: green
    relative_to: ego
    keyframes: [{t: 0, s: 48, d: -1.0}, {t: 4, s: 42, d: -2.0}]



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: ATE 0-25 m
#   visibility: recall overall, ATE overall, AOE overall ...
#   keypoint-order: recall overall, ATE overall, AOE overall ...
expect:
  detector: oracle:paper_like
  min_recall: 0.7
  max_ate_m: 0.7
  max_aoe_deg: 1
  range_bins:
    - {range_m: [0, 25], min_recall: 0.8, max_ate_m: 0.55, max_aoe_deg: 1}
    - {range_m: [25, 60], min_recall: 0.55, max_ate_m: 1.15, max_aoe_deg: 1}
