"""Prints the table of docs/stability.md section 4: python docs/scripts/stability_table.py"""

import numpy as np

import vibroimpact as vi
from vibroimpact.analysis import (
    delayed_spectrum,
    find_periodic_orbit,
    floquet_multipliers,
    measured_contraction,
    paper_characteristic,
)

orb0 = find_periodic_orbit(vi.preset("paper-1dof"))
print("| q | p | paper formula | impact map | piece A | piece B | rate | simulation |")
for p, q in ((0, 0), (0, -0.01), (0, -0.05), (0, 0.02), (0.3, -0.02)):
    m = vi.preset("paper-1dof", p=p, q=q)
    orb = find_periodic_orbit(m, guess=orb0)
    ds = delayed_spectrum(orb, N=24)
    t0 = orb.t[0] + 5 * orb.period
    tr = vi.simulate(
        m,
        t0 + 50 * orb.period,
        t_start=t0,
        history=orb,
        x0=[m.s],
        v0=[orb.y_plus[0][1] + 1e-6],
        rtol=1e-13,
        atol=1e-16,
    )
    print(
        f"| {q} | {p} | {paper_characteristic(m).abs_gamma:.6f} | "
        f"{np.abs(floquet_multipliers(orb)).max():.6f} | {ds.radius['A']:.6f} | "
        f"{ds.radius['B']:.6f} | {ds.rate:.6f} | {measured_contraction(tr, orb):.6f} |"
    )
