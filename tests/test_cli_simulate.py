"""`ftsc simulate` on the Table 2 plant."""

import json
import subprocess
import sys

import pytest

from ftsc.cli import main
from ftsc.simulate import SimulationResult


@pytest.mark.parametrize("controller", ["sync", "elementwise"])
def test_simulate_json_keys_and_values(controller, capsys, tmp_path):
    out = tmp_path / "run.npz"
    rc = main(["simulate", "--controller", controller, "--x1", "1,2,3", "--x2", "0,0,0", "--T", "6",
               "--dt", "1e-4", "--json", "--out", str(out)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("settling_times", "sync_spread", "energy", "path_length", "final_x1", "status"):
        assert key in d
    assert d["status"] == "success" and len(d["settling_times"]) == 3
    assert all(t < 6 for t in d["settling_times"])
    r = SimulationResult.load(out)
    assert r.controller == controller and r.meta["params"]["k1"] == 10.0
    if controller == "sync":
        assert d["sync_spread_relative"] <= 3e-4
    else:
        assert d["sync_spread_relative"] > 0.3


def test_simulate_text_output(capsys):
    assert main(["simulate", "--x1", "1,2,3", "--T", "1", "--dt", "1e-3"]) == 0
    out = capsys.readouterr().out
    assert "settling times at tol" in out and "control energy" in out


@pytest.mark.parametrize("argv,msg", [
    (["--x1", "1,2"], "--x1 needs 3 components"),
    (["--x1", "1,a,3"], "not a number"),
    (["--x1", "1,2,3", "--dt", "0"], "must be finite and > 0"),
    (["--x1", "1,2,3", "--T", "-1"], "must be finite and > 0"),
    (["--x1", "1,2,3", "--dt", "20"], "must not exceed"),
    (["--x1", "1,2,3", "--k3", "0.1"], "k3 = 0.1 must exceed delta"),
    (["--x1", "1,2,3", "--controller", "pid"], "invalid choice"),
])
def test_simulate_bad_input_exit_2_one_line(argv, msg):
    r = subprocess.run([sys.executable, "-m", "ftsc.cli", "simulate", *argv], capture_output=True, text=True)
    assert r.returncode == 2
    assert msg in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
