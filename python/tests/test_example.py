"""examples/python/field_sweep.py runs and writes its PNG (shortened)."""
import os
import subprocess
import sys

from conftest import ROOT


def test_field_sweep_writes_png(tmp_path):
    out = tmp_path / "sweep.png"
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "field_sweep.py"), "--fields", "0",
         "200", "--duration", "0.05", "--out", str(out)],
        capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"), timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("deposited fraction") == 2
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
