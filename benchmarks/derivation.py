"""Benchmark the main job and the first answers: cold and warm ``derive-orders``, the import,
and the first float evaluation in a fresh process, with ratios measured in the same run.

* import    -- ``import symsph`` against ``import sympy, numpy`` (median of fresh processes)
* first     -- first ``dispersion(s, k).multiplier(...)`` in a fresh process, warm cache
               (the time after the import)
* cold      -- ``derive-orders`` with an empty cache and the default ``--jobs`` (all pairs,
               orders and stability), and what dominates it: the orders and stability
               blocks timed one by one in one process (CPU seconds)
* warm      -- the same command again

Prints the times and ratios and writes ``benchmarks/results/derivation.json``.

    python benchmarks/derivation.py [--quick]
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def fresh(code, env=None, repeat=5):
    """Median wall time of ``python -c code`` in fresh processes."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, env=env, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def first_evaluation(env, repeat=5):
    code = (
        "import time, symsph; d = symsph.dispersion('difference', 'wendland_c4'); t = time.perf_counter(); "
        "d.multiplier(20.0, 0.25); print(time.perf_counter() - t)"
    )
    out = []
    for _ in range(repeat):
        proc = subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True)
        out.append(float(proc.stdout.strip()))
    return statistics.median(out)


def derive_orders(args, env):
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "symsph.studies.cli", "--quiet", *args], check=True, env=env, stdout=subprocess.DEVNULL
    )
    return time.perf_counter() - start


def breakdown(env, quick):
    """CPU seconds of every orders and stability block, one process, empty cache."""
    code = f"""
import json, time, symsph
from symsph.analysis.dispersion import orders
from symsph.analysis.stability import analyse_stability
schemes = ["difference"] if {quick} else list(symsph.SCHEMES)
rows = []
for s in schemes:
    for k in symsph.KERNELS:
        t = time.process_time(); orders(s, k); t1 = time.process_time(); analyse_stability(s, k)
        rows.append([s, k, t1 - t, time.process_time() - t1])
print(json.dumps(rows))
"""
    proc = subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True)
    return json.loads(proc.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one scheme only (for smoke tests)")
    parser.add_argument("--out", default=str(HERE / "results" / "derivation.json"))
    args = parser.parse_args()
    subset = ["--scheme", "difference"] if args.quick else []
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = dict(os.environ, SYMSPH_CACHE_DIR=str(tmp / "cold"))
        env.pop("SYMSPH_NO_CACHE", None)
        results["import_sympy_numpy_s"] = fresh("import sympy, numpy")
        results["import_symsph_s"] = fresh("import symsph")
        results["ratio_import_symsph_over_sympy_numpy"] = results["import_symsph_s"] / results["import_sympy_numpy_s"]
        results["cold_s"] = derive_orders(subset, env)
        results["warm_s"] = derive_orders(subset, env)
        results["ratio_cold_over_warm"] = results["cold_s"] / results["warm_s"]
        results["first_multiplier_warm_cache_s"] = first_evaluation(env)
        rows = breakdown(dict(os.environ, SYMSPH_NO_CACHE="1"), args.quick)
        results["cpu_orders_s"] = sum(r[2] for r in rows)
        results["cpu_stability_s"] = sum(r[3] for r in rows)
        results["slowest_blocks"] = sorted(
            [{"block": f"orders {r[0]} x {r[1]}", "cpu_s": r[2]} for r in rows]
            + [{"block": f"stability {r[0]} x {r[1]}", "cpu_s": r[3]} for r in rows],
            key=lambda b: -b["cpu_s"],
        )[:8]
    results["jobs"] = os.cpu_count()
    results["pairs"] = "difference only" if args.quick else "all schemes x all kernels"
    results["machine"] = {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()}
    for key, value in results.items():
        if isinstance(value, float):
            print(f"{key:40s} {value:10.3f}")
    for b in results["slowest_blocks"]:
        print(f"  {b['block']:45s} {b['cpu_s']:8.2f} s CPU")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
