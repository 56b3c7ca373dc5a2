"""
Reading the report
==================

``symsph-report`` writes ``reports/orders.json`` beside the PDF: one record per scheme and
kernel, the same as ``derive-orders --json``. This tutorial reads it and shows what the
fields mean.
"""

# %%
import json
from pathlib import Path

here = Path.cwd()
path = next(p / "reports" / "orders.json" for p in (here, *here.parents) if (p / "reports" / "orders.json").exists())
records = json.loads(path.read_text())
print(len(records), "records; fields:", ", ".join(sorted(records[0])[:12]), "...")

# %%
# ``order_phi`` is the order in ``phi = dx/h`` on integer lattices (the minimum over the
# residue classes of ``N = 1/phi``), ``order_phi_generic`` off them, ``order_K`` the order
# in ``1/K`` of the continuum error; ``unconditional`` says whether ``M -> 1`` for
# ``phi -> 0`` at any fixed ``K`` without a coupling of the two limits.
for r in records:
    if r["kernel"] == "wendland_c4":
        print(
            f"{r['scheme']:11s} order_phi={r['order_phi']} generic={r['order_phi_generic']} "
            f"order_K={r['order_K']} unconditional={r['unconditional']} stable={r.get('stable')}"
        )
