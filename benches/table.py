#!/usr/bin/env python3
"""Prints the performance table rows (README, docs/performance.md) from criterion's saved samples.

Criterion measures each of its (typically 100) samples as one batch of many iterations;
per sample the time per iteration is times[i] / iters[i]. The table gives the median, the
99th percentile and the maximum of those per-sample means, in nanoseconds or microseconds.
Usage: python3 benches/table.py [target/criterion] [bench-name-substring ...]
"""
import json
import pathlib
import sys


def fmt(ns: float) -> str:
    if ns >= 1e9:
        return f"{ns / 1e9:.2f} s"
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.0f} ns"


def main() -> None:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    filters = sys.argv[2:]
    print("| benchmark | median | p99 | max |")
    print("|---|---|---|---|")
    for sample in sorted(root.glob("**/new/sample.json")):
        name = str(sample.parent.parent.relative_to(root))
        if filters and not any(f in name for f in filters):
            continue
        d = json.loads(sample.read_text())
        per = sorted(t / i for t, i in zip(d["times"], d["iters"]))
        n = len(per)
        med = per[n // 2] if n % 2 else 0.5 * (per[n // 2 - 1] + per[n // 2])
        p99 = per[min(n - 1, int(round(0.99 * (n - 1))))]
        print(f"| `{name}` | {fmt(med)} | {fmt(p99)} | {fmt(per[-1])} |")


if __name__ == "__main__":
    main()
