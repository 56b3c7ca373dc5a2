"""Benchmark the symbolic derivation: cold full table, warm full table, single request.

Each measurement runs ``derive-orders`` in a fresh process (so the in-memory
cache cannot help) against a disk cache directory created for this run:

* cold   -- empty cache, all schemes x kernels (serial and with --jobs 2)
* warm   -- same cache, everything already derived
* single -- one (scheme, kernel) with an empty cache

Prints the times and their ratios and writes ``benchmarks/results/derivation.json``.

    python benchmarks/derivation.py [--quick]
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run(args, cache_dir):
    env = dict(os.environ, SYMSPH_CACHE_DIR=str(cache_dir))
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "symsph.studies.cli", "--quiet", "--json"] + args,
                   check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one scheme only (for smoke tests)")
    parser.add_argument("--out", default=str(HERE / "results" / "derivation.json"))
    args = parser.parse_args()
    subset = ["--scheme", "difference"] if args.quick else []
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        results["import_only_s"] = run(["--scheme", "difference", "--kernel", "wendland_c2"], tmp / "warmup")
        results["import_only_s"] = run(["--scheme", "difference", "--kernel", "wendland_c2"], tmp / "warmup")
        results["single_cold_s"] = run(["--scheme", "brookshaw", "--kernel", "wendland_c4", "--jobs", "1"],
                                       tmp / "single")
        results["cold_serial_s"] = run(subset + ["--jobs", "1"], tmp / "serial")
        results["cold_parallel_s"] = run(subset + ["--jobs", "2"], tmp / "parallel")
        results["warm_s"] = run(subset, tmp / "parallel")
    results["ratio_cold_serial_over_warm"] = results["cold_serial_s"] / results["warm_s"]
    results["ratio_cold_serial_over_parallel"] = results["cold_serial_s"] / results["cold_parallel_s"]
    results["ratio_cold_serial_over_single"] = results["cold_serial_s"] / results["single_cold_s"]
    results["pairs"] = "difference only" if args.quick else "all schemes x all kernels"
    results["machine"] = {"python": platform.python_version(), "cpus": os.cpu_count(),
                          "platform": platform.platform()}
    for key, value in results.items():
        if isinstance(value, float):
            print(f"{key:34s} {value:10.2f}")
    print("(warm and import_only are whole-process times: most of it is importing SymPy)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
