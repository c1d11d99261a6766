"""The Python module gives the command line's numbers, to the last bit."""

import json
import math

import numpy as np
import pytest

import geardyn
from conftest import ROOT
from geardyn_test_util import csv_cells


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_paper_case_columns_equal_the_cli_npy_bit_for_bit(cli, paper_toml, tmp_path):
    cli("run", paper_toml, "--out", tmp_path, "--format", "npy", "-q")
    table = np.load(tmp_path / "timeseries.npy")
    names = (tmp_path / "timeseries.columns.txt").read_text().split()
    r = geardyn.run(geardyn.load_case(paper_toml))
    assert r.columns == names
    assert len(r.t) == table.shape[0] == 9200
    for j, name in enumerate(names):
        assert r[name].dtype == np.float64
        assert np.array_equal(bits(r[name]), bits(table[:, j])), name


def test_paper_case_summary_equals_the_cli_summary_json(cli, paper_toml, tmp_path):
    cli("run", paper_toml, "--out", tmp_path, "-q")
    want = json.loads((tmp_path / "summary.json").read_text())
    got = geardyn.run(paper_toml).summary
    for s in (want, got):
        assert s["solver"].pop("wall_time_s") > 0
    assert got == want


def test_the_readme_one_liner_prints_the_cli_p2p(cli, paper_toml, tmp_path):
    cli("run", paper_toml, "--out", tmp_path, "-q")
    want = json.loads((tmp_path / "summary.json").read_text())["dte"]["p2p"]
    r = geardyn.run(geardyn.load_case(str(paper_toml)))
    assert repr(r.summary["dte"]["p2p"]) == repr(want)


def test_spectrum_and_poincare_equal_the_cli_files(cli, paper_toml, tmp_path):
    cli("run", paper_toml, "--out", tmp_path, "-q")
    r = geardyn.run(paper_toml)
    for name, table in (("spectrum", r.spectrum), ("poincare", r.poincare)):
        lines = (tmp_path / f"{name}.csv").read_text().splitlines()
        assert list(table) == lines[0].split(",")
        for col, cells in csv_cells(lines).items():
            got = table[col]
            if isinstance(got, list):
                assert got == cells
            else:
                want = np.array([float(c) if c else math.nan for c in cells])
                assert np.array_equal(bits(got), bits(want)), (name, col)


def test_drivetrain_columns_are_named_per_element(cli, tmp_path):
    case = ROOT / "cases" / "two-stage.toml"
    cli("run", case, "--out", tmp_path, "--format", "npy", "-q")
    names = (tmp_path / "timeseries.columns.txt").read_text().split()
    table = np.load(tmp_path / "timeseries.npy")
    r = geardyn.run(case)
    assert r.columns == names
    meshes = [n[len("dte."):] for n in names if n.startswith("dte.")]
    assert len(meshes) == 2
    for j, name in enumerate(names):
        assert np.array_equal(bits(r[name]), bits(table[:, j])), name
    with pytest.raises(KeyError, match="not a column"):
        r["dte"]  # two meshes: ambiguous
    assert r[f"dte.{meshes[0]}"] is r[f"dte.{meshes[0]}"]


def test_sweep_equals_the_cli_points_csv(cli, paper_toml, tmp_path):
    sets = {"simulation.duration": 0.01, "simulation.transient": 0.005}
    args = ["sweep", paper_toml, "--param", "load.input_speed_rpm", "--from", 2000, "--to", 4000,
            "--steps", 5, "--direction", "both", "--no-plots", "--out", tmp_path, "-q"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    cli(*args)
    values = [2000.0 + 2000.0 * i / 4 for i in range(5)]
    s = geardyn.sweep(paper_toml, "load.input_speed_rpm", values, direction="both",
                      threads=2, **sets)
    for name, table in (("points", s.points), ("poincare", s.poincare)):
        lines = (tmp_path / f"{name}.csv").read_text().splitlines()
        header = lines[0].split(",")
        assert list(table) == header
        cols = csv_cells(lines)
        for col in header:
            got = table[col]
            if isinstance(got, list):
                assert got == cols[col], (name, col)
            else:
                want = np.array([float(c) if c else math.nan for c in cols[col]])
                assert np.array_equal(bits(got), bits(want)), (name, col)
    assert s["direction"] == ["up"] * 5 + ["down"] * 5


def test_modes_equal_geardyn_modes_json(cli, paper_toml):
    want = json.loads(cli("modes", paper_toml, "--json").stdout)
    got = geardyn.modes(paper_toml)
    assert got == want
    assert got["modes"][1]["frequency_hz"] > 0


def test_stiffness_equals_the_cli_csv(cli, tmp_path):
    case = ROOT / "cases" / "paper-energy.toml"
    cli("stiffness", case, "--samples", 64, "--out", tmp_path, "-q")
    lines = (tmp_path / "stiffness.csv").read_text().splitlines()
    cols = csv_cells(lines)
    got = geardyn.stiffness(case, samples=64)
    assert list(got) == lines[0].split(",")
    for col, cells in cols.items():
        want = np.array([float(c) if c else math.nan for c in cells])
        assert np.array_equal(bits(got[col]), bits(want)), col
    assert len(got["k_total"]) == 65


def test_a_drivetrain_mesh_stiffness_equals_the_cli_csv(cli, tmp_path):
    case = ROOT / "cases" / "planetary-train.toml"
    cli("stiffness", case, "--mesh", "stage.sp1", "--samples", 64, "--out", tmp_path, "-q")
    lines = (tmp_path / "stiffness.csv").read_text().splitlines()
    cols = csv_cells(lines)
    got = geardyn.stiffness(case, samples=64, mesh="stage.sp1")
    assert list(got) == ["mesh_fraction", "k_total"]
    for col, cells in cols.items():
        assert np.array_equal(bits(got[col]), bits(np.array([float(c) for c in cells]))), col
    for mesh, needle in [(None, "name the mesh to draw with mesh="), ("stage.sp9", "there is no mesh")]:
        with pytest.raises(geardyn.CaseError, match=needle):
            geardyn.stiffness(case, samples=64, mesh=mesh)


def test_paper_study_equals_the_cli_study(cli, tmp_path):
    cli("paper", "--out", tmp_path / "cli", "-q")
    study = geardyn.paper(out=tmp_path / "py")
    assert len(study["claims"]) == 3
    csvs = sorted(p.name for p in (tmp_path / "cli").glob("*.csv"))
    assert len(csvs) >= 5
    for name in csvs:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    report = (tmp_path / "cli" / "report.md").read_text()
    for claim in study["claims"]:
        text = claim["verdict"].replace("_", " ")  # serialised snake_case
        assert text in ("holds", "holds approximately", "does not hold")
        assert text in report


def test_runout_case_has_te_equal_to_the_cli(cli, paper_toml, tmp_path):
    sets = {"pinion.runout": 2e-5, "simulation.duration": 0.02}
    args = ["run", paper_toml, "--out", tmp_path, "--format", "npy", "-q"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    cli(*args)
    names = (tmp_path / "timeseries.columns.txt").read_text().split()
    table = np.load(tmp_path / "timeseries.npy")
    r = geardyn.run(paper_toml, **sets)
    assert r.columns == names and names[names.index("dte_rate") + 1] == "te"
    for j, name in enumerate(names):
        assert np.array_equal(bits(r[name]), bits(table[:, j])), name
    # The encoder TE swings with the runout (±20 µm); the elastic DTE barely sees it.
    assert np.ptp(r["te"]) > 2 * 2e-5 * 0.9


SIGNALS = [
    "simulation.signal_sample_rate=20000",
    "simulation.housing_frequencies=[3000]",
    "simulation.housing_damping_ratios=[0.05]",
    "simulation.housing_gains=[0.2]",
    "simulation.accelerations=true",
    "simulation.noise_rms=0.5",
    "simulation.noise_seed=7",
    "simulation.indicators=true",
]


def test_signal_columns_and_indicators_equal_the_cli_files(cli, paper_toml, tmp_path):
    sets = [a for s in SIGNALS for a in ("--set", s)]
    cli("run", paper_toml, "--out", tmp_path, "--format", "npy", "-q", *sets)
    table = np.load(tmp_path / "timeseries.npy")
    names = (tmp_path / "timeseries.columns.txt").read_text().split()
    overrides = {k: json.loads(v) for k, v in (s.split("=", 1) for s in SIGNALS)}
    r = geardyn.run(geardyn.load_case(paper_toml, set=overrides))
    assert r.columns == names and names[-1] == "accel.housing"
    assert len(r.t) == table.shape[0] == 1600
    for j, name in enumerate(names):
        assert np.array_equal(bits(r[name]), bits(table[:, j])), name
    assert r.indicators == json.loads((tmp_path / "indicators.json").read_text())
    assert r.indicators["channel"] == "accel.housing"


def test_planetary_train_and_set_equal_the_cli(cli, tmp_path):
    """A planetary train (motor → set → parallel stage → load): every column, the load sharing
    and the typed modes of the set alone are the CLI's."""
    case = ROOT / "cases" / "planetary-train.toml"
    cli("run", case, "--out", tmp_path, "--format", "npy", "-q")
    names = (tmp_path / "timeseries.columns.txt").read_text().split()
    table = np.load(tmp_path / "timeseries.npy")
    r = geardyn.run(case)
    assert r.columns == names
    for j, name in enumerate(names):
        assert np.array_equal(bits(r[name]), bits(table[:, j])), name
    want = json.loads((tmp_path / "summary.json").read_text())["planetary"]
    assert r.summary["planetary"] == want
    assert abs(want["stage"]["load_sharing_factor"] - 1.0) < 1e-3
    alone = ROOT / "cases" / "planetary.toml"
    modes = geardyn.modes(alone)
    assert modes == json.loads(cli("modes", alone, "--json").stdout)
    kinds = [m["type"] for m in modes["modes"]]
    assert (kinds.count("rotational"), kinds.count("translational"), kinds.count("planet")) == (6, 12, 3)
    with pytest.raises(geardyn.CaseError, match=r"\[motors.NAME\]"):
        geardyn.run(alone)


def test_ste_equals_the_cli_csv_and_json(cli, tmp_path):
    case = ROOT / "cases" / "paper-energy.toml"
    cli("ste", case, "--set", "pinion.accuracy_grade=6", "--samples", 16, "--no-plots",
        "--out", tmp_path, "-q")
    got = geardyn.ste(case, samples=16, set={"pinion.accuracy_grade": 6})
    for name in ("ste", "ste_spectrum"):
        lines = (tmp_path / f"{name}.csv").read_text().splitlines()
        for col, cells in csv_cells(lines).items():
            if col == "pairs_in_contact":
                assert got.pairs_in_contact.tolist() == [int(c) for c in cells]
            else:
                want = np.array([float(c) for c in cells])
                assert np.array_equal(bits(getattr(got, col)), bits(want)), (name, col)
    assert got.summary == json.loads((tmp_path / "ste.json").read_text())
    # The hunting-tooth period of 23/47 teeth, 16 samples per mesh cycle.
    assert got.period_mesh_cycles == 1081
    assert len(got.ste) == 1081 * 16
    # The spectrum's bin at one mesh order is the summary's first mesh harmonic.
    assert got.mesh_order[1081] == 1.0
    assert got.amplitude[1081] == got.mesh_harmonics[0]
