"""Make ``measured.csv``: a measured-style wind record for the examples (reproducible).

It is not a measurement: a seeded turbulent wind from :func:`swse_opt.wind.stochastic_wind`
(mean 11 m/s, IEC 61400-1 class A normal turbulence, Kaimal spectrum, 80 m hub height, seed
2026) sampled the way a wind logger writes it: nominally every 0.25 s with a timestamp jitter of
up to +-30 ms, speeds rounded to 0.01 m/s, and two dropouts (no rows for 1.5 s around 40 s and
1 s around 87 s) that the reader bridges by linear interpolation. Run
``python make_wind_csv.py`` to write it again, byte for byte.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from swse_opt.wind import stochastic_wind

DURATION_S = 120.0
DT_S = 0.25
SEED = 2026
GAPS_S = ((40.0, 41.5), (87.0, 88.0))


def make_rows():
    """Rows ``(t_s, v_mps)`` of the example record."""
    wind = stochastic_wind(DURATION_S, dt_s=0.05, mean_mps=11.0, turbulence_class="A",
                           hub_height_m=80.0, seed=SEED)
    rng = np.random.default_rng(SEED)
    t = np.arange(0.0, DURATION_S + DT_S / 2, DT_S)
    t[1:-1] += rng.uniform(-0.03, 0.03, t.size - 2)   # logger jitter; first and last exact
    keep = np.ones(t.size, bool)
    for a, b in GAPS_S:
        keep &= ~((t > a) & (t < b))
    t = t[keep]
    return [(f"{ti:.3f}", f"{vi:.2f}") for ti, vi in zip(t, wind.at(t), strict=True)]


def main(out: str | Path = Path(__file__).with_name("measured.csv")) -> Path:
    """Write the record to ``out`` (default: ``measured.csv`` beside this script)."""
    out = Path(out)
    lines = ["t_s,v_mps"] + [",".join(r) for r in make_rows()]
    out.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")
    return out


if __name__ == "__main__":
    print(f"wrote {main(*sys.argv[1:])}")
