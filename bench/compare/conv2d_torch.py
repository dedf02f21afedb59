#!/usr/bin/python3
"""PyTorch timings of the conv2d / conv_transpose2d shapes that bench_kernels measures.

Optional (no test needs it). Runs the same layer shapes as bench/kernels/bench_conv2d.cpp
(xMUDA's UNetResNet34 on a 480x302 image, batch 1) in PyTorch, forward and
forward+backward (input and weight gradients), with torch.set_num_threads(1) and (2), and
prints a table and a JSON document. With --ours <bench_kernels JSON> the table puts our
figures beside PyTorch's.

  apt-get install -y python3-torch          # Debian's PyTorch 1.13 (use /usr/bin/python3)
  build/bin/bench_kernels --benchmark_filter=Conv --benchmark_format=json > ours.json
  /usr/bin/python3 bench/compare/conv2d_torch.py --ours ours.json --json torch.json

PyTorch picks oneDNN (mkldnn) for these float32 convs by default; --native also times its
own im2col + BLAS path (torch.backends.mkldnn.enabled = False), whose speed depends on the
BLAS library libblas.so.3 resolves to (reported in the output).
"""
import argparse
import json
import re
import statistics
import sys
import time

import torch
import torch.nn.functional as F

# (role, ci, co, k, stride, h, w, bias): the list in bench/kernels/bench_conv2d.cpp, padding k // 2.
CONV_LAYERS = [
    ("enc_conv1", 3, 64, 7, 1, 302, 480, False),
    ("enc_layer1", 64, 64, 3, 1, 151, 240, False),
    ("enc_layer2_down3x3", 64, 128, 3, 2, 151, 240, False),
    ("enc_layer2_down1x1", 64, 128, 1, 2, 151, 240, False),
    ("enc_layer2", 128, 128, 3, 1, 76, 120, False),
    ("enc_layer3_down3x3", 128, 256, 3, 2, 76, 120, False),
    ("enc_layer3_down1x1", 128, 256, 1, 2, 76, 120, False),
    ("enc_layer3", 256, 256, 3, 1, 38, 60, False),
    ("enc_layer4_down3x3", 256, 512, 3, 2, 38, 60, False),
    ("enc_layer4_down1x1", 256, 512, 1, 2, 38, 60, False),
    ("enc_layer4", 512, 512, 3, 1, 19, 30, False),
    ("dec_level3", 512, 256, 3, 1, 38, 60, True),
    ("dec_level2", 256, 128, 3, 1, 76, 120, True),
    ("dec_level1", 128, 64, 3, 1, 152, 240, True),
    ("dec_level0", 128, 64, 3, 1, 304, 480, True),
]
# The embedded preset's narrow net (widths 16-128, one block a stage) on its padded 160 x 240
# image, as in bench_conv2d.cpp (bench_peers.py times them; main() below keeps the paper's).
EMBEDDED_CONV_LAYERS = [
    ("emb_conv1", 3, 16, 7, 1, 160, 240, False),
    ("emb_layer1", 16, 16, 3, 1, 80, 120, False),
    ("emb_layer2_down3x3", 16, 32, 3, 2, 80, 120, False),
    ("emb_layer2_down1x1", 16, 32, 1, 2, 80, 120, False),
    ("emb_layer2", 32, 32, 3, 1, 40, 60, False),
    ("emb_layer3_down3x3", 32, 64, 3, 2, 40, 60, False),
    ("emb_layer3_down1x1", 32, 64, 1, 2, 40, 60, False),
    ("emb_layer3", 64, 64, 3, 1, 20, 30, False),
    ("emb_layer4_down3x3", 64, 128, 3, 2, 20, 30, False),
    ("emb_layer4_down1x1", 64, 128, 1, 2, 20, 30, False),
    ("emb_layer4", 128, 128, 3, 1, 10, 15, False),
    ("emb_dec_level3", 128, 64, 3, 1, 20, 30, True),
    ("emb_dec_level2", 64, 32, 3, 1, 40, 60, True),
    ("emb_dec_level1", 32, 16, 3, 1, 80, 120, True),
    ("emb_dec_level0", 32, 16, 3, 1, 160, 240, True),
]
# (role, ci, co, h, w): ConvTranspose2d 2x2 stride 2, with bias, input h x w.
CONVT_LAYERS = [
    ("dec_up3", 512, 256, 19, 30),
    ("dec_up2", 256, 128, 38, 60),
    ("dec_up1", 128, 64, 76, 120),
    ("dec_up0", 64, 64, 152, 240),
]
EMBEDDED_CONVT_LAYERS = [
    ("emb_dec_up3", 128, 64, 10, 15),
    ("emb_dec_up2", 64, 32, 20, 30),
    ("emb_dec_up1", 32, 16, 40, 60),
    ("emb_dec_up0", 16, 16, 80, 120),
]


def conv_name(role, ci, co, k, s, h, w):
    return f"{k}x{k}_{ci}to{co}_s{s}_1x{ci}x{h}x{w}_{role}"


def convt_name(role, ci, co, h, w):
    return f"2x2_{ci}to{co}_s2_1x{ci}x{h}x{w}_{role}"


def time_it(fn, min_seconds, min_runs):
    """Milliseconds of each run after two warm-up runs: at least min_runs and min_seconds."""
    fn()
    fn()
    times = []
    start = time.perf_counter()
    while len(times) < min_runs or time.perf_counter() - start < min_seconds:
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return times


def make_case(kind, spec, backward):
    """A closure running one forward (and backward) pass, and its FLOP count."""
    torch.manual_seed(1)
    if kind == "conv":
        role, ci, co, k, s, h, w, has_bias = spec
        x = torch.rand(1, ci, h, w) * 2 - 1
        wt = torch.rand(co, ci, k, k) * 2 - 1
        b = torch.rand(co) * 2 - 1 if has_bias else None
        ho, wo = (h + 2 * (k // 2) - k) // s + 1, (w + 2 * (k // 2) - k) // s + 1
        flops = 2.0 * co * ho * wo * ci * k * k
        op = lambda x_, w_, b_: F.conv2d(x_, w_, b_, stride=s, padding=k // 2)
    else:
        role, ci, co, h, w = spec
        x = torch.rand(1, ci, h, w) * 2 - 1
        wt = torch.rand(ci, co, 2, 2) * 2 - 1
        b = torch.rand(co) * 2 - 1
        flops = 2.0 * h * w * ci * co * 4
        op = lambda x_, w_, b_: F.conv_transpose2d(x_, w_, b_, stride=2)
    if not backward:
        def run():
            with torch.no_grad():
                op(x, wt, b)
        return run, flops
    x.requires_grad_(True)
    wt.requires_grad_(True)
    if b is not None:
        b.requires_grad_(True)
    dy = torch.rand_like(op(x, wt, b).detach()) * 2 - 1

    def run():
        x.grad = wt.grad = None
        if b is not None:
            b.grad = None
        op(x, wt, b).backward(dy)
    return run, 3.0 * flops


def blas_library():
    torch.mm(torch.rand(8, 8), torch.rand(8, 8))
    try:
        with open("/proc/self/maps") as f:
            libs = {line.split()[-1] for line in f if "blas" in line.lower() and ".so" in line}
        return ", ".join(sorted(libs)) or "unknown"
    except OSError:
        return "unknown"


def load_ours(path):
    """{(pass, name, threads): real_time ms} from a bench_kernels JSON (the fastest repetition)."""
    with open(path) as f:
        doc = json.load(f)
    out = {}
    pat = re.compile(r"BM_(Conv2d|ConvTranspose2d)(Forward|ForwardBackward)/(.+)/threads:(\d+)")
    for b in doc.get("benchmarks", []):
        if b.get("run_type", "iteration") != "iteration":
            continue
        m = pat.match(b["run_name"] if "run_name" in b else b["name"])
        if not m:
            continue
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        key = (m.group(2), m.group(3), int(m.group(4)))
        ms = b["real_time"] * unit
        out[key] = min(out.get(key, ms), ms)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", default="1,2", help="thread counts (default 1,2)")
    ap.add_argument("--min-seconds", type=float, default=1.0, help="timing per case (default 1 s)")
    ap.add_argument("--min-runs", type=int, default=5)
    ap.add_argument("--filter", default="", help="regex on the case name")
    ap.add_argument("--native", action="store_true", help="also time PyTorch's im2col + BLAS path (mkldnn off)")
    ap.add_argument("--ours", help="bench_kernels JSON to put beside PyTorch's figures")
    ap.add_argument("--json", help="write the results here (default: stdout after the table)")
    args = ap.parse_args()

    ours = load_ours(args.ours) if args.ours else {}
    backends = [("onednn", True)] + ([("native", False)] if args.native else [])
    cases = [("conv", l, conv_name(l[0], *l[1:7])) for l in CONV_LAYERS]
    cases += [("convt", l, convt_name(*l)) for l in CONVT_LAYERS]
    results = []
    header = f"{'op pass':31s} {'shape':48s} {'thr':>3s} {'backend':7s} {'torch ms':>9s} {'GFLOP/s':>8s}"
    if ours:
        header += f" {'ours ms':>8s} {'ours/torch':>10s}"
    print(f"torch {torch.__version__}, BLAS: {blas_library()}, mkldnn available: {torch.backends.mkldnn.is_available()}")
    print(header)
    for backward in (False, True):
        pname = "ForwardBackward" if backward else "Forward"
        for kind, spec, name in cases:
            if args.filter and not re.search(args.filter, name):
                continue
            for threads in [int(t) for t in args.threads.split(",")]:
                torch.set_num_threads(threads)
                for backend, mkldnn in backends:
                    torch.backends.mkldnn.enabled = mkldnn
                    run, flops = make_case(kind, spec, backward)
                    times = time_it(run, args.min_seconds, args.min_runs)
                    best, med = min(times), statistics.median(times)
                    op = "Conv2d" if kind == "conv" else "ConvTranspose2d"
                    row = {"op": op, "pass": pname, "shape": name, "threads": threads, "backend": backend,
                           "min_ms": best, "median_ms": med, "gflops": flops / best * 1e-6, "runs": len(times)}
                    line = f"{op + ' ' + pname:31s} {name:48s} {threads:3d} {backend:7s} {best:9.2f} {row['gflops']:8.1f}"
                    mine = ours.get((pname, name, threads))
                    if mine is not None:
                        row["ours_ms"] = mine
                        line += f" {mine:8.2f} {mine / best:10.2f}"
                    print(line, flush=True)
                    results.append(row)
    torch.backends.mkldnn.enabled = True
    doc = {"torch": torch.__version__, "blas": blas_library(), "results": results}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1)
    else:
        json.dump(doc, sys.stdout, indent=1)
        print()


if __name__ == "__main__":
    main()
