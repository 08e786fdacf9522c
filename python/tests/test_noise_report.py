"""run_study with a [noise] study: the report's noise table has the columns of `noise`, and at
the worst case each row names (speed and load; the car positions are the study's) they equal
the binding's `noise` bit for bit."""

import csv
import math

import sleeper_spacing as sp

NOISE_COLUMNS = [
    "band_hz", "rail_velocity_integral_m3_per_s2", "rail_velocity_m2_per_s2",
    "decay_db_per_m", "sigma_rail", "rail_lw_db", "rail_lw_decay_db", "sleeper_lw_db",
    "total_lw_db", "total_lwa_db", "worst_speed_kmh", "worst_load", "worst_position_offset_m",
    "worst_vehicle",
]


def test_run_study_noise_table_equals_noise(tmp_path):
    study = {
        "name": "noise-py",
        "envelope": {"speeds_kmh": [60.0, 80.0], "loads": ["AW0", "AW3"], "positions": 2,
                     "certify": 0, "refine": False},
        "search": {"sleepers": [90, 91], "top": 2},
        "noise": {"band_hz": [630.0, 1600.0]},
    }
    s = sp.run_study(study, tmp_path)
    assert s["finished"] == ["noise-py"]
    with open(tmp_path / "noise-py" / "tables" / "all_noise.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    assert header[:2] == ["rank", "sleepers"]
    assert header[2:16] == NOISE_COLUMNS
    assert header[16:] == ["a_weighting_db"]
    assert sorted({r["sleepers"] for r in rows}) == ["90", "91"]
    for n in ("90", "91"):
        mine = [r for r in rows if r["sleepers"] == n]
        case = mine[0]
        py = sp.noise(sleepers=int(n), speed_kmh=float(case["worst_speed_kmh"]),
                      load=case["worst_load"], study=study)
        assert list(py) == NOISE_COLUMNS
        for h in NOISE_COLUMNS:
            assert len(py[h]) == len(mine), h
            for g, r in zip(py[h], mine):
                if isinstance(g, str):
                    assert g == r[h], (n, h)
                    continue
                w = float(r[h]) if r[h] != "" else float("nan")
                assert (math.isnan(g) and math.isnan(w)) or float(g) == w, (n, h, g, w)
