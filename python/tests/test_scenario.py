"""Scenarios from files, dicts and overrides: the same schema, the same errors as the CLI."""
import subprocess
import tomllib

import pytest

import electrodem as ed
from conftest import SCENARIOS, cli, free_particle


def test_load_file_and_overrides(quickstart):
    sc = ed.load(quickstart)
    assert sc.name == "quickstart"
    assert sc.duration == 0.5
    assert sc.species_names == ["binder", "functionalizing", "substrate"]
    assert ed.load(str(quickstart), overrides={"scenario.duration": 0.05}).duration == 0.05
    # the CLI's --set strings
    sc2 = ed.load(quickstart, overrides=["scenario.duration=0.05", "scenario.seed=7"])
    assert (sc2.duration, sc2.seed) == (0.05, 7)
    # a str value is taken as --set takes its text (a bare word is a string)
    assert "scheme = \"verlet\"" in ed.load(
        quickstart, overrides={"integrator.scheme": "verlet", "integrator.dt": 1e-5}
    ).resolved_toml()


@pytest.mark.parametrize("name", ["quickstart.toml", "example4_field_ionization.toml"])
def test_dict_equals_file(name):
    path = SCENARIOS / name
    with open(path, "rb") as f:
        d = tomllib.load(f)
    from_file = ed.load(path)
    from_dict = ed.load(d)
    assert from_dict.file_name == "<dict>"
    assert from_dict.resolved_toml() == from_file.resolved_toml()
    # and the same run: the particles and the first steps are the same, bit for bit
    if name == "quickstart.toml":
        a, b = ed.Simulation(from_file), ed.Simulation(from_dict)
        a.advance_to(2e-4)
        b.advance_to(2e-4)
        assert (a.positions == b.positions).all()
        assert a.steps == b.steps


def test_emitter_round_trips_strings_and_nesting():
    d = free_particle()
    d["scenario"]["name"] = "x.y-z_1"
    text = ed.to_toml(d)
    assert tomllib.loads(text) == d
    tricky = {"a": {"s": 'q"uo\\te\n\ttab\x01', "f": [1e-300, 1.0, -0.0, 3], "e": {}},
              "b": [{"c": [{"d": True}]}], "weird key": 1}
    assert tomllib.loads(ed.to_toml(tricky)) == tricky


def test_bad_key_message_equals_cli(tmp_path, quickstart):
    bad = tmp_path / "bad.toml"
    bad.write_text(quickstart.read_text().replace("[electric]\n", "[electric]\nbogus_key = 3\n"))
    with pytest.raises(ed.ScenarioError) as e:
        ed.load(bad)
    msg = str(e.value)
    assert "bogus_key" in msg and "unknown key" in msg and str(bad) in msg
    assert isinstance(e.value, ValueError)
    exe = cli()
    if exe is None:
        pytest.skip("ELECTRODEM_CLI not set (ctest sets it)")
    r = subprocess.run([exe, "check", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == "electrodem: " + msg


def test_bad_override_message_equals_cli(quickstart):
    with pytest.raises(ed.ScenarioError) as e:
        ed.load(quickstart, overrides={"scenario.durration": 1.0})
    msg = str(e.value)
    assert msg.startswith("--set scenario.durration=1.0: ")
    exe = cli()
    if exe is None:
        pytest.skip("ELECTRODEM_CLI not set (ctest sets it)")
    r = subprocess.run([exe, "check", str(quickstart), "--set", "scenario.durration=1.0"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == "electrodem: " + msg


def test_dict_errors():
    d = free_particle()
    d["gravity"]["gee"] = 1.0
    with pytest.raises(ed.ScenarioError, match=r"^<dict>:\d+: gravity.gee: unknown key"):
        ed.load(d)
    d = free_particle()
    d["particles"]["inline"][0]["radius"] = -1.0
    with pytest.raises(ed.ScenarioError, match="radius"):
        ed.Simulation(d)
    d = free_particle()
    d["scenario"]["duration"] = None
    with pytest.raises(TypeError, match="scenario.duration is None"):
        ed.load(d)
    with pytest.raises(TypeError):
        ed.load(free_particle(), overrides="scenario.duration=1")
    with pytest.raises(ed.ScenarioError, match="scenario file"):
        ed.load(SCENARIOS / "no_such_file.toml")


def test_switching_a_law_warns_of_the_dropped_keys():
    # --set integrator.scheme=verlet on an implicit scenario keeps the keys verlet
    # uses and names the ones it dropped, as the CLI prints them.
    sc = ed.load(SCENARIOS / "example4_field_ionization.toml",
                 overrides=["integrator.scheme=verlet"])
    assert len(sc.warnings) == 1
    assert "integrator.phi" in sc.warnings[0] and "verlet" in sc.warnings[0]
    assert ed.load(SCENARIOS / "example4_field_ionization.toml").warnings == []
