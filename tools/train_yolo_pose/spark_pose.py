"""SPARK's keypoint-visibility loss for Ultralytics YOLO-pose training.

Stock Ultralytics (8.3.166, ultralytics/utils/loss.py, v8PoseLoss.calculate_keypoints_loss)
trains the keypoint visibility output with a binary cross-entropy against `v != 0`, so an
occluded keypoint (v = 1: in the image, labelled, hidden) is learned as visible. The SPARK paper
changed the loss: visible (v = 2) is 1, occluded and outside (v = 1, v = 0) are 0, while the
location loss still covers every labelled keypoint (v != 0). SparkPoseLoss does exactly that
without copying Ultralytics' code: the location loss of one call with the labels as they are,
the visibility loss of a second call with v replaced by (v == 2).

Use it through SparkPoseTrainer:  YOLO("yolo11n-pose.yaml").train(trainer=SparkPoseTrainer, ...).
"""

from ultralytics.models.yolo.pose import PoseTrainer
from ultralytics.nn.tasks import PoseModel
from ultralytics.utils import RANK
from ultralytics.utils.loss import v8PoseLoss


class SparkPoseLoss(v8PoseLoss):
    """v8PoseLoss with the visibility target v == 2 (the location loss unchanged)."""

    def calculate_keypoints_loss(self, masks, target_gt_idx, keypoints, batch_idx, stride_tensor,
                                 target_bboxes, pred_kpts):
        location, _ = super().calculate_keypoints_loss(
            masks, target_gt_idx, keypoints, batch_idx, stride_tensor, target_bboxes, pred_kpts)
        visible = keypoints.clone()
        visible[..., 2] = (keypoints[..., 2] == 2).to(keypoints.dtype)
        _, visibility = super().calculate_keypoints_loss(
            masks, target_gt_idx, visible, batch_idx, stride_tensor, target_bboxes, pred_kpts)
        return location, visibility


class SparkPoseModel(PoseModel):
    def init_criterion(self):
        return SparkPoseLoss(self)


class SparkPoseTrainer(PoseTrainer):
    def get_model(self, cfg=None, weights=None, verbose=True):
        model = SparkPoseModel(cfg, nc=self.data["nc"], ch=self.data["channels"],
                               data_kpt_shape=self.data["kpt_shape"], verbose=verbose and RANK == -1)
        if weights:
            model.load(weights)
        return model
