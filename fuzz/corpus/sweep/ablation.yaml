# The paper's ablation rows (SPARK, Table) on one synthetic test set: 1000 random frames of
# scenarios/random_default.yaml, labels only, the paper_like keypoint oracle standing in for
# the YOLOv11m-960 network. Run: sparksim sweep scenarios/ablation.yaml --out DIR
# (keys: sim/harness/include/sparksim/harness/ablation.h). The reading is in docs/results.md.
name: ablation
frames: {random: random_default.yaml, count: 1000, seed: 7}
rows:
  - name: sparks_default
    detector: oracle:paper_like
    paper: {kitti_ap: 27.6, nuscenes_ap: 55.8, ate_m: 0.664, aoe_rad: 0.012}
  - name: no_vis_filter
    detector: oracle:paper_like
    t_vis: 0
    paper: {kitti_ap: 24.6, nuscenes_ap: 55.5, ate_m: 0.660, aoe_rad: 0.011}
  - name: ransac
    detector: oracle:paper_like
    pnp: ransac
    paper: {kitti_ap: 19.9, nuscenes_ap: 53.9, ate_m: 0.695, aoe_rad: 0.011}
  - name: keypoint_subset
    detector: oracle:paper_like
    subset: paper
    paper: {kitti_ap: 26.8, nuscenes_ap: 55.4, ate_m: 0.665, aoe_rad: 0.012}
  - name: exact_keypoints
    detector: oracle:exact
    paper: {kitti_ap: 67.7, nuscenes_ap: 85.4, ate_m: 0.159, aoe_rad: 0.001}
