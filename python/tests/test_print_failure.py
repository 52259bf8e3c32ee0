"""A numerical failure in a print (particles from a feed) through Python: the SolverError of
any other run, the print's last good state kept (it held no particle), the run's files."""
import pytest

import electrodem as ed
from conftest import SCENARIOS

PRINT = SCENARIOS / "print_line.toml"
BLOW_UP = {"scenario.duration": 0.05, "electric.E": [1e300, 0.0, 0.0]}


def test_simulation_of_a_failing_print_raises_solver_error():
    sim = ed.Simulation(PRINT, overrides=BLOW_UP)
    with pytest.raises(ed.SolverError) as e:
        sim.run()
    assert "electric field" in str(e.value)
    # back to the print's first state: no particle yet, t = 0
    assert len(sim) == 0 and sim.time == 0.0


def test_run_of_a_failing_print_keeps_its_files(tmp_path):
    r = ed.run(PRINT, out=tmp_path / "p", overrides=BLOW_UP, quiet=True)
    assert r.exit_code == 3 and r.status == "numerical failure"
    for f in ("final.csv", "run.json", "frames.pvd"):
        assert (tmp_path / "p" / f).is_file(), f
    assert list((tmp_path / "p" / "checkpoints").glob("checkpoint_*.edc"))
