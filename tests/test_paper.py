"""`ftsc reproduce`: Section 4 of the paper (Figs. 1-7, (49)-(50)), report and output folder rules."""

import copy
import json
import os

import matplotlib.image as mpimg
import pytest

from ftsc.cli import main
from ftsc.paper import FIGURES, MARKER, ReproduceError, reproduce, verdicts
from ftsc.simulate import SimulationResult

SUMMARY_KEYS = [
    "ftsc_version", "dt", "T", "sigma", "params", "initial_state", "paper", "sync", "elementwise",
    "sync_settling_instant", "sync_spread_relative", "elementwise_settling_instants", "energy_sync",
    "energy_elementwise", "energy_smaller", "observer_settling_time", "ratio_persistence_deviation_after_T_ob",
    "ratio_persistence_deviation_after_sliding", "path_ratio_sync", "path_ratio_elementwise", "T_c",
    "T_c_classical", "T_c_at_sigma_run", "fig7_samples", "fig7_ratio", "verdicts",
]


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "paper"
    lines = []
    summary = reproduce(out, dt=1e-3, T=8.0, formats=("png", "pdf"), progress=lines.append, fig7_points=41)
    return out, summary, lines


def test_reduced_run_writes_every_file(reduced):
    out, summary, lines = reduced
    for name, _ in FIGURES:
        for ext in ("png", "pdf"):
            assert (out / f"{name}.{ext}").stat().st_size > 1000
        img = mpimg.imread(out / f"{name}.png")
        assert img.shape[0] >= 400 and img.shape[1] >= 400
    for f in ("summary.json", "report.md", "run_sync.npz", "run_elementwise.npz", MARKER):
        assert (out / f).exists()
    assert any("report at" in line for line in lines) and len(lines) >= 5


def test_summary_json_has_every_key(reduced):
    out, summary, _ = reduced
    data = json.loads((out / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        assert k in data, k
    assert round(data["T_c"], 4) == 9.3019 and round(data["T_c_classical"], 4) == 19.2464   # (49), (50)
    assert len(data["verdicts"]) == 9


def test_report_has_table_and_figures(reduced):
    out, summary, _ = reduced
    text = (out / "report.md").read_text()
    assert "| claim | paper | ours | verdict |" in text
    for name, _ in FIGURES:
        assert f"({name}.png)" in text
    r = SimulationResult.load(out / "run_sync.npz")
    assert r.controller == "sync" and r.dt == 1e-3


def test_second_run_replaces_in_place_with_identical_numbers(reduced, tmp_path):
    out, summary, _ = reduced
    again = reproduce(out, dt=1e-3, T=8.0, formats=("png",), progress=lambda *a: None, fig7_points=41)
    for k in ("sync_settling_instant", "energy_sync", "energy_elementwise", "T_c", "elementwise_settling_instants"):
        assert again[k] == summary[k]
    assert not (out / "fig1_states.pdf").exists()  # the old folder was replaced, not merged
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".paper.") and p.name != ".paper.lock"]  # no temporary left


def _hand_summary():
    return {
        "dt": 1e-4, "save_every": 1, "relative_tol": 1e-3, "sigma": 0.6486,
        "sync_settling_instant": 6.3, "sync_spread_relative": 0.0,
        "elementwise_settling_instants": [2.1, 4.5, 6.3], "elementwise_spread_relative": 4.2,
        "energy_sync": 100.0, "energy_elementwise": 120.0,
        "ratio_persistence_deviation_after_T_ob": 1e-6, "ratio_persistence_deviation_after_sliding": 1e-7,
        "ratio_window": [0.2, 6.0], "sliding_time": 1.0,
        "path_ratio_sync": 1.0001, "path_ratio_elementwise": 1.2,
        "T_c": 9.30188, "T_c_classical": 19.24643, "T_c_at_sigma_run": 10.7, "sigma_run": 4.47,
        "fig7_ratio": [5.0, 1.2, 6.0], "fig7_samples": {"1": 1.2}, "fig7_min_ratio": 1.2, "fig7_argmin": 1.0,
    }


def test_verdicts_claims_that_hold():
    rows = verdicts(_hand_summary())
    assert [r["holds"] for r in rows] == [True] * 9


def test_verdicts_claims_that_do_not_hold():
    s = copy.deepcopy(_hand_summary())
    s.update(sync_spread_relative=0.5, energy_sync=130.0, elementwise_settling_instants=[2.1, 4.5, 5.5],
             ratio_persistence_deviation_after_T_ob=0.02, T_c=9.5, path_ratio_sync=1.3,
             fig7_ratio=[0.9, 1.2, 6.0], sync_settling_instant=11.0)
    holds = [r["holds"] for r in verdicts(s)]
    assert holds[0] is False and holds[1] is False and holds[2] is False
    assert holds[3] == "partly"           # constant only after s = 0
    assert holds[4] is False and holds[5] is False and holds[7] is False and holds[8] is False
    assert "6.3 s not matched (-0.80 s)" in verdicts(s)[1]["verdict"]


def test_refuses_foreign_folder(tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    with pytest.raises(ReproduceError, match="not a previous reproduction.*--force"):
        reproduce(tmp_path, dt=1e-3, T=8.0, progress=lambda *a: None)
    assert (tmp_path / "thesis.tex").read_text() == "precious"


def test_cli_foreign_folder_exit_2(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    assert main(["reproduce", "--out", str(tmp_path), "--dt", "1e-3", "--T", "8"]) == 2
    assert "--force" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_parent(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(ReproduceError, match="not writable|cannot"):
            reproduce(ro / "out", dt=1e-3, T=8.0, progress=lambda *a: None)
    finally:
        ro.chmod(0o700)


def test_output_path_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ReproduceError, match="not a folder"):
        reproduce(f, dt=1e-3, T=8.0, progress=lambda *a: None)
    with pytest.raises(ReproduceError, match="cannot create"):
        reproduce(f / "sub" / "out", dt=1e-3, T=8.0, progress=lambda *a: None)


def test_bad_formats(tmp_path):
    with pytest.raises(ValueError, match="formats"):
        reproduce(tmp_path / "o", formats=("gif",), progress=lambda *a: None)


def test_interrupted_run_leaves_no_report(tmp_path, monkeypatch):
    import ftsc.paper as paper

    def boom(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(paper, "verdicts", boom)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "out", dt=1e-3, T=8.0, progress=lambda *a: None, fig7_points=11)
    assert not (tmp_path / "out").exists()
    assert [p.name for p in tmp_path.iterdir()] == [".out.lock"]   # no temporary folder left


def test_unwritable_location_even_for_root():
    with pytest.raises(ReproduceError, match="cannot create|not writable|cannot write"):
        reproduce("/proc/ftsc-no-such-dir/out", dt=1e-3, T=8.0, progress=lambda *a: None)


def test_report_table_rows_have_four_cells(reduced):
    import re

    out, _, _ = reduced
    rows = [l for l in (out / "report.md").read_text().splitlines() if l.startswith("| ") and "---" not in l]
    assert len(rows) == 10  # header + 9 claims
    for line in rows:
        assert len(re.findall(r"(?<!\\)\|", line)) == 5, line
