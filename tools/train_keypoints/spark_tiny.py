"""SparkTiny: a small single-class YOLO-pose network for the 9 EAV24 keypoints.

The network's output is the Ultralytics YOLO-pose layout, decoded inside the graph, so the C++
decoder (detector/src/onnx_yolo_pose.cc) reads it exactly as it reads a real Ultralytics export:

  output (1, 4 + 1 + 9 * 3, N), N = sum over strides 8, 16, 32 of (W / s) * (H / s)
    0..3   box centre x, centre y, width, height, network-input pixels
    4      class score, sigmoid
    5..31  per keypoint x, y (network-input pixels) and visibility (sigmoid)

Pixel coordinates are corner-based (pixel (0, 0) covers [0, 1) x [0, 1)), as Ultralytics.

Anchors (one per cell and stride, centre (i + 0.5) * s) decode as in Ultralytics v8:
  box:       l, t, r, b = softplus(raw) * s;  centre = anchor + (r - l, b - t) / 2
  keypoints: x = (2 * raw + i) * s,  y = (2 * raw + j) * s;  visibility = sigmoid(raw)

OpenCV 4.6 DNN cannot broadcast a constant along the channel axis, so every decode constant is
stored full-size, (1, C, N).
"""

import torch
from torch import nn
import torch.nn.functional as F

NUM_KEYPOINTS = 9
CHANNELS = 4 + 1 + 3 * NUM_KEYPOINTS  # 32
STRIDES = (8, 16, 32)
FLIP_IDX = [1, 0, 3, 2, 4, 6, 5, 8, 7]


def conv_bn(c_in, c_out, k=3, s=1):
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, k, s, k // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class Residual(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.a = conv_bn(c, c, 1)
        self.b = conv_bn(c, c, 3)

    def forward(self, x):
        return x + self.b(self.a(x))


class Head(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.body = conv_bn(c, c, 3)
        self.out = nn.Conv2d(c, CHANNELS, 1)

    def forward(self, x):
        return self.out(self.body(x))


def anchor_table(width, height):
    """Anchor centres (N, 2), their stride (N,) and grid indices (N, 2), level by level."""
    centres, strides, cells = [], [], []
    for s in STRIDES:
        gy, gx = torch.meshgrid(torch.arange(height // s), torch.arange(width // s), indexing="ij")
        grid = torch.stack([gx.reshape(-1), gy.reshape(-1)], 1).float()
        cells.append(grid)
        centres.append((grid + 0.5) * s)
        strides.append(torch.full((grid.shape[0],), float(s)))
    return torch.cat(centres), torch.cat(strides), torch.cat(cells)


class SparkTiny(nn.Module):
    def __init__(self, width=512, height=288, widths=(32, 64, 96, 128)):
        super().__init__()
        assert width % 32 == 0 and height % 32 == 0
        self.width, self.height = width, height
        c2, c3, c4, c5 = widths
        # Patchify stem (4 x 4 stride 4): full-resolution 3x3 layers cost 60 % of a CPU step.
        self.stem = nn.Sequential(
            nn.Conv2d(3, c2, 4, 4, 0, bias=False), nn.BatchNorm2d(c2), nn.ReLU(inplace=True))
        self.down3 = nn.Sequential(conv_bn(c2, c3, 3, 2), Residual(c3))  # stride 8
        self.down4 = nn.Sequential(conv_bn(c3, c4, 3, 2), Residual(c4))  # stride 16
        self.down5 = nn.Sequential(conv_bn(c4, c5, 3, 2), Residual(c5), Residual(c5))  # 32
        self.lat5 = conv_bn(c5, c4, 1)
        self.lat4 = conv_bn(c4, c3, 1)
        self.up = nn.Upsample(scale_factor=2, mode="nearest")
        self.head3, self.head4, self.head5 = Head(c3), Head(c4), Head(c5)
        nn.init.constant_(self.head3.out.bias, 0.0)
        for head in (self.head3, self.head4, self.head5):
            with torch.no_grad():
                head.out.bias[4] = -4.6  # prior class score 0.01
                head.out.bias[0:4] = 0.5

        centres, strides, cells = anchor_table(width, height)
        n = centres.shape[0]
        # Box: l t r b scale; centre offsets.
        self.register_buffer("box_scale", strides.expand(4, n).reshape(1, 4, n).clone())
        self.register_buffer("anchor_x", centres[:, 0].reshape(1, 1, n).clone())
        self.register_buffer("anchor_y", centres[:, 1].reshape(1, 1, n).clone())
        # Class score and keypoints: out = sig_mask * sigmoid(raw) + lin_mul * raw + lin_add.
        sig_mask = torch.zeros(CHANNELS - 4, n)
        lin_mul = torch.zeros(CHANNELS - 4, n)
        lin_add = torch.zeros(CHANNELS - 4, n)
        sig_mask[0] = 1.0
        for k in range(NUM_KEYPOINTS):
            cx, cy, cv = 1 + 3 * k, 2 + 3 * k, 3 + 3 * k
            lin_mul[cx] = 2.0 * strides
            lin_mul[cy] = 2.0 * strides
            lin_add[cx] = cells[:, 0] * strides
            lin_add[cy] = cells[:, 1] * strides
            sig_mask[cv] = 1.0
        self.register_buffer("sig_mask", sig_mask.unsqueeze(0))
        self.register_buffer("lin_mul", lin_mul.unsqueeze(0))
        self.register_buffer("lin_add", lin_add.unsqueeze(0))
        self.register_buffer("strides", strides)
        self.register_buffer("centres", centres)

    def raw(self, images):
        """Undecoded head outputs (B, 32, N)."""
        x = self.stem(images)
        p3 = self.down3(x)
        p4 = self.down4(p3)
        p5 = self.down5(p4)
        p4 = p4 + self.up(self.lat5(p5))
        p3 = p3 + self.up(self.lat4(p4))
        outs = [h(p) for h, p in ((self.head3, p3), (self.head4, p4), (self.head5, p5))]
        return torch.cat([o.reshape(o.shape[0], CHANNELS, -1) for o in outs], 2)

    def decode(self, raw):
        """(B, 32, N) raw -> the Ultralytics layout; logits kept for the loss."""
        ltrb = F.softplus(raw[:, 0:4]) * self.box_scale
        l, t, r, b = ltrb[:, 0:1], ltrb[:, 1:2], ltrb[:, 2:3], ltrb[:, 3:4]
        cx = self.anchor_x + 0.5 * (r - l)
        cy = self.anchor_y + 0.5 * (b - t)
        rest = raw[:, 4:]
        rest = self.sig_mask * torch.sigmoid(rest) + self.lin_mul * rest + self.lin_add
        return torch.cat([cx, cy, l + r, t + b, rest], 1)

    def forward(self, images):
        return self.decode(self.raw(images))
