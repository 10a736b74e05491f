#!/usr/bin/python3
"""Draws a detector's keypoints over a rendered frame, against the labels.

  tools/draw_detections.py FRAME_IMAGE LABELS_JSON DETECTIONS_JSON OUT.jpg [--scale 0.5]

LABELS_JSON is the frame's labels.json (a dataset's gt/NAME.json), DETECTIONS_JSON the
`sparksim detect` file of the same frame (OUT/detections/NAME.json). Drawn: each detection's 2D
box (yellow) with its score and the PnP range; its keypoints, green when the visibility score is
at least --t-vis, orange below; the labelled position of every keypoint the labels mark
visible (white ring) joined to the detected one (white line). Needs Debian's python3-pil.
"""

import argparse
import json

from PIL import Image, ImageDraw


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("image")
    ap.add_argument("labels")
    ap.add_argument("detections")
    ap.add_argument("out")
    ap.add_argument("--scale", type=float, default=0.5, help="output scale")
    ap.add_argument("--t-vis", type=float, default=0.5)
    args = ap.parse_args()

    im = Image.open(args.image).convert("RGB")
    s = args.scale
    im = im.resize((round(im.width * s), round(im.height * s)), Image.BILINEAR)
    draw = ImageDraw.Draw(im)
    # Our pixel convention: (0, 0) is the centre of the top-left pixel.
    px = lambda u, v: ((u + 0.5) * s, (v + 0.5) * s)
    labels = json.load(open(args.labels))
    dets = json.load(open(args.detections))["detections"]
    truths = [c for c in labels["cars"] if c.get("in_view")]
    for det in dets:
        x1, y1, x2, y2 = det["box2d"]
        a, b = px(x1, y1), px(x2, y2)
        draw.rectangle([a, b], outline=(255, 220, 0), width=2)
        draw.text((a[0], a[1] - 12), f"{det['score']:.2f}  {det['distance_m']:.1f} m",
                  fill=(255, 220, 0))
        # The labelled car whose box centre is nearest the detection's.
        cx, cy = (x1 + x2) / 2, (y1 + y2) / 2
        truth = min(truths, key=lambda c: ((c["box2d"][0] + c["box2d"][2]) / 2 - cx) ** 2 +
                    ((c["box2d"][1] + c["box2d"][3]) / 2 - cy) ** 2, default=None)
        for k, (u, v, vis) in enumerate(det["keypoints"]):
            p = px(u, v)
            if truth is not None and truth["keypoints"][k][2] == 2:
                q = px(truth["keypoints"][k][0], truth["keypoints"][k][1])
                draw.line([p, q], fill=(255, 255, 255), width=1)
                draw.ellipse([q[0] - 4, q[1] - 4, q[0] + 4, q[1] + 4], outline=(255, 255, 255))
            colour = (40, 220, 40) if vis >= args.t_vis else (255, 140, 0)
            draw.ellipse([p[0] - 3, p[1] - 3, p[0] + 3, p[1] + 3], fill=colour)
    im.save(args.out, quality=88)


if __name__ == "__main__":
    main()
