"""The visibility loss of SparkPoseLoss against stock Ultralytics, on one batch of a real model.

    .venv/bin/python -m pytest tools/train_yolo_pose/test_spark_pose.py   (./run train-yolo-pose)

The gradient of the loss with respect to the visibility logits says what training will teach:
stock Ultralytics pushes an occluded keypoint's (v = 1) visibility up (a target of 1), SPARK's
loss pushes it down (a target of 0); both push visible ones (v = 2) up and leave the location
loss the same.
"""

import copy
import os

os.environ.setdefault("YOLO_OFFLINE", "1")
os.environ.setdefault("YOLO_AUTOINSTALL", "false")

import torch  # noqa: E402
from ultralytics.nn.tasks import PoseModel, yaml_model_load  # noqa: E402
from ultralytics.utils.loss import v8PoseLoss  # noqa: E402

from spark_pose import SparkPoseLoss  # noqa: E402


def tiny_model():
    cfg = copy.deepcopy(yaml_model_load("yolo11n-pose.yaml"))
    cfg.update(nc=1, kpt_shape=[9, 3], scales={"t": [0.33, 0.125, 1024]}, scale="t")
    torch.manual_seed(0)
    model = PoseModel(cfg, verbose=False)
    model.args = type("Args", (), {"box": 7.5, "cls": 0.5, "dfl": 1.5, "pose": 12.0,
                                   "kobj": 1.0})()
    return model


def batch():
    """One 256 x 256 image with one car filling the centre; keypoints 0-2 visible (v = 2), 3-5
    occluded (v = 1), 6-8 outside (v = 0)."""
    kpts = torch.zeros(1, 9, 3)
    for i in range(9):
        kpts[0, i, 0] = 0.35 + 0.03 * i
        kpts[0, i, 1] = 0.45 + 0.01 * i
        kpts[0, i, 2] = 2.0 if i < 3 else (1.0 if i < 6 else 0.0)
    return {"batch_idx": torch.zeros(1), "cls": torch.zeros(1, 1),
            "bboxes": torch.tensor([[0.5, 0.5, 0.4, 0.3]]), "keypoints": kpts}


def visibility_gradients(loss_class):
    model = tiny_model()
    model.train()
    x = torch.rand(1, 3, 256, 256, generator=torch.Generator().manual_seed(1))
    preds = model(x)
    feats, pred_kpts = preds
    pred_kpts.retain_grad()
    loss, items = loss_class(model)(preds, batch())
    loss.sum().backward()
    # pred_kpts: (B, 27, anchors); the anchors assigned to the car carry its keypoint losses.
    g = pred_kpts.grad[0].view(9, 3, -1)[:, 2, :]  # visibility logits' gradients (9, anchors)
    assigned = g.abs().sum(0) > 0
    return g[:, assigned].sum(1), items


def test_occluded_keypoints_are_taught_invisible():
    stock, stock_items = visibility_gradients(v8PoseLoss)
    spark, spark_items = visibility_gradients(SparkPoseLoss)
    # Gradient descent moves a logit against its gradient: < 0 raises it, > 0 lowers it.
    assert torch.all(stock[:6] < 0), stock  # stock: visible and occluded both raised
    assert torch.all(spark[:3] < 0), spark  # SPARK: visible raised ...
    assert torch.all(spark[3:6] > 0), spark  # ... occluded lowered
    assert torch.all(spark[6:] > 0) and torch.all(stock[6:] > 0)  # outside lowered by both
    # The keypoint location loss (items[1]) is the same; only the visibility loss differs.
    assert torch.isclose(stock_items[1], spark_items[1])
    assert not torch.isclose(stock_items[2], spark_items[2])
