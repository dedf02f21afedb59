"""The roofline's FLOP counts checked against PyTorch's FlopCounterMode.

`comac flops --export DIR` counts one forward of a preset's 2D and 3D networks on a benchmark
frame with comac's work counter (tensor/work_counter.h) and writes the frame and the networks'
weights. This program runs the same two forwards with the PyTorch networks of comac_nets.py
(written from the layer descriptions, not from our kernels) under torch.utils.flop_counter's
FlopCounterMode, which counts the contractions (convolutions, transposed convolutions, matrix
products; 2 FLOPs a multiply-add, a bias's adds not counted) and nothing else, and compares
its count with the work counter's contraction FLOPs. The 3D net's sparse convolutions are
gathers and matrix products per kernel offset over a rulebook built here by brute force
(comac_nets.Rulebooks), so FlopCounterMode counts them as pairs x Ci x Co x 2 from an
independent rulebook. Our 2D net evaluates its last 3x3 conv at the points' pixels only; here
that conv is the same, an unfold at those pixels and a matrix product (checked equal to the
full map's conv read at the pixels).

    build/bin/comac flops --preset embedded --export /tmp/flops --json /tmp/flops/comac.json
    peers/.venv/bin/python peers/flops_check.py /tmp/flops [--json OUT.json]

Exit status 0 when both networks' counts agree exactly.
"""
import argparse
import json
import os
import sys

import torch
from torch.utils.flop_counter import FlopCounterMode

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import comac_ckpt  # noqa: E402
import comac_nets as nets  # noqa: E402


def counted(fn):
    with FlopCounterMode(display=False) as fc:
        fn()
    per_op = {str(k): int(v) for k, v in fc.get_flop_counts().get("Global", {}).items()}
    return int(fc.get_total_flops()), per_op


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="the folder comac flops --export wrote (frame.ckpt, nets.ckpt; comac.json beside)")
    ap.add_argument("--comac-json", default=None, help="comac flops --json output (default: DIR/comac.json)")
    ap.add_argument("--json", default=None, help="write the comparison here")
    a = ap.parse_args()
    ours = json.load(open(a.comac_json or os.path.join(a.dir, "comac.json")))
    fck = comac_ckpt.read(os.path.join(a.dir, "frame.ckpt"))
    nck = comac_ckpt.read(os.path.join(a.dir, "nets.ckpt"))
    image = torch.tensor(fck.tensors["frame.image"])
    points, pixels = fck.tensors["frame.points"], fck.tensors["frame.pixels"]
    scale, full_scale = float(nck.meta["export.scale"]), int(nck.meta["export.full_scale"])
    P2 = nets.Params(nck.tensors, "teacher.net2d", grad=False)
    P3 = nets.Params(nck.tensors, "teacher.net3d", grad=False)

    with torch.no_grad():
        # The pixel-list head is the same function as the full map's conv read at the pixels.
        full, _ = nets.net2d_forward(P2, image, pixels)
        at_px, _ = nets.net2d_forward(P2, image, pixels, last_conv_at_pixels=True)
        head_diff = float((full - at_px).abs().max())
        t2, ops2 = counted(lambda: nets.net2d_forward(P2, image, pixels, last_conv_at_pixels=True))
        rb = nets.Rulebooks(nets.voxelize(points, scale, full_scale)[0], nets.count_levels(P3))
        t3, ops3 = counted(lambda: nets.net3d_forward(P3, points, scale, full_scale, rb))
        pairs = sum(len(a_) for lv in rb.subm for a_, _ in lv) + 2 * sum(len(c) for d in rb.down for c, _ in d)

    rows = []
    for name, torch_flops, per_op in (("net2d", t2, ops2), ("net3d", t3, ops3)):
        w = ours[name]
        rows.append({"network": name, "flopcountermode": torch_flops, "per_op": per_op,
                     "comac_contraction_flops": w["contraction_flops"], "comac_flops": w["flops"],
                     "comac_bytes": w["bytes"], "equal": torch_flops == w["contraction_flops"]})
    out = {"preset": ours["preset"], "bench": ours["bench"], "frame": ours["frame"], "points": ours["points"],
           "torch": torch.__version__, "pixel_head_max_abs_diff": head_diff, "rulebook_pairs_3d": pairs,
           "networks": rows}
    print(f"preset {ours['preset']}, {ours['bench']} frame {ours['frame']}, {ours['points']} points; "
          f"torch {torch.__version__} FlopCounterMode (2 FLOPs a multiply-add)")
    print("| network | FlopCounterMode GFLOP | comac contraction GFLOP | equal | comac all GFLOP (element work) |")
    print("|---|---|---|---|---|")
    for r in rows:
        el = r["comac_flops"] - r["comac_contraction_flops"]
        print(f"| {r['network']} | {r['flopcountermode'] / 1e9:.6f} | {r['comac_contraction_flops'] / 1e9:.6f} | "
              f"{'yes' if r['equal'] else 'NO'} | {r['comac_flops'] / 1e9:.6f} ({100.0 * el / r['comac_flops']:.2f}%) |")
    print(f"pixel-list head against the full map's conv: max |diff| {head_diff:.2e}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0 if all(r["equal"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
