#!/usr/bin/env python3
"""The inner loops of compiled kernels, from `objdump -d` of an object file: for every function,
each innermost loop (a backward branch whose body holds no other backward branch) that does
vector multiply-adds, with its instruction mix and its stack accesses. A register tile that
fits its registers has no stack access in its inner loop; a spilled one loads and stores
accumulators there.

  scripts/tile_asm.py OBJDUMP OBJECT [FUNCTION_SUBSTRING ...]

Reads AArch64 (fmla vN.4s) and 32-bit ARM NEON (vfma.f32 / vmla.f32 on q registers); x86
(vfmadd*ps, mulps/addps) too, for a side-by-side look; and RISC-V's scalar fmadd.s (RV64GC has
no vector unit: there a tile is scalar accumulators in the 32 FP registers).
"""
import re
import subprocess
import sys

VECTOR_FMA = re.compile(r"^(fmla|vfma\.f32|vmla\.f32|vfmadd\d+ps|vfnmadd\d+ps|mulps|vmulps|fmadd\.s)$")
STACK = re.compile(r"\[sp\b|\(%rsp\)|\[sp,|\bsp\]|\(sp\)")
# AArch64 b.cond, ARM/Thumb-2 bcond with an optional .n/.w width, cbz/cbnz, x86 jcc; RISC-V's
# bltu/bgeu/bnez/beqz/... (its bne, blt, bge are ARM's spellings too).
BRANCH = re.compile(r"^(b|b\.\w+|b(ne|eq|lt|gt|le|ge|hi|ls|cc|cs|lo|hs|mi|pl)?(\.[nw])?|cbn?z(\.[nw])?|j\w+|"
                    r"b(ltu|geu|nez|eqz|lez|gez|ltz|gtz|gtu|leu))$")


def functions(lines):
    name, body = None, []
    for line in lines:
        m = re.match(r"^([0-9a-f]+) <(.*)>:$", line)
        if m:
            if name:
                yield name, body
            name, body = m.group(2), []
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m and name:
            body.append((int(m.group(1), 16), m.group(2), m.group(3)))
    if name:
        yield name, body


def target_of(op, args):
    m = re.search(r"\b([0-9a-f]+) <", args)  # "128 <f(...)+0x128>": the address before the symbol
    return int(m.group(1), 16) if m else None


def inner_loops(body):
    index = {a: i for i, (a, _, _) in enumerate(body)}
    back = []
    for i, (a, op, args) in enumerate(body):
        if BRANCH.match(op):
            t = target_of(op, args)
            if t is not None and t <= a and t in index:
                back.append((index[t], i))
    for s, e in back:
        if not any(s <= s2 and e2 <= e and (s2, e2) != (s, e) for s2, e2 in back):
            yield body[s:e + 1]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    objdump, obj, wanted = sys.argv[1], sys.argv[2], sys.argv[3:]
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", "-C", obj], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    for name, body in functions(out):
        if wanted and not any(w in name for w in wanted):
            continue
        for loop in inner_loops(body):
            fma = sum(1 for _, op, _ in loop if VECTOR_FMA.match(op))
            if not fma:
                continue
            stack = sum(1 for _, _, args in loop if STACK.search(args))
            mix = {}
            for _, op, _ in loop:
                mix[op] = mix.get(op, 0) + 1
            top = ", ".join(f"{op} {n}" for op, n in sorted(mix.items(), key=lambda kv: -kv[1])[:6])
            short = re.sub(r"\(anonymous namespace\)::|comac::|std::", "", name)
            short = short if len(short) < 110 else short[:107] + "..."
            print(f"{short}\n  loop at {loop[0][0]:#x}: {len(loop)} instructions, {fma} vector multiply-adds, "
                  f"{stack} stack accesses ({top})")


if __name__ == "__main__":
    main()
