"""The binding's numbers against the CLI's CSV, bit for bit (each CSV number is the
shortest text that reads back to the same float, so Python's float() recovers it)."""

import math

import numpy as np

import sleeper_spacing as sp
from conftest import cli_csv, cli_floats


def same_bits(a, b):
    """Equal floats, NaN equal to NaN (an empty CSV cell)."""
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_receptance_equals_cli_exact_and_modal():
    for method in ("exact", "modal"):
        header, cols = cli_csv(
            "receptance", "--sleepers", 84, "--at", 25.1, "--from", 20,
            "--fmin", 500, "--fmax", 700, "--df", 2.5, "--method", method,
        )
        assert header == ["frequency_hz", "re_m_per_n", "im_m_per_n", "abs_m_per_n"]
        f = np.array(cli_floats(cols["frequency_hz"]))
        r = sp.receptance(f, sleepers=84, at=25.1, from_=20, method=method)
        assert r.dtype == np.complex128 and r.shape == f.shape
        assert list(r.real) == cli_floats(cols["re_m_per_n"])
        assert list(r.imag) == cli_floats(cols["im_m_per_n"])
        # |z| as Rust computes it (libm hypot, as Python's abs of a complex; numpy's own
        # hypot can differ in the last bit)
        assert [abs(complex(z)) for z in r] == cli_floats(cols["abs_m_per_n"])
        # the grid helper gives the CLI's frequencies
        assert list(sp.frequency_grid(500, 700, 2.5, allow_zero=True)) == list(f)


def test_psd_equals_cli():
    header, cols = cli_csv(
        "psd", "--sleepers", 84, "--speed", 80, "--load", "AW0", "--fmin", 500, "--fmax", 900,
        "--df", 4,
    )
    assert header == ["frequency_hz", "psd_m2_per_hz"]
    f = sp.frequency_grid(500, 900, 4)
    assert list(f) == cli_floats(cols["frequency_hz"])
    g = sp.psd(f, sleepers=84, speed_kmh=80, load="AW0")
    assert g.dtype == np.float64
    assert list(g) == cli_floats(cols["psd_m2_per_hz"])


def test_psd_of_a_study_model_equals_cli():
    study = "studies/paper.toml"
    _, cols = cli_csv(
        "psd", "--study", study, "--sleepers", 80, "--speed", 60, "--load", "AW3",
        "--fmin", 600, "--fmax", 640, "--at", 24.0,
    )
    m = sp.Model.from_toml(study)
    g = sp.psd(sp.frequency_grid(600, 640), sleepers=80, speed_kmh=60, load="AW3", at=24.0, model=m)
    assert list(g) == cli_floats(cols["psd_m2_per_hz"])


def compare_columns(py_cols, header, cli_cols):
    assert list(py_cols) == header
    for h in header:
        got, want = py_cols[h], cli_cols[h]
        assert len(got) == len(want), h
        for g, w in zip(got, want):
            if isinstance(g, str):
                assert g == w, h
            elif w in ("true", "false"):
                assert bool(g) == (w == "true"), h
            else:
                assert same_bits(g, float(w) if w != "" else float("nan")), (h, g, w)


def test_sweep_equals_cli():
    args = ["--sleepers", "80..83", "--speeds", "40..80:20", "--loads", "AW0,AW3", "--df", 5]
    header, cols = cli_csv("sweep", *args)
    py = sp.sweep(sleepers=range(80, 84), speeds=[40, 60, 80], loads=["AW0", "AW3"], df=5)
    compare_columns(py, header, cols)
    assert py["sleepers"].dtype == np.int64 and list(py["sleepers"]) == [80, 81, 82, 83]
    # the command line's range texts are taken as given
    same = sp.sweep(sleepers="80..83", speeds="40..80:20", loads="AW0,AW3", df=5)
    compare_columns(same, header, cols)


def test_sound_power_a_sweep_equals_cli():
    """The noise statistic (the worst A-weighted sound power, dB(A) re 1 pW) from Python
    equals the CLI's sweep, to the bit."""
    args = ["--sleepers", "90..91", "--speeds", "80", "--loads", "AW3",
            "--statistic", "sound-power-a"]
    header, cols = cli_csv("sweep", *args)
    py = sp.sweep(sleepers=range(90, 92), speeds=[80], loads=["AW3"], statistic="sound-power-a")
    compare_columns(py, header, cols)
    assert list(py["statistic_unit"]) == ["db_a_re_1pw", "db_a_re_1pw"]


def test_paper_sweep_equals_cli():
    """The paper's sweep (studies/paper.toml: 70..95, 5..80 km/h, AW0–AW3), to the bit."""
    header, cols = cli_csv("sweep", "--study", "studies/paper.toml")
    py = sp.sweep(study="studies/paper.toml")
    compare_columns(py, header, cols)
    peak = np.array(cli_floats(cols["worst_peak_m2_per_hz"]))
    assert np.all(np.abs(py["worst_peak_m2_per_hz"] - peak) <= 1e-12 * np.abs(peak))


def test_structure_and_decay_equal_cli():
    header, cols = cli_csv("structure", "--sleepers", 84, "--load", "AW3", "--speed", 80)
    compare_columns(sp.structure(sleepers=84, load="AW3", speed_kmh=80), header, cols)
    header, cols = cli_csv("decay", "--sleepers", 84, "--positions", 9)
    d = sp.decay(sleepers=84, positions=9)
    assert list(d) == header
    for h in header:
        for g, w in zip(d[h], cols[h]):
            # the CSV rounds to 6 decimals (band_hz as is); the binding keeps full precision
            assert (w == "" and math.isnan(g)) or (h == "band_hz" and float(w) == g) or f"{g:.6f}" == w


def test_noise_equals_cli():
    header, cols = cli_csv("noise", "--sleepers", 91, "--speed", 80, "--load", "AW3")
    compare_columns(sp.noise(sleepers=91, speed_kmh=80, load="AW3"), header, cols)


def test_optimise_equals_cli_json():
    import json

    args = ["--sleepers", "80..82", "--speeds", "60,80", "--loads", "AW0", "--df", 5, "--top", 1]
    _, out, _ = cli_run_json(args)
    py = sp.optimise(sleepers=[80, 81, 82], speeds=[60, 80], loads="AW0", df=5, top=1)
    assert py == json.loads(out)


def cli_run_json(args):
    from conftest import run_cli

    return run_cli("optimise", *args, "--json")


WHEEL_BANDS = [(0.1, 2.0), (0.05, -1.0), (0.025, -5.0), (0.0125, -9.0), (0.00625, -13.0)]


def test_psd_with_wheel_roughness_equals_cli_and_exceeds_the_rail_alone(tmp_path):
    """[model.wheel_roughness] passes through the model dict: the PSD with it is the CLI's
    (the same key in a study file) and larger than the rail's alone at every frequency."""
    bands = ", ".join(f"{{ wavelength_m = {w}, level_db = {l} }}" for w, l in WHEEL_BANDS)
    study = tmp_path / "wheel.toml"
    study.write_text(f'[model.wheel_roughness]\nkind = "third_octave"\nbands = [{bands}]\n')
    _, cols = cli_csv(
        "psd", "--study", study, "--sleepers", 84, "--speed", 80, "--load", "AW0",
        "--fmin", 500, "--fmax", 900, "--df", 4,
    )
    m = sp.Model.from_dict({
        "wheel_roughness": {
            "kind": "third_octave",
            "bands": [{"wavelength_m": w, "level_db": l} for w, l in WHEEL_BANDS],
        }
    })
    f = sp.frequency_grid(500, 900, 4)
    g = sp.psd(f, sleepers=84, speed_kmh=80, load="AW0", model=m)
    plain = sp.psd(f, sleepers=84, speed_kmh=80, load="AW0")
    assert list(g) == cli_floats(cols["psd_m2_per_hz"])
    assert all(a > b for a, b in zip(g, plain))
