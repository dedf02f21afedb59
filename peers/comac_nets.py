"""The networks of comac's presets in PyTorch, read from our checkpoint's tensors by name.

Written from the layer descriptions in comac/models/unet_resnet.h and unet_scn.h (xMUDA's
UNetResNet34 and UNetSCN), not from our kernels:

- Net2D: the image padded right/bottom to a multiple of 16, a ResNet encoder (7x7 stem, BN,
  ReLU, max-pool 3x3/2 pad 1, BasicBlocks), a decoder per level (ConvT 2x2/2 + BN + ReLU,
  concat [skip, up], conv 3x3 + BN + ReLU; the last conv without BN/ReLU), features read at
  the points' pixels, a linear head. BN on the input's own statistics (eps 1e-5).
- Net3D: voxels of scale s (c = floor(p s - min(p s)), kept when 0 <= c < full_scale), the
  mean of the points' features per voxel (all 1 here), a submanifold 3x3x3 input conv, a
  UNet of levels with [BN + ReLU, SubM] blocks, stride-2 conv down / deconv up, channel
  concat [skip, up], BN + ReLU out (BN eps 1e-4), each point its voxel's row, a linear head.

The sparse convs are plain torch (gather rows, GEMM, index_add into the output), from a
rulebook built here from the voxel coordinates by sorted-key lookup (np.searchsorted on the
packed keys): spconv 2.3's CPU path cannot give us our exact sites (its SparseConv3d output
sites and kernel offset order differ from SparseConvNet's) nor a backward on CPU for every
op, so the reference does not depend on it (peers/bench_sparse.py times spconv itself).
"""
import math

import numpy as np
import torch
import torch.nn.functional as F

# Keys as in sparse_conv/coords.h: lexicographic (x, y, z) order; coordinates are >= 0 here.
_SX, _SY = 1 << 36, 1 << 18


def pack(c):
    c = c.astype(np.int64)
    return c[:, 0] * _SX + c[:, 1] * _SY + c[:, 2]


def unpack(k):
    return np.stack([k // _SX, (k // _SY) % (1 << 18), k % (1 << 18)], 1)


class Params:
    """The tensors of one network under a prefix, as torch leaves (requires_grad)."""

    def __init__(self, tensors, prefix, grad=True):
        self.p = {}
        for name, v in tensors.items():
            if name.startswith(prefix + ".") and v.dtype == np.float32:
                key = name[len(prefix) + 1:]
                if "running_" in key:
                    continue
                self.p[key] = torch.tensor(v, requires_grad=grad)

    def __getitem__(self, k):
        return self.p[k]

    def has(self, k):
        return k in self.p


# ---------------------------------------------------------------------------------- 2D ---

def bn2d(P, name, x, eps=1e-5):
    return F.batch_norm(x, None, None, P[name + ".weight"], P[name + ".bias"], training=True, momentum=0.0, eps=eps)


def basic_block(P, pre, x, stride):
    out = F.relu(bn2d(P, pre + ".bn1", F.conv2d(x, P[pre + ".conv1.weight"], stride=stride, padding=1)))
    out = bn2d(P, pre + ".bn2", F.conv2d(out, P[pre + ".conv2.weight"], padding=1))
    if P.has(pre + ".downsample.0.weight"):
        x = bn2d(P, pre + ".downsample.1", F.conv2d(x, P[pre + ".downsample.0.weight"], stride=stride))
    return F.relu(out + x)


def net2d_forward(P, image, pixels, last_conv_at_pixels=False):
    """image [3, H, W] float, pixels [N, 2] (row, col) -> (features [N, w0], logits [N, C]).

    last_conv_at_pixels: the last 3x3 conv evaluated at the pixels only (an unfold there and a
    matrix product, as comac's Net2D runs it) instead of on the whole map and read there: the
    same function, what FLOP counters then count (peers/flops_check.py)."""
    H, W = image.shape[1], image.shape[2]
    Hp, Wp = (H + 15) // 16 * 16, (W + 15) // 16 * 16
    x = F.pad(image[None], (0, Wp - W, 0, Hp - H))
    e = [F.relu(bn2d(P, "net.bn1", F.conv2d(x, P["net.conv1.weight"], padding=3)))]
    x = F.max_pool2d(e[0], 3, 2, 1)
    for s in range(4):
        b = 0
        while P.has(f"net.layer{s + 1}.{b}.conv1.weight"):
            x = basic_block(P, f"net.layer{s + 1}.{b}", x, 2 if (s > 0 and b == 0) else 1)
            b += 1
        if s < 3:
            e.append(x)
    px = torch.as_tensor(pixels, dtype=torch.long)
    for s in (3, 2, 1, 0):
        d = f"net.dec{s}"
        up = F.conv_transpose2d(x, P[d + ".up.weight"], P[d + ".up.bias"], stride=2)
        x = torch.cat([e[s], F.relu(bn2d(P, d + ".up_bn", up))], 1)
        w, b = P[d + ".conv.weight"], P[d + ".conv.bias"]
        if s == 0 and last_conv_at_pixels:
            cols = F.unfold(x, 3, padding=1)[0][:, px[:, 0] * x.shape[3] + px[:, 1]]  # [Ci 9, N]
            feats = (w.reshape(w.shape[0], -1) @ cols).t() + b
            return feats, F.linear(feats, P["head.weight"], P["head.bias"])
        x = F.conv2d(x, w, b, padding=1)
        if s > 0:
            x = F.relu(bn2d(P, d + ".conv_bn", x))
    feats = x[0][:, px[:, 0], px[:, 1]].t().contiguous()
    return feats, F.linear(feats, P["head.weight"], P["head.bias"])


def round_half_away(v):
    return int(math.floor(v + 0.5)) if v >= 0 else -int(math.floor(-v + 0.5))


def resized_view(image, pixels, s):
    """comac/methods/common/views.cpp's resize: bilinear (half-pixel centres, PyTorch's
    align_corners=False), size llround(n s); pixel (r, c) -> (r H' / H, c W' / W) floored."""
    H, W = image.shape[1], image.shape[2]
    h2, w2 = round_half_away(H * s), round_half_away(W * s)
    img = F.interpolate(image[None], size=(h2, w2), mode="bilinear", align_corners=False)[0]
    px = np.asarray(pixels, dtype=np.int64)
    return img, np.stack([px[:, 0] * h2 // H, px[:, 1] * w2 // W], 1)


# ---------------------------------------------------------------------------------- 3D ---

class Level:
    """The sites of one level: sorted packed keys and their coordinates."""

    def __init__(self, keys):
        self.keys = keys
        self.coords = unpack(keys)
        self.n = len(keys)

    def find(self, k):
        """Index of each key of k in this level, -1 where absent."""
        i = np.searchsorted(self.keys, k)
        i = np.minimum(i, self.n - 1)
        return np.where(self.keys[i] == k, i, -1)


class Rulebooks:
    """Every level's submanifold pairs and every level pair's down pairs, for one cloud."""

    def __init__(self, keys, levels):
        self.levels = [Level(keys)]
        for _ in range(levels - 1):
            child = self.levels[-1]
            self.levels.append(Level(np.unique(pack(child.coords >> 1))))
        self.subm = []
        for lv in self.levels:
            pairs = []
            for k in range(27):
                d = (k // 9 - 1, (k // 3) % 3 - 1, k % 3 - 1)
                nb = lv.find(_pack_signed(lv.coords + np.array(d)))
                ok = nb >= 0
                pairs.append((torch.as_tensor(np.nonzero(ok)[0]), torch.as_tensor(nb[ok])))
            self.subm.append(pairs)
        self.down = []
        for l in range(levels - 1):
            child, parent = self.levels[l], self.levels[l + 1]
            par = parent.find(pack(child.coords >> 1))
            o = (child.coords[:, 0] & 1) * 4 + (child.coords[:, 1] & 1) * 2 + (child.coords[:, 2] & 1)
            self.down.append([(torch.as_tensor(np.nonzero(o == j)[0]), torch.as_tensor(par[o == j]))
                              for j in range(8)])


def _pack_signed(c):
    """Keys of coordinates that may be -1 (a neighbour below the grid): such a key matches no
    site, so they map to -1 (never a valid key)."""
    k = pack(np.maximum(c, 0))
    return np.where((c < 0).any(1), -1, k)


def subm_conv(x, W, pairs, n):
    """out[a] += x[a + d_k] @ W[k] over the 27 offsets (k = (dx+1) 9 + (dy+1) 3 + (dz+1))."""
    out = x.new_zeros((n, W.shape[2]))
    for k, (a, b) in enumerate(pairs):
        if len(a):
            out = out.index_add(0, a, x[b] @ W[k])
    return out


def down_conv(x, W, pairs, n_parent):
    """Kernel 2, stride 2: out[parent] += x[child] @ W[o], o = (x&1) 4 + (y&1) 2 + (z&1)."""
    out = x.new_zeros((n_parent, W.shape[2]))
    for o, (child, parent) in enumerate(pairs):
        if len(child):
            out = out.index_add(0, parent, x[child] @ W[o])
    return out


def up_conv(y, W, pairs, n_child):
    """The transposed conv on the same map: out[child] += y[parent] @ W[o]."""
    out = y.new_zeros((n_child, W.shape[2]))
    for o, (child, parent) in enumerate(pairs):
        if len(child):
            out = out.index_add(0, child, y[parent] @ W[o])
    return out


def bnrelu3d(P, name, x):
    return F.relu(F.batch_norm(x, None, None, P[name + ".bn.weight"], P[name + ".bn.bias"], training=True,
                               momentum=0.0, eps=1e-4))


def voxelize(points, scale, full_scale):
    """-> (sorted unique keys, voxel index of each point or -1)."""
    p = points[:, :3].astype(np.float64) * float(np.float32(scale))
    c = np.floor(p - p.min(0))
    inside = ((c >= 0) & (c < full_scale)).all(1)
    keys = pack(np.where(inside[:, None], c, 0).astype(np.int64))
    uniq = np.unique(keys[inside])
    pv = np.full(len(points), -1, dtype=np.int64)
    pv[inside] = np.searchsorted(uniq, keys[inside])
    return uniq, pv


def count_levels(P):
    L = 1
    while P.has("net.unet" + ".inner" * L + ".pre0.conv.weight"):
        L += 1
    return L


def net3d_forward(P, points, scale, full_scale, rb=None):
    """points [N, 4] float32 numpy -> (features [N, m], logits [N, C], rulebooks)."""
    keys, pv = voxelize(points, scale, full_scale)
    if rb is None:
        rb = Rulebooks(keys, count_levels(P))

    def level(x, l, pre):
        x = subm_conv(bnrelu3d(P, pre + ".pre0.bn", x), P[pre + ".pre0.conv.weight"], rb.subm[l], rb.levels[l].n)
        if not P.has(pre + ".down.weight"):
            return x
        y = down_conv(bnrelu3d(P, pre + ".down_bn", x), P[pre + ".down.weight"], rb.down[l], rb.levels[l + 1].n)
        y = level(y, l + 1, pre + ".inner")
        y = up_conv(bnrelu3d(P, pre + ".up_bn", y), P[pre + ".up.weight"], rb.down[l], rb.levels[l].n)
        x = torch.cat([x, y], 1)
        return subm_conv(bnrelu3d(P, pre + ".post0.bn", x), P[pre + ".post0.conv.weight"], rb.subm[l],
                         rb.levels[l].n)

    x = torch.ones((len(keys), P["net.input_conv.weight"].shape[1]))
    x = subm_conv(x, P["net.input_conv.weight"], rb.subm[0], len(keys))
    x = bnrelu3d(P, "net.output_bn", level(x, 0, "net.unet"))
    pvt = torch.as_tensor(pv)
    feats = torch.where((pvt >= 0)[:, None], x[pvt.clamp(min=0)], torch.zeros(()))
    return feats, F.linear(feats, P["head.weight"], P["head.bias"]), rb


def rotated_points(points, degrees):
    """views.cpp: x, y rotated about z in double, back to float32."""
    a = degrees * math.pi / 180.0
    c, s = math.cos(a), math.sin(a)
    out = points.copy()
    x, y = points[:, 0].astype(np.float64), points[:, 1].astype(np.float64)
    out[:, 0] = (c * x - s * y).astype(np.float32)
    out[:, 1] = (s * x + c * y).astype(np.float32)
    return out
