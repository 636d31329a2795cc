#!/usr/bin/env python3
"""Guest instruction counts without TCG plugins, and the same count on x86 with callgrind.

qemu-user (Debian's has no plugins) logs each translated block's guest instructions
(-d in_asm) and, with block chaining off (-d nochain), every execution of a block (-d exec).
Instructions executed = sum over executions of the block's instruction count. The log goes
through a FIFO, so nothing is written to disk. On x86 the count is callgrind's Ir total.

  app/bench/insn_count.py qemu [--top N] -- qemu-aarch64 PROGRAM ARGS...
  app/bench/insn_count.py callgrind [--top N] -- PROGRAM ARGS...
  app/bench/insn_count.py frontend --bench BUILD/app/bench/kestrel-bench [--emulator qemu-aarch64]
                               [--frames N] [--top N]
The frontend mode counts each pipeline of `kestrel-bench frontend` on the same rendered frames
(rendering, start-up and loading not counted) and prints the ratios paper / kestrel and
lfl / kestrel. Under qemu: one run, split by the bench's region markers (kestrel_insn_region_*,
called before each pipeline's frame). With callgrind: `--only P` for P = kestrel, paper, lfl,
each minus `--only none` (frames rendered, nothing run).
--top N lists where the instructions went: under qemu the main binary's symbols and the shared
libraries (by their load address, from the guest loader's LD_DEBUG=files), per region; with
callgrind its functions.
"""
import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile
import threading


def count_qemu(cmd, top=0, regions=None):
    """cmd: the qemu-user command line (emulator first). Returns (instructions, top list,
    {region: instructions}). With regions = PREFIX, executing a block of the main binary's symbol
    PREFIX<name> switches the region counted to <name> (before the first: "start")."""
    with tempfile.TemporaryDirectory() as d:
        fifo = os.path.join(d, "log")
        os.mkfifo(fifo)
        # LD_DEBUG=files: the guest's loader names each shared library with its load address
        # (on stderr), so blocks outside the main binary are attributed to their library.
        full = [cmd[0], "-d", "in_asm,exec,nochain", "-D", fifo, "-E", "LD_DEBUG=files"] + cmd[1:]
        errf = open(os.path.join(d, "stderr"), "w+")
        proc = subprocess.Popen(full, stdout=subprocess.DEVNULL, stderr=errf)
        size = {}      # block start pc (16 hex digits) -> guest instructions in the block
        name = {}      # block start pc -> symbol (main binary only)
        per_pc = collections.defaultdict(collections.Counter)  # region -> block pc -> instructions
        per_region = collections.Counter()
        region = "start"
        cur = per_pc[region]
        marker = {}    # block start pc -> region name it switches to, or None
        prefix = regions.encode() if regions else None
        total = 0
        unknown = 0
        with open(fifo, "rb", buffering=1 << 20) as f:
            try:  # a larger pipe: qemu flushes its log after every line
                import fcntl
                fcntl.fcntl(f.fileno(), 1031, 1 << 20)  # F_SETPIPE_SZ
            except OSError:
                pass
            cur_pc = None
            cur_n = 0
            cur_sym = b""
            for line in f:
                if line.startswith(b"Trace "):
                    if cur_pc is not None:
                        size[cur_pc] = cur_n
                        name[cur_pc] = cur_sym
                        cur_pc = None
                    pc = line.split(b"/", 2)[1]
                    n = size.get(pc)
                    if n is None:
                        unknown += 1
                        continue
                    total += n
                    if prefix is not None:
                        r = marker.get(pc)
                        if r is None:
                            sym = name.get(pc, b"")
                            r = sym[len(prefix):].decode() if sym.startswith(prefix) else ""
                            marker[pc] = r
                        if r and r != region:
                            region = r
                            cur = per_pc[region]
                        per_region[region] += n
                    if top:
                        cur[pc] += n
                elif line.startswith(b"IN:"):
                    if cur_pc is not None:
                        size[cur_pc] = cur_n
                        name[cur_pc] = cur_sym
                    cur_pc, cur_n, cur_sym = None, 0, line[3:].strip()
                elif line.startswith(b"0x"):
                    if cur_pc is None:
                        cur_pc = b"%016x" % int(line.split(b":", 1)[0], 16)
                    cur_n += 1
        rc = proc.wait()
        errf.seek(0)
        libs = []  # (base, end, name)
        lib = None
        for line in errf:
            m = re.search(r"file=(\S+) \[", line)
            if m:
                lib = os.path.basename(m.group(1))
            m = re.search(r"base: (0x[0-9a-f]+)\s+size: (0x[0-9a-f]+)", line)
            if m and lib:
                b = int(m.group(1), 16)
                libs.append((b, b + int(m.group(2), 16), lib))
                lib = None
        errf.close()
        if rc != 0:
            sys.exit(f"{' '.join(full)}: exit {rc}")
        if unknown:
            print(f"warning: {unknown} executions of blocks never seen translated", file=sys.stderr)
        def label(pc):
            s = name.get(pc, b"").decode(errors="replace")
            if s:
                return s
            a = int(pc, 16)
            for b, e, lib in libs:
                if b <= a < e:
                    return lib
            return "0x%x" % a
        rows = {}
        for r, c in per_pc.items():
            by = collections.Counter()
            for pc, n in c.items():
                by[label(pc)] += n
            rows[r] = by.most_common(top)
        if prefix is None:
            rows = rows.get("start", [])
        return total, rows, dict(per_region)


def count_callgrind(cmd, top=0):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "cg.out")
        full = ["valgrind", "--tool=callgrind", "--callgrind-out-file=" + out] + cmd
        subprocess.run(full, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        total = None
        with open(out) as f:
            for line in f:
                if line.startswith(("summary:", "totals:")):
                    total = int(line.split()[1])
        rows = []
        if top:
            ann = subprocess.run(["callgrind_annotate", "--threshold=100", out], check=True,
                                 capture_output=True, text=True).stdout
            for line in ann.splitlines():
                m = re.match(r"\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(.*)", line)
                if m and "PROGRAM TOTALS" not in line:
                    rows.append((m.group(2), int(m.group(1).replace(",", ""))))
            rows = rows[:top]
        return total, rows


def count(args, prog_args, top):
    if args.emulator:
        return count_qemu([args.emulator] + prog_args, top)
    return count_callgrind(prog_args, top)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["qemu", "callgrind", "frontend"])
    ap.add_argument("--top", type=int, default=0)
    ap.add_argument("--bench", help="kestrel-bench (frontend mode)")
    ap.add_argument("--emulator", help="qemu-user binary (frontend mode; without it: callgrind)")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--features", type=int, default=500)
    argv = sys.argv[1:]
    cut = argv.index("--") if "--" in argv else len(argv)
    args = ap.parse_args(argv[:cut])
    cmd = argv[cut + 1:]
    if args.mode == "qemu":
        total, rows, _ = count_qemu(cmd, args.top)
    elif args.mode == "callgrind":
        total, rows = count_callgrind(cmd, args.top)
    else:
        if not args.bench:
            ap.error("frontend needs --bench")
        bench = [args.bench, "frontend", "--frames", str(args.frames), "--features", str(args.features)]
        if args.emulator:
            # One run; the bench's region markers split the count by pipeline.
            total, rows, reg = count_qemu([args.emulator] + bench, args.top, "kestrel_insn_region_")
            own = {p: reg.get(p, 0) for p in ("kestrel", "paper", "lfl")}
            print(f"{' '.join([args.emulator] + bench)}: {total:,d} instructions; by region:")
            for r, n in sorted(reg.items()):
                print(f"  {r:8s} {n:>14,d}")
                for sym, k in rows.get(r, []):
                    print(f"    {k:>14,d}  {sym}")
        else:
            # callgrind: each pipeline alone minus none (frames rendered, nothing run).
            res = {}
            for p in ("none", "kestrel", "paper", "lfl"):
                res[p] = count_callgrind(bench + ["--only", p], args.top if p != "none" else 0)
                print(f"callgrind {' '.join(bench)} --only {p:8s} {res[p][0]:>14,d} instructions", flush=True)
                for sym, n in res[p][1]:
                    print(f"    {n:>14,d}  {sym}")
            own = {p: res[p][0] - res["none"][0] for p in ("kestrel", "paper", "lfl")}
        print(f"{args.frames} frames, {args.features} features, instructions of each pipeline:")
        for p in ("kestrel", "paper", "lfl"):
            print(f"  {p:8s} {own[p]:>14,d}")
        print(f"  paper / kestrel {own['paper'] / own['kestrel']:.2f}x   lfl / kestrel {own['lfl'] / own['kestrel']:.2f}x")
        return
    print(f"{total:,d} instructions")
    for s, n in rows:
        print(f"  {n:>14,d}  {s}")


if __name__ == "__main__":
    main()
