"""The worst pinch of a linear-spring DEM case: a small parcel caught head-on between a
frozen parcel and a heavy one landing on it.

    .venv/bin/python docs/pinch.py [--k 3e5] [--e 0.3] [--heavy-kg 5.1] [--small-kg 0.08] [--small-r 0.02625]

Integrates the three-body line (heavy parcel, small parcel, frozen parcel of infinite mass)
with the engine's linear spring–dashpot, F = k_n·δ + 2|β|·sqrt(k_n·m*)·v_n (β from e, as
charging/dem_setup.py), no tension, and prints the largest overlap of each contact over
the small parcel's radius for impact speeds 4–8 m/s.  The defaults are mio-1to3's: the
largest coke parcel at 7× (5.1 kg), the smallest (0.08 kg, 26.25 mm), e = 0.3.  A contact
overlapping more than `dem.overlap_guard` × the smaller radius stops the run.
"""

from __future__ import annotations

import argparse
import math


def peak_overlaps(v_m_s: float, k_n: float, e: float, heavy_kg: float, small_kg: float) -> tuple[float, float]:
    """Largest overlaps [m] (heavy–small, small–frozen) of the head-on pinch at speed v."""
    beta = abs(math.log(e)) / math.sqrt(math.log(e) ** 2 + math.pi ** 2)
    m1 = heavy_kg * small_kg / (heavy_kg + small_kg)
    eta1, eta2 = 2.0 * beta * math.sqrt(k_n * m1), 2.0 * beta * math.sqrt(k_n * small_kg)
    t_c = math.pi * math.sqrt(small_kg / k_n)
    dt = t_c / 2000.0
    xb, vb, xs, vs = 0.0, v_m_s, 0.0, 0.0      # the small parcel touches both at t = 0
    worst1 = worst2 = 0.0
    for _ in range(2_000_000):
        d1, d2 = xb - xs, xs
        f1 = max(k_n * d1 + eta1 * (vb - vs), 0.0) if d1 > 0.0 else 0.0
        f2 = max(k_n * d2 + eta2 * vs, 0.0) if d2 > 0.0 else 0.0
        vb -= f1 / heavy_kg * dt
        vs += (f1 - f2) / small_kg * dt
        xb += vb * dt
        xs += vs * dt
        worst1, worst2 = max(worst1, d1), max(worst2, d2)
        if vb < 0.0 and d1 < 0.0:
            break
    return worst1, worst2


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--k", type=float, default=3e5, help="normal stiffness k_n [N/m]")
    ap.add_argument("--e", type=float, default=0.3, help="restitution")
    ap.add_argument("--heavy-kg", type=float, default=5.1)
    ap.add_argument("--small-kg", type=float, default=0.08)
    ap.add_argument("--small-r", type=float, default=0.02625, help="the small parcel's radius [m]")
    a = ap.parse_args()
    print(f"k_n = {a.k:g} N/m, e = {a.e}, {a.heavy_kg} kg onto {a.small_kg} kg (R = {a.small_r} m) on a frozen parcel")
    for v in (4.0, 5.0, 6.0, 7.0, 8.0):
        w1, w2 = peak_overlaps(v, a.k, a.e, a.heavy_kg, a.small_kg)
        print(f"  {v:.0f} m/s: overlap / R_small  heavy-small {w1 / a.small_r:.3f}, small-frozen {w2 / a.small_r:.3f}")
