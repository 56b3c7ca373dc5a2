"""Practical convergence: Lagrangian viscous Burgers runs next to the derived orders.

The particle code (:mod:`symsph.simulate`) measures; this study puts its numbers beside
the derivation's (:func:`symsph.orders`), which is why it lives above both.
"""

from __future__ import annotations

import time

from ..analysis.dispersion import orders
from ..simulate.diffusion import SCHEMES, burgers, order_in_K, order_in_phi
from ..simulate.particles import as_kernel

__all__ = ["PRACTICAL_FLOW", "practical_orders"]

#: The flow of the practical-convergence study: moderate nonlinearity, smooth to t_end.
PRACTICAL_FLOW = dict(U=0.5, nu=0.1, t_end=0.1)


def practical_orders(kernels=("wendland_c4", "wendland_c4_ho4"), schemes=SCHEMES, quick=False, progress=None):
    """Orders in practice for each (scheme, kernel), next to the derived ones (plain data).

    Order in ``1/K`` at ``phi = 1/32`` (``K = 4 ... 32``: four resolutions), order in ``phi`` at
    ``K = 16`` (``n = 64 ... 1024``, self-convergence: four differences), and the error with
    random initial disorder of 0.1 and 0.3 ``dx`` at ``K = 16``, ``n = 256``.  ``quick`` drops the
    finest runs (two resolutions in ``K``, two differences in ``phi``).
    """
    Ks = [4, 8] if quick else [4, 8, 16, 32]
    ns = [64, 128, 256] if quick else [64, 128, 256, 512, 1024]
    flow = PRACTICAL_FLOW
    rows = []
    start = time.perf_counter()
    for kern in kernels:
        for scheme in schemes:
            derived = orders(scheme, kern)
            in_K = order_in_K(scheme, kern, phi=1 / 32, Ks=Ks, **flow)
            in_phi = order_in_phi(scheme, kern, K=16, n_particles=ns, **flow)
            regular = burgers(scheme, kern, K=16, n_particles=256, **flow).error_max
            disorder = {
                str(p): burgers(scheme, kern, K=16, n_particles=256, perturb=p, seed=1, **flow).error_max
                for p in (0.1, 0.3)
            }
            rows.append(
                {
                    "scheme": scheme,
                    "kernel": as_kernel(kern).name,
                    "derived": {
                        "order_phi": derived.order_phi,
                        "order_phi_generic": derived.order_phi_generic,
                        "order_K": derived.order_K,
                        "unconditional": derived.unconditional,
                    },
                    "order_in_K": in_K,
                    "order_in_phi": in_phi,
                    "disorder": {
                        "K": 16,
                        "n_particles": 256,
                        "regular_error_max": regular,
                        "perturbed_error_max": disorder,
                    },
                }
            )
            if progress:
                progress(
                    f"[{time.perf_counter() - start:6.1f} s] {scheme} x {kern}: order in 1/K "
                    f"{in_K['local_orders'][-1]:.2f} (derived {derived.order_K}), in phi "
                    f"{in_phi['local_orders'][-1]:.2f} (derived {derived.order_phi}/{derived.order_phi_generic})"
                )
    return {"flow": flow, "quick": quick, "rows": rows}
