"""Side by side timings, one run on one host, 2 threads each: our Google Benchmark binaries
against PyTorch 2 (oneDNN) and spconv 2 (CPU) at the same shapes.

    peers/.venv/bin/python peers/bench_peers.py [--build build] [--out bench/results/peers_torch2.json]

- conv2d / conv_transpose2d at the layer shapes of bench/kernels/bench_conv2d.cpp (the paper
  preset's UNetResNet34 at 480 x 302, and the embedded stem), forward and forward + backward
  (ours: BM_Conv2dForward / ForwardBackward); PyTorch also the input gradient and the weight
  gradient alone.
- sparse convs on the bench-scan frame (COMAC_SHARED_DATA/bench-scan/voxels.txt, 20,079
  voxels): submanifold 3x3x3 at 16 and 64 channels, forward and forward + backward, and the
  kernel-2 stride-2 down / transposed up convs at 16 channels (ours: bench_sparse_conv
  frame:0); spconv's SubMConv3d, SparseConv3d, SparseInverseConv3d.
- the paper preset's networks whole (--nets-dir): UNetResNet34 at 302 x 480 and UNetSCN on
  the bench-scan voxels, forward and training step (ours: BM_UNet2D_* net:0, BM_UNetSCN*
  frame:0; torch: comac_nets.py, its sparse convs plain torch).
- the whole CoMAC frame, embedded and paper presets (ours: BM_ComacFrame/preset:P/threads:2/
  teacher_jobs:1/tier:0; torch: peers/reference_frame.py's frame, whose sparse convs are plain
  torch gather-GEMM-scatter, not spconv: see comac_nets.py).
The JSON holds every figure, the host (CPU model, ISA flags, load average before and after),
the library versions, and the ratios ours / theirs.
"""
import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "bench", "compare"))
sys.path.insert(0, HERE)
import conv2d_torch  # noqa: E402  (the layer list and case builder shared with the Debian 1.13 comparison)



def host():
    info = {"machine": platform.machine(), "python": platform.python_version(), "torch": torch.__version__,
            "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "mkldnn": torch.backends.mkldnn.is_available(), "loadavg_start": os.getloadavg()}
    try:
        with open("/proc/cpuinfo") as f:
            txt = f.read()
        info["cpu"] = re.search(r"model name\s*:\s*(.*)", txt).group(1)
        flags = set(re.search(r"flags\s*:\s*(.*)", txt).group(1).split())
        info["isa"] = [x for x in ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512_vnni",
                                   "avx512_bf16", "amx_tile") if x in flags]
    except (OSError, AttributeError):
        pass
    try:
        import spconv
        info["spconv"] = spconv.__version__
    except Exception as e:  # noqa: BLE001 (recorded, the sparse part is then skipped)
        info["spconv_error"] = repr(e)
    return info


def ms(fn, min_seconds, min_runs=3):
    """One warm-up run, then at least min_runs runs and min_seconds."""
    fn()
    t, start = [], time.perf_counter()
    while len(t) < min_runs or time.perf_counter() - start < min_seconds:
        t0 = time.perf_counter()
        fn()
        t.append((time.perf_counter() - t0) * 1e3)
    return {"min_ms": min(t), "median_ms": statistics.median(t), "runs": len(t)}


def torch_conv2d(min_seconds):
    out = {}
    cases = [("conv", s) for s in conv2d_torch.CONV_LAYERS + conv2d_torch.EMBEDDED_CONV_LAYERS] + \
            [("convt", s) for s in conv2d_torch.CONVT_LAYERS + conv2d_torch.EMBEDDED_CONVT_LAYERS]
    for kind, spec in cases:
        if kind == "conv":
            name = conv2d_torch.conv_name(*spec[:7])
        else:
            name = conv2d_torch.convt_name(*spec)
        fwd, _ = conv2d_torch.make_case(kind, spec, False)
        both, _ = conv2d_torch.make_case(kind, spec, True)
        out[name] = {"Forward": ms(fwd, min_seconds), "ForwardBackward": ms(both, min_seconds)}
        # the two gradients alone (the forward is part of each: autograd needs its graph)
        if kind == "conv":
            role, ci, co, k, s, h, w, has_bias = spec
            x = torch.rand(1, ci, h, w, requires_grad=True)
            wt = torch.rand(co, ci, k, k, requires_grad=True)
            y = F.conv2d(x, wt, stride=s, padding=k // 2)
            dy = torch.rand_like(y)
            out[name]["InputGrad"] = ms(lambda: torch.autograd.grad(y, x, dy, retain_graph=True), min_seconds)
            out[name]["WeightGrad"] = ms(lambda: torch.autograd.grad(y, wt, dy, retain_graph=True), min_seconds)
        print(f"torch {name}: fwd {out[name]['Forward']['min_ms']:.3f} ms, fwd+bwd "
              f"{out[name]['ForwardBackward']['min_ms']:.3f} ms", flush=True)
    return out


def bench_scan_voxels():
    path = os.path.join(os.environ.get("COMAC_SHARED_DATA", os.path.join(ROOT, "..", "shared", "data")),
                        "bench-scan", "voxels.txt")
    return np.loadtxt(path, dtype=np.int32)


def torch_sparse(min_seconds):
    import spconv.pytorch as spconv
    vox = bench_scan_voxels()
    coords = torch.tensor(np.concatenate([np.zeros((len(vox), 1), np.int32), vox - vox.min(0)], 1))
    shape = (vox.max(0) - vox.min(0) + 2).tolist()
    out = {"voxels": len(vox)}
    torch.manual_seed(1)
    for C in (16, 64):
        conv = spconv.SubMConv3d(C, C, 3, bias=False, indice_key="subm0")
        feats = torch.rand(len(vox), C)
        x = spconv.SparseConvTensor(feats, coords, shape, 1)
        with torch.no_grad():
            conv(x)  # builds and caches nothing across calls: each call makes its own indices
        fwd = lambda: conv(spconv.SparseConvTensor(feats, coords, shape, 1))  # noqa: E731

        def fwd_nograd():
            with torch.no_grad():
                fwd()
        out[f"SubmConvForward/C:{C}"] = ms(fwd_nograd, min_seconds)
        fg = feats.clone().requires_grad_(True)

        def both():
            y = conv(spconv.SparseConvTensor(fg, coords, shape, 1))
            y.features.backward(torch.ones_like(y.features))
        try:
            out[f"SubmConvForwardBackward/C:{C}"] = ms(both, min_seconds)
        except Exception as e:  # noqa: BLE001
            out[f"SubmConvForwardBackward/C:{C}"] = {"error": repr(e)}
        print(f"spconv subm C={C}: {out[f'SubmConvForward/C:{C}']}", flush=True)
    down = spconv.SparseConv3d(16, 16, 2, 2, bias=False, indice_key="down0")
    up = spconv.SparseInverseConv3d(16, 16, 2, bias=False, indice_key="down0")
    feats = torch.rand(len(vox), 16)

    def down_fwd():
        with torch.no_grad():
            down(spconv.SparseConvTensor(feats, coords, shape, 1))
    out["DownConv/C:16/backward:0"] = ms(down_fwd, min_seconds)
    with torch.no_grad():
        y = down(spconv.SparseConvTensor(feats, coords, shape, 1))

    def up_fwd():
        with torch.no_grad():
            up(y)
    out["UpConv/C:16/backward:0"] = ms(up_fwd, min_seconds)
    fg = feats.clone().requires_grad_(True)

    def down_both():
        y = down(spconv.SparseConvTensor(fg, coords, shape, 1))
        y.features.backward(torch.ones_like(y.features))
    try:
        out["DownConv/C:16/backward:1"] = ms(down_both, min_seconds)
    except Exception as e:  # noqa: BLE001
        out["DownConv/C:16/backward:1"] = {"error": repr(e)}
    return out


def plain_torch_sparse(min_seconds):
    """spconv 2.3.8's CPU backward calls torch.cuda.current_stream() and fails without a GPU:
    the backward passes are timed on the plain-torch gather-GEMM-scatter convs of
    comac_nets.py (the reference's), from their own rulebook of the bench-scan voxels."""
    import comac_nets as nets
    vox = bench_scan_voxels().astype(np.int64)
    keys = np.unique(nets.pack(vox - vox.min(0)))
    rb = nets.Rulebooks(keys, 2)
    n0, n1 = rb.levels[0].n, rb.levels[1].n
    out = {"voxels": n0}
    torch.manual_seed(1)
    for C in (16, 64):
        W = torch.rand(27, C, C, requires_grad=True)
        x = torch.rand(n0, C, requires_grad=True)

        def fwd():
            with torch.no_grad():
                nets.subm_conv(x, W, rb.subm[0], n0)

        def both():
            nets.subm_conv(x, W, rb.subm[0], n0).sum().backward()
        out[f"SubmConvForward/C:{C}"] = ms(fwd, min_seconds)
        out[f"SubmConvForwardBackward/C:{C}"] = ms(both, min_seconds)
    Wd = torch.rand(8, 16, 16, requires_grad=True)
    x = torch.rand(n0, 16, requires_grad=True)
    y = torch.rand(n1, 16, requires_grad=True)
    out["DownConv/C:16/backward:1"] = ms(lambda: nets.down_conv(x, Wd, rb.down[0], n1).sum().backward(),
                                         min_seconds)
    out["UpConv/C:16/backward:1"] = ms(lambda: nets.up_conv(y, Wd, rb.down[0], n0).sum().backward(), min_seconds)
    return out


def torch_nets(nets_dir, min_seconds):
    """The paper preset's networks whole, in PyTorch (comac_nets.py, the weights of
    `comac flops --preset paper --export DIR`), at the shapes of our BM_UNet2D_* net:0 and
    BM_UNetSCN* frame:0 cases: UNetResNet34 on a random 302 x 480 image read at 20,000 random
    pixels, forward (no grad, batch statistics) and training step (a Linear(64 -> 10) head, the
    mean as loss, backward, Adam); UNetSCN on one point at the centre of each bench-scan voxel,
    forward and step, its rulebooks built once per call (numpy) as ours are (voxelisation and
    kernel maps inside every iteration), and apart: the forward on rulebooks built beforehand."""
    import comac_ckpt
    import comac_nets as nets
    nck = comac_ckpt.read(os.path.join(nets_dir, "nets.ckpt"))
    out = {}
    g = torch.Generator().manual_seed(7)
    P2 = nets.Params(nck.tensors, "teacher.net2d", grad=True)
    image = torch.rand(3, 302, 480, generator=g)
    pixels = np.stack([np.random.default_rng(7).integers(0, 302, 20000),
                       np.random.default_rng(8).integers(0, 480, 20000)], 1)
    head = torch.nn.Linear(P2["net.conv1.weight"].shape[0], 10)
    opt2 = torch.optim.Adam(list(P2.p.values()) + list(head.parameters()), lr=1.25e-5)

    def fwd2():
        with torch.no_grad():
            nets.net2d_forward(P2, image, pixels)

    def step2():
        feats, _ = nets.net2d_forward(P2, image, pixels)
        head(feats).mean().backward()
        opt2.step()
        opt2.zero_grad()
    out["UNetResNet34_302x480 forward"] = ms(fwd2, min_seconds)
    out["UNetResNet34_302x480 train step"] = ms(step2, min_seconds)
    print(f"torch UNetResNet34: fwd {out['UNetResNet34_302x480 forward']['min_ms']:.1f} ms, step "
          f"{out['UNetResNet34_302x480 train step']['min_ms']:.1f} ms", flush=True)

    P3 = nets.Params(nck.tensors, "teacher.net3d", grad=True)
    scale, full_scale = float(nck.meta["export.scale"]), int(nck.meta["export.full_scale"])
    # One point per voxel, voxelised exactly: xMUDA's floor(p scale - min) at the voxels'
    # centres would floor some k - 1e-5 to k - 1 and merge neighbours, so the voxelisation is
    # given (our benchmark's frame 0 is the same 20,079 voxels).
    vox = bench_scan_voxels().astype(np.int64)
    keys = np.unique(nets.pack(vox - vox.min(0)))
    pv = np.arange(len(keys), dtype=np.int64)
    points = np.zeros((len(keys), 4), np.float32)
    voxelize = nets.voxelize
    nets.voxelize = lambda *_: (keys, pv)
    opt3 = torch.optim.Adam(list(P3.p.values()), lr=1e-3)
    rb = nets.Rulebooks(keys, nets.count_levels(P3))

    def fwd3():
        with torch.no_grad():
            nets.net3d_forward(P3, points, scale, full_scale)

    def fwd3_prebuilt():
        with torch.no_grad():
            nets.net3d_forward(P3, points, scale, full_scale, rb)

    def step3():
        _, logits, _ = nets.net3d_forward(P3, points, scale, full_scale)
        logits.mean().backward()
        opt3.step()
        opt3.zero_grad()
    out["UNetSCN bench-scan voxels"] = int(len(keys))
    out["UNetSCN forward"] = ms(fwd3, min_seconds)
    out["UNetSCN forward, rulebooks prebuilt"] = ms(fwd3_prebuilt, min_seconds)
    out["UNetSCN train step"] = ms(step3, min_seconds)
    nets.voxelize = voxelize
    print(f"torch UNetSCN ({len(keys)} voxels): fwd {out['UNetSCN forward']['min_ms']:.1f} ms "
          f"({out['UNetSCN forward, rulebooks prebuilt']['min_ms']:.1f} on prebuilt rulebooks), step "
          f"{out['UNetSCN train step']['min_ms']:.1f} ms", flush=True)
    return out


def torch_frame(frame_dir, min_seconds):
    import reference_frame
    fck, sck = reference_frame.load(frame_dir)
    return ms(lambda: reference_frame.run_frame(fck, sck), 0.0, 2)


def run_ours(binary, flt, min_time):
    cmd = [binary, f"--benchmark_filter={flt}", "--benchmark_format=json", f"--benchmark_min_time={max(min_time, 0.2)}"]
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    doc = json.loads(p.stdout)
    res = {}
    for b in doc["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        res[b["name"]] = b["real_time"] * unit
    return res, doc.get("context", {})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "peers_torch2.json"))
    ap.add_argument("--min-seconds", type=float, default=0.5)
    ap.add_argument("--frame-dir", default="", help="an export-frame folder for the whole-frame timing")
    ap.add_argument("--paper-frame-dir", default="", help="an export-frame folder of the paper preset (whole frame)")
    ap.add_argument("--nets-dir", default="", help="comac flops --preset paper --export DIR: the whole networks")
    ap.add_argument("--skip", default="", help="comma list of parts to skip: conv2d, sparse, nets, frame")
    a = ap.parse_args()
    torch.set_num_threads(2)
    skip = set(filter(None, a.skip.split(",")))
    doc = {"host": host(), "threads": 2, "torch": {}, "ours": {}, "ratios": {}}
    b = os.path.join(a.build, "bin")
    if "conv2d" not in skip:
        doc["torch"]["conv2d"] = torch_conv2d(a.min_seconds)
        ours, ctx = run_ours(f"{b}/bench_kernels",
                             r"BM_Conv(2d|Transpose2d)(Forward|ForwardBackward|InputGrad|WeightGrad)/.*/threads:2",
                             a.min_seconds)
        doc["ours"]["conv2d"], doc["ours"]["context"] = ours, ctx
        pat = re.compile(r"BM_(?:Conv2d|ConvTranspose2d)(Forward|ForwardBackward|InputGrad|WeightGrad)/(.+)/threads:2")
        for name, t in ours.items():
            m = pat.match(name)
            if m and m.group(2) in doc["torch"]["conv2d"]:
                ref = doc["torch"]["conv2d"][m.group(2)][m.group(1)]["min_ms"]
                doc["ratios"][f"conv2d {m.group(2)} {m.group(1)}"] = t / ref
    if "sparse" not in skip and "spconv" in doc["host"]:
        try:
            doc["torch"]["sparse"] = torch_sparse(a.min_seconds)
        except Exception as e:  # noqa: BLE001
            doc["torch"]["sparse"] = {"error": repr(e)}
        doc["torch"]["sparse_plain_torch"] = plain_torch_sparse(a.min_seconds)
        ours, _ = run_ours(f"{b}/bench_sparse_conv", r"BM_(SubmConv|DownConv|UpConv).*frame:0/.*threads:2",
                           a.min_seconds)
        doc["ours"]["sparse"] = ours
        for name, t in ours.items():
            key = re.sub(r"^BM_|/frame:0|/threads:2|/tile:0|/real_time", "", name)
            ref = doc["torch"]["sparse"].get(key)
            if isinstance(ref, dict) and "min_ms" in ref:
                doc["ratios"][f"sparse {key} (spconv)"] = t / ref["min_ms"]
            ref = doc["torch"]["sparse_plain_torch"].get(key)
            if isinstance(ref, dict) and "min_ms" in ref:
                doc["ratios"][f"sparse {key} (plain torch)"] = t / ref["min_ms"]
    if "nets" not in skip and a.nets_dir:
        doc["torch"]["nets"] = torch_nets(a.nets_dir, a.min_seconds)
        ours, _ = run_ours(f"{b}/bench_comac", r"BM_UNet2D_(Forward|TrainStep)/net:0/threads:2/|"
                           r"BM_UNetSCN(Forward/frame:0/threads:2/tape:0|TrainStep/frame:0/threads:2)", a.min_seconds)
        doc["ours"]["nets"] = ours
        pairs = {"UNetResNet34_302x480 forward": r"BM_UNet2D_Forward/net:0/threads:2/at_points:0",
                 "UNetResNet34_302x480 train step": r"BM_UNet2D_TrainStep/net:0/threads:2/at_points:0",
                 "UNetSCN forward": r"BM_UNetSCNForward/frame:0/threads:2/tape:0",
                 "UNetSCN train step": r"BM_UNetSCNTrainStep/frame:0/threads:2"}
        for key, pat in pairs.items():
            for name, t in ours.items():
                if name.startswith(pat):
                    doc["ratios"][f"nets {key}"] = t / doc["torch"]["nets"][key]["min_ms"]
    for preset, frame_dir in (("embedded", a.frame_dir), ("paper", a.paper_frame_dir)):
        if "frame" in skip or not frame_dir:
            continue
        doc["torch"][f"frame_{preset}"] = torch_frame(frame_dir, a.min_seconds)
        index = 0 if preset == "embedded" else 1
        ours, _ = run_ours(f"{b}/bench_comac", rf"BM_ComacFrame/preset:{index}/threads:2/teacher_jobs:1/tier:0", 2.0)
        doc["ours"][f"frame_{preset}"] = ours
        for name, t in ours.items():
            doc["ratios"][f"frame {preset}"] = t / doc["torch"][f"frame_{preset}"]["min_ms"]
    doc["host"]["loadavg_end"] = os.getloadavg()
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    print("| case | ours / theirs |\n|---|---|")
    for k, v in doc["ratios"].items():
        print(f"| {k} | {v:.2f} |")


if __name__ == "__main__":
    main()
