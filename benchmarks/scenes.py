"""Laziness pays: a one-item scene against the full report, both from a cold cache.

Runs (each in a fresh process with an empty cache directory, so nothing is shared):
the one-item scene "order of brookshaw with wendland_c2", a numeric-curve scene (the
seed's Fig. 1, no expansion), and the full report without the PDF.  Prints the
times, the ratio full / one-item, and writes benchmarks/results/scenes.json.

    python benchmarks/scenes.py [--skip-report]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

ONE_ITEM = textwrap.dedent("""
    [scene]
    title = "order of brookshaw with wendland_c2"
    [select]
    schemes = ["brookshaw"]
    kernels = ["wendland_c2"]
    [[output]]
    kind = "orders"
    file = "orders.json"
""")


def timed(args, env):
    t = time.perf_counter()
    subprocess.run(args, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-report", action="store_true")
    parser.add_argument("--out", default=str(HERE / "results" / "scenes.json"))
    args = parser.parse_args()
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene = tmp / "one.toml"
        scene.write_text(ONE_ITEM)
        run = [sys.executable, "-c", "import sys; from symsph.studies.cli import symsph_main; sys.exit(symsph_main())"]

        def env_for(name):
            env = dict(os.environ, SYMSPH_CACHE_DIR=str(tmp / f"cache-{name}"))
            return env

        results["one_item_scene_cold_s"] = timed(
            run + ["run", str(scene), "--out", str(tmp / "o1"), "--quiet"], env_for("one")
        )
        results["one_item_scene_warm_s"] = timed(
            run + ["run", str(scene), "--out", str(tmp / "o1"), "--quiet"], env_for("one")
        )
        results["fig1_scene_cold_s"] = timed(
            run + ["run", str(ROOT / "derivations" / "fig1_seed.toml"), "--out", str(tmp / "o2"), "--quiet"],
            env_for("fig1"),
        )
        print(
            f"one-item scene: cold {results['one_item_scene_cold_s']:.1f} s, "
            f"warm {results['one_item_scene_warm_s']:.1f} s; fig-1 scene cold {results['fig1_scene_cold_s']:.1f} s",
            flush=True,
        )
        if not args.skip_report:
            rep = [
                sys.executable,
                "-m",
                "symsph.studies.report",
                "--out",
                str(tmp / "rep"),
                "--no-pdf",
                "--quiet",
                "--jobs",
                "2",
            ]
            results["full_report_cold_s"] = timed(rep, env_for("report"))
            results["full_report_warm_s"] = timed(rep, env_for("report"))
            results["ratio_full_report_over_one_item"] = (
                results["full_report_cold_s"] / results["one_item_scene_cold_s"]
            )
            print(
                f"full report: cold {results['full_report_cold_s']:.1f} s, warm "
                f"{results['full_report_warm_s']:.1f} s; ratio cold full / one-item = "
                f"{results['ratio_full_report_over_one_item']:.1f}",
                flush=True,
            )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
