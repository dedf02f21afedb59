"""Markdown tables of a bench_peers.py JSON: each case's time on both sides (min of the runs,
ms) and ours / theirs.

    python3 peers/bench_table.py bench/results/peers_torch2_loaded.json
"""
import json
import re
import sys


def main(path):
    d = json.load(open(path))
    h = d["host"]
    print(f"Host: {h.get('cpu', '?')}, ISA {' '.join(h.get('isa', []))}; torch {h['torch']} "
          f"(CPU capability {h['torch_cpu_capability']}, oneDNN {h['mkldnn']}), spconv {h.get('spconv', '-')}; "
          f"2 threads each; load average {h['loadavg_start'][0]:.1f} at the start, {h['loadavg_end'][0]:.1f} at the end.\n")
    conv = d["torch"].get("conv2d", {})
    ours = d["ours"].get("conv2d", {})
    if conv:
        print("| conv2d shape | fwd ours | fwd torch | ratio | fwd+bwd ours | fwd+bwd torch | ratio | "
              "input grad ours / torch (ratio) | weight grad ours / torch (ratio) |\n|---|---|---|---|---|---|---|---|---|")
        for name, t in conv.items():
            row = [name]
            for p in ("Forward", "ForwardBackward"):
                o = next((v for k, v in ours.items()
                          if re.match(rf"BM_Conv(2d|Transpose2d){p}/{re.escape(name)}/threads:2", k)), None)
                row += [f"{o:.2f}" if o else "-", f"{t[p]['min_ms']:.2f}", f"{o / t[p]['min_ms']:.2f}" if o else "-"]
            for k in ("InputGrad", "WeightGrad"):  # ours / torch where both have it, else torch's alone
                o = next((v for kk, v in ours.items() if re.match(rf"BM_Conv2d{k}/{re.escape(name)}/threads:2", kk)), None)
                row += [(f"{o:.2f} / {t[k]['min_ms']:.2f} ({o / t[k]['min_ms']:.2f})" if o else f"{t[k]['min_ms']:.2f}")
                        if k in t else "-"]
            print("| " + " | ".join(row) + " |")
        print()
    sp, pt, osp = d["torch"].get("sparse", {}), d["torch"].get("sparse_plain_torch", {}), d["ours"].get("sparse", {})
    if osp:
        print("| sparse conv (bench-scan, 20,079 voxels) | ours | spconv | ours / spconv | plain torch | "
              "ours / plain torch |\n|---|---|---|---|---|---|")
        for name, o in osp.items():
            key = re.sub(r"^BM_|/frame:0|/threads:2|/tile:0|/real_time", "", name)
            if "tile" in key:
                continue
            s, p = sp.get(key, {}), pt.get(key, {})
            cell = lambda r: f"{r['min_ms']:.2f}" if "min_ms" in r else ("fails (needs CUDA)" if "error" in r else "-")
            print(f"| {key} | {o:.3f} | {cell(s)} | {o / s['min_ms']:.3f} | " if "min_ms" in s else
                  f"| {key} | {o:.3f} | {cell(s)} | - | ", end="")
            print(f"{cell(p)} | {o / p['min_ms']:.3f} |" if "min_ms" in p else f"{cell(p)} | - |")
        print()
    nets, onets = d["torch"].get("nets", {}), d["ours"].get("nets", {})
    if nets:
        print(f"| paper preset's network, whole | ours | PyTorch (comac_nets.py) | ours / torch |\n|---|---|---|---|")
        pats = {"UNetResNet34_302x480 forward": "BM_UNet2D_Forward/net:0/threads:2/at_points:0",
                "UNetResNet34_302x480 train step": "BM_UNet2D_TrainStep/net:0/threads:2/at_points:0",
                "UNetSCN forward": "BM_UNetSCNForward/frame:0/threads:2/tape:0",
                "UNetSCN train step": "BM_UNetSCNTrainStep/frame:0/threads:2"}
        for key, pat in pats.items():
            o = next((v for k, v in onets.items() if k.startswith(pat)), None)
            t = nets[key]["min_ms"]
            print(f"| {key} | {o:.1f} | {t:.1f} | {o / t:.2f} |" if o else f"| {key} | - | {t:.1f} | - |")
        if "UNetSCN forward, rulebooks prebuilt" in nets:
            print(f"| UNetSCN forward, torch's rulebooks built beforehand | - | "
                  f"{nets['UNetSCN forward, rulebooks prebuilt']['min_ms']:.1f} | - |")
        print()
    frames = [(p, d["torch"][f"frame_{p}"]["min_ms"]) for p in ("embedded", "paper") if f"frame_{p}" in d["torch"]]
    if frames:
        print("| whole CoMAC frame, s2s frame 0 | ours | PyTorch reference (plain-torch sparse convs) | ratio |\n"
              "|---|---|---|---|")
        for p, t in frames:
            o = next(iter(d["ours"].get(f"frame_{p}", d["ours"].get("frame", {})).values()))
            print(f"| {p} | {o:.1f} | {t:.1f} | {o / t:.3f} |")

if __name__ == "__main__":
    main(sys.argv[1])
