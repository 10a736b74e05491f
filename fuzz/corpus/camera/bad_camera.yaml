width: 1920
focal_px: 1371
