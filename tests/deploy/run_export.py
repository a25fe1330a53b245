# Loads an exported FlexMap with torch.jit.load (nothing of this project), runs it on the images
# in IMAGES (a raw float32 file of shape [1, S, 3, H, W]) and prints the output shapes and sums.
#   python3 run_export.py MODEL IMAGES S H W
import sys

import torch

model, images, s, h, w = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
module = torch.jit.load(model)
module.eval()
with open(images, "rb") as f:
    x = torch.frombuffer(bytearray(f.read()), dtype=torch.float32).reshape(1, s, 3, h, w)
extra = {"flexmap.json": ""}
torch.jit.load(model, _extra_files=extra)
with torch.no_grad():
    scores, labels, points = module(x)
print("scores", list(scores.shape), "sum %.9g" % scores.double().sum().item())
print("labels", list(labels.shape), "sum %d" % labels.sum().item())
print("points", list(points.shape), "sum %.9g" % points.double().sum().item())
print("metadata format", __import__("json").loads(extra["flexmap.json"])["format"])
