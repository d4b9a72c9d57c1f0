"""The Python package against the CLI: the same run, the same checks, the same messages."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import fwt
from conftest import FREE_DECAY, REPO, cli, read_out

DURATION = 60  # s of the 200 s free decay: enough for several pitch periods, quick


@pytest.fixture(scope="module")
def decay() -> fwt.Results:
    """The shortened free decay run in memory from Python."""
    return fwt.run(FREE_DECAY, set={"simulation.duration": DURATION})


@pytest.fixture(scope="module")
def decay_cli(fwt_sim, tmp_path_factory):
    """The same run by `fwt-sim run ... --out DIR --set simulation.duration=60`: the `.out`."""
    out = tmp_path_factory.mktemp("cli")
    p = cli(fwt_sim, "run", str(FREE_DECAY), "--out", str(out), "--quiet",
            "--set", f"simulation.duration={DURATION}")
    assert p.returncode == 0, p.stderr
    return read_out(out / "free_decay_pitch4.out")


def test_results_map_channels_to_arrays_with_units(decay):
    assert decay.channels[0] == "Time"
    assert "PtfmPitch" in decay.channels and "PtfmPitch" in decay
    pitch = decay["PtfmPitch"]
    assert isinstance(pitch, np.ndarray) and pitch.dtype == np.float64
    assert decay.units["PtfmPitch"] == "deg"
    assert decay.units["Time"] == "s"
    n = round(DURATION / 0.05) + 1  # output_dt = 0.05 s, the initial state included
    assert len(decay["Time"]) == n and len(pitch) == n
    assert decay["Time"][-1] == pytest.approx(DURATION)
    assert pitch[0] == pytest.approx(4.0)  # released from 4 deg
    assert abs(pitch[-1]) < 4.0  # decays
    assert decay.files == []  # in memory: nothing written
    assert decay.summary.startswith(f"simulated {DURATION:.2f} s")
    with pytest.raises(KeyError, match="NoSuchChannel"):
        decay["NoSuchChannel"]


def test_to_dataframe(decay):
    df = decay.to_dataframe()
    assert list(df.columns) == decay.channels[1:]
    assert df.index.name == "Time"
    np.testing.assert_array_equal(df["PtfmPitch"].to_numpy(), decay["PtfmPitch"])
    assert df.attrs["units"]["PtfmPitch"] == "deg"


def test_python_run_equals_cli_out_to_its_printed_precision(decay, decay_cli):
    names, units, data, _ = decay_cli
    assert names == decay.channels
    assert units == [decay.units[n] for n in names]
    assert data.shape == (len(decay["Time"]), len(names))
    for k, name in enumerate(names):
        printed = data[:, k]
        # ES15.7E2 keeps 8 significant digits: half a unit of the 8th digit of each value
        # (F10.4 for Time: half of 1e-4 s).
        if name == "Time":
            tol = np.full_like(printed, 0.5e-4)
        else:
            mag = np.floor(np.log10(np.where(printed == 0.0, 1e-300, np.abs(printed))))
            tol = 0.5 * 10.0 ** (mag - 7)
        err = np.abs(decay[name] - printed)
        assert np.all(err <= tol * (1 + 1e-9) + 1e-300), (
            f"{name}: worst |python - .out| = {err.max():.3e} at t = "
            f"{decay['Time'][err.argmax()]:.2f} s"
        )


def test_out_directory_writes_the_cli_files(decay, decay_cli, tmp_path):
    r = fwt.run(FREE_DECAY, set={"simulation.duration": DURATION}, out=tmp_path)
    assert sorted(p.rsplit("/", 1)[-1] for p in r.files) == [
        "free_decay_pitch4.csv", "free_decay_pitch4.mcap", "free_decay_pitch4.out"]
    np.testing.assert_array_equal(r["PtfmPitch"], decay["PtfmPitch"])
    # The data lines of the file written from Python are the CLI's, byte for byte.
    assert read_out(tmp_path / "free_decay_pitch4.out")[3] == decay_cli[3]


def test_check_matches_the_cli(fwt_sim):
    summary = fwt.check(FREE_DECAY, set={"simulation.duration": DURATION})
    p = cli(fwt_sim, "check", str(FREE_DECAY), "--set", f"simulation.duration={DURATION}")
    assert p.returncode == 0, p.stderr
    assert str(summary) == p.stdout.strip()
    assert summary.duration == DURATION and summary.dt == 0.0125
    assert summary.units["PtfmPitch"] == "deg"
    assert "Time" not in summary.channels


def test_unknown_key_raises_with_file_key_and_the_cli_message(fwt_sim):
    with pytest.raises(fwt.CaseError) as e:
        fwt.check(FREE_DECAY, set={"simulation.durration": DURATION})
    message = str(e.value)
    assert str(FREE_DECAY) in message and "durration" in message
    assert e.value.file == str(FREE_DECAY)
    assert "simulation" in e.value.key
    p = cli(fwt_sim, "check", str(FREE_DECAY), "--set", f"simulation.durration={DURATION}")
    assert p.returncode == 1
    assert p.stderr.strip() == f"error: {message}"
    # run raises the same.
    with pytest.raises(fwt.CaseError, match="durration"):
        fwt.run(FREE_DECAY, set={"simulation.durration": DURATION})


def test_wrong_type_in_a_case_file_raises_with_file_and_key(fwt_sim, tmp_path):
    text = FREE_DECAY.read_text().replace("tolerance = 1e-6", 'tolerance = "tight"')
    assert "tight" in text
    case = tmp_path / "bad_type.toml"
    case.write_text(text)
    with pytest.raises(fwt.CaseError) as e:
        fwt.check(case)
    message = str(e.value)
    assert str(case) in message and "integrator.tolerance" in message
    assert (e.value.file, e.value.key) == (str(case), "integrator.tolerance")
    p = cli(fwt_sim, "check", str(case))
    assert p.stderr.strip() == f"error: {message}"


def test_errors_are_fwt_errors():
    assert issubclass(fwt.CaseError, fwt.FwtError) and issubclass(fwt.FwtError, Exception)
    with pytest.raises(fwt.CaseError, match="cannot read"):
        fwt.run(REPO / "cases" / "no_such_case.toml")
    with pytest.raises(fwt.FwtError, match="cannot pass a value of type"):
        fwt.run(FREE_DECAY, set={"simulation.duration": object()})


def test_set_values_are_converted_like_the_command_line():
    s = fwt.check(FREE_DECAY, set={"simulation.duration": "2 min", "simulation.dt": 0.025,
                                   "simulation.outputs": ["out"], "initial.pitch": 3})
    assert (s.duration, s.dt) == (120.0, 0.025)


# --- 2D BVP ---------------------------------------------------------------------------------

BARGE = dict(width=40.0, height=10.0, bottom=-3.718232, reference_point=(0.0, -0.281768))
COARSE_BEM = dict(body_element=1.0, corner_element=0.1, free_surface_element=1.0,
                  far_field_element=8.0, growth=1.15, truncation_distance=30.0, modes=20)
COARSE_STEP = dict(steps=[2, 10, 1], modes=30)


def test_bvp2d_at_a_pose_equals_the_cli_csv(fwt_sim, tmp_path):
    omega = [0.4, 0.8, 1.2]
    pose = (0.0, -2.0, 10.0)
    case = tmp_path / "tilted.toml"
    table = lambda d: "\n".join(f"{k} = {list(v) if isinstance(v, (list, tuple)) else v}"
                                for k, v in d.items())
    case.write_text(
        f"depth = 150.0\nrho = 1025.0\ng = 9.81\nmethods = [\"bem\", \"analytical\"]\n"
        f"omega = {omega}\n[section]\nshape = \"rectangle\"\n{table(BARGE)}\n"
        f"[poses]\nlist = [{list(pose)}]\n[bem]\n{table(COARSE_BEM)}\n"
        f"[analytical]\n{table(COARSE_STEP)}\n")
    p = cli(fwt_sim, "bvp2d", str(case), "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    with open(tmp_path / "out" / "tilted.csv") as f:
        rows = list(csv.DictReader(f))
    section = fwt.Section.rectangle(**BARGE)
    for method, settings in [("bem", COARSE_BEM), ("analytical", COARSE_STEP)]:
        r = fwt.bvp2d(section, pose, omega, depth=150.0, method=method, settings=settings)
        assert r["added_mass"].shape == (3, 3, 3) and r["excitation"].dtype == np.complex128
        mine = [row for row in rows if row["method"] == method]
        assert len(mine) == len(omega)
        for k, row in enumerate(mine):
            assert float(row["omega"]) == pytest.approx(omega[k], rel=1e-9)
            for a, (i, j) in enumerate([(i, j) for i in range(3) for j in range(3)]):
                ij = f"{[1, 3, 5][i]}{[1, 3, 5][j]}"
                # The CSV prints 10 significant digits.
                assert r["added_mass"][k, i, j] == pytest.approx(float(row[f"A{ij}"]), rel=1e-9, abs=1e-9)
                assert r["damping"][k, i, j] == pytest.approx(float(row[f"B{ij}"]), rel=1e-9, abs=1e-9)
            for i, dof in enumerate([1, 3, 5]):
                x = complex(float(row[f"ReX{dof}"]), float(row[f"ImX{dof}"]))
                assert abs(r["excitation"][k, i] - x) <= 1e-9 * abs(x) + 1e-9
    # The two methods check each other on the heave added mass and damping (coarse: 5 %).
    bem = fwt.bvp2d(section, pose, omega, 150.0, "bem", settings=COARSE_BEM)
    step = fwt.bvp2d(section, pose, omega, 150.0, "analytical", settings=COARSE_STEP)
    np.testing.assert_allclose(bem["added_mass"][:, 1, 1], step["added_mass"][:, 1, 1], rtol=0.05)
    assert bem["hydrostatics"]["area"] == pytest.approx(step["hydrostatics"]["area"])


def test_bvp2d_errors():
    section = fwt.Section.rectangle(**BARGE)
    with pytest.raises(fwt.FwtError, match="leaves the body dry"):
        fwt.bvp2d(section, (0.0, 20.0, 0.0), [1.0], 150.0, settings=COARSE_BEM)
    with pytest.raises(fwt.FwtError, match="unknown bem setting `body_elemnt`"):
        fwt.bvp2d(section, (0.0, 0.0, 0.0), [1.0], 150.0, settings={"body_elemnt": 1.0})
    with pytest.raises(fwt.FwtError, match="invalid section polygon"):
        fwt.Section.polygon([(0.0, 0.0), (1.0, 0.0)], (0.0, 0.0))


# --- identification -------------------------------------------------------------------------

def test_ident_recovers_a_known_model():
    # Mass-spring-damper x'' + 0.2 x' + x = u, output 2 x' (the fwt-ident doc example).
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[0.0, 2.0]])
    D = np.zeros((1, 1))
    omega = 0.05 * np.arange(1, 51)
    frf = fwt.freq_response(A, B, C, D, omega)
    assert frf.shape == (50, 1, 1)
    assert frf[19, 0, 0] == pytest.approx(10.0)  # resonance at 1 rad/s: 2i / 0.2i
    m = fwt.ident(omega, frf[:, 0, 0], order=2)
    assert m.A.shape == (2, 2) and m.B.shape == (2, 1) and m.C.shape == (1, 2) and m.D.shape == (1, 1)
    np.testing.assert_allclose(np.abs(m.poles), 1.0, rtol=1e-6)
    np.testing.assert_allclose(m.freq_response(omega), frf, rtol=1e-6, atol=1e-9)
    assert m.entry_errors[0, 0] < 1e-6


def test_ident_errors():
    omega = np.array([0.1, 0.2, 0.3])
    with pytest.raises(fwt.FwtError, match="3 frequencies"):
        fwt.ident(omega, np.ones((4, 1, 1), dtype=complex), order=2)
    with pytest.raises(fwt.FwtError, match="unstable"):
        fwt.ident(omega, np.ones(3, dtype=complex), order=2, unstable="flip")


def test_a_deck_runs_and_reports_its_approximations_like_the_cli(fwt_sim):
    """An OpenFAST deck's .fst is a case too (docs/decks.md); its notes are the CLI's stderr."""
    import os

    deck = REPO.parent / "shared" / "reference" / "openfast" / "deck" / "NRELOffshrBsline5MW_ITIBarge.fst"
    if not deck.is_file():
        if os.environ.get("FWT_REQUIRE_REFERENCE") == "1":
            pytest.fail(f"{deck} not found")
        pytest.skip(f"SKIPPED: {deck} not found")
    r = fwt.run(deck, set={"simulation.duration": 0.2})
    assert r["Time"][-1] == pytest.approx(0.2)
    assert "OoPDefl1" in r.channels  # the deck's blades are flexible
    assert any(n.startswith("approximated: ") and "TwFADOF1" in n for n in r.notes), r.notes
    p = cli(fwt_sim, "check", str(deck))
    assert p.returncode == 0, p.stderr
    assert p.stderr.splitlines() == r.notes
