"""SSP reading, schema validation, checks against the FMUs, writer round trip."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from orchestrator import master as master_module
from orchestrator.errors import SystemDescriptionError
from orchestrator.ssp import ComponentSpec, Connection, load_system, read_system, write_ssp


def _edited(ssp: Path, folder: Path, *replacements: tuple[str, str], drop: str | None = None):
    """Extract ``ssp`` into ``folder`` and apply text replacements to its SSD."""
    with zipfile.ZipFile(ssp) as archive:
        archive.extractall(folder)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    ssd.write_text(text)
    if drop:
        (folder / drop).unlink()
    return folder


def test_orchestrator_ssp_round_trip(fmus, tmp_path):
    """A system from the writer reads back with the same components, connections, parameter
    values (inline and .ssv, every SSP type) and experiment; writing it again gives the same."""
    params = {"m": 2.5, "x0": 0.125}
    comps = [ComponentSpec("Osc", fmus["osc"], {"m_r": 1.0, "F0": 3.0}),
             ComponentSpec("Body", fmus["body"], params, parameter_file=True)]
    conns = [Connection("Body", "x", "Osc", "x_hub"),
             Connection("Osc", "F", "Body", "F", factor=-2.0, offset=0.5)]
    path = write_ssp(tmp_path / "a.ssp", comps, conns, name="roundtrip", start_time=0.5,
                     stop_time=3.0)
    system = load_system(path)
    try:
        assert system.name == "roundtrip"
        assert list(system.components) == ["Osc", "Body"]
        assert system.connections == conns
        assert (system.start_time, system.stop_time) == (0.5, 3.0)
        body = system.components["Body"]
        assert {k: v.value for k, v in body.parameters.items()} == params
        assert all(v.type == "Real" for v in body.parameters.values())
        assert "Body.ssv" in next(iter(body.parameters.values())).origin
        osc = system.components["Osc"]
        assert {k: v.value for k, v in osc.parameters.items()} == {"m_r": 1.0, "F0": 3.0}
        assert {c.name: (c.kind, c.type) for c in osc.connectors.values()}["F"] == ("output",
                                                                                   "Real")
        again = [ComponentSpec(c.name, c.fmu_path, {k: v.value for k, v in c.parameters.items()})
                 for c in system.components.values()]
        path2 = write_ssp(tmp_path / "b.ssp", again, system.connections, name=system.name,
                          start_time=system.start_time, stop_time=system.stop_time)
    finally:
        system.close()
    second = read_system(path2)
    try:
        assert second.connections == conns
        assert {n: {k: v.value for k, v in c.parameters.items()}
                for n, c in second.components.items()} == {"Osc": {"m_r": 1.0, "F0": 3.0},
                                                           "Body": params}
    finally:
        second.close()


def test_orchestrator_ssp_folder_and_ssd(motion_motion_ssp, tmp_path):
    """The same system loads from the archive, an extracted folder and the .ssd itself."""
    folder = _edited(motion_motion_ssp, tmp_path / "x")
    for source in (motion_motion_ssp, folder, folder / "SystemStructure.ssd"):
        system = load_system(source)
        assert len(system.connections) == 4
        assert system.components["Body"].parameters["kc"].value == 400.0
        system.close()


SSD_ERRORS = [
    # (name, replacements, file to delete, expected message)
    ("missing_fmu", [], "resources/OrchFixtureBody.fmu",
     "component 'Body': FMU 'resources/OrchFixtureBody.fmu' not found in the system"),
    ("unknown_variable", [('endConnector="x_rotor"', 'endConnector="x_rotr"')], None,
     "connection Osc.x -> Body.x_rotr: 'x_rotr' is not a variable of component 'Body'"),
    ("unknown_component", [('endElement="Body"', 'endElement="Bdy"')], None,
     "unknown component 'Bdy'"),
    ("causality", [('startElement="Osc" startConnector="x"', 'startElement="Osc" '
                    'startConnector="x_hub"')], None,
     "start 'x_hub' has causality input, expected output"),
    ("connector_type", [('<ssd:Connector name="F" kind="input">\n            <ssc:Real/>',
                         '<ssd:Connector name="F" kind="input">\n            <ssc:Integer/>')],
     None, "connector 'F' is declared Integer but the FMU variable is Real"),
    ("connector_kind", [('<ssd:Connector name="F" kind="input">',
                         '<ssd:Connector name="F" kind="output">')], None,
     "connector 'F' is declared output but the FMU variable has causality input"),
    ("parameter_type", [('<ssv:Real value="10.0"/>', '<ssv:Boolean value="true"/>')], None,
     "parameter 'F0' (component 'Osc': inline parameter set) is bound a Boolean value but is "
     "Real"),
    ("parameter_range", [('<ssv:Real value="1.0"/>', '<ssv:Real value="-1.0"/>')], None,
     "parameter 'm' (component 'Osc': inline parameter set) = -1.0 is outside the valid range "
     "0.001..10000 declared by the FMU"),
    ("parameter_unknown", [('<ssv:Parameter name="omega">', '<ssv:Parameter name="omga">')],
     None, "parameter 'omga' (component 'Osc': inline parameter set) is not a variable"),
    ("parameter_causality", [('<ssv:Parameter name="omega">', '<ssv:Parameter name="x">')],
     None, "the FMU variable has causality output"),
    ("schema", [('<ssd:System name=', '<ssd:System nam=')], None,
     "does not conform to the SSP 1.0 schema"),
    ("driven_twice", [('endConnector="x_rotor"', 'endConnector="x_rotor"/><ssd:Connection '
                       'startElement="Body" startConnector="x" endElement="Osc" '
                       'endConnector="x_hub"')], None, "input already driven by"),
    ("nested_system", [("<ssd:Elements>", '<ssd:Elements><ssd:System name="Inner"/>')], None,
     "element 'Inner': nested System elements are not supported"),
]


@pytest.mark.parametrize("name,replacements,drop,message", SSD_ERRORS,
                         ids=[e[0] for e in SSD_ERRORS])
def test_orchestrator_ssp_errors(motion_motion_ssp, tmp_path, monkeypatch, name, replacements,
                                 drop, message):
    """Each mistake gives one line naming the thing, before any FMU is instantiated."""
    folder = _edited(motion_motion_ssp, tmp_path / name, *replacements, drop=drop)

    def no_instantiation(*args, **kwargs):
        raise AssertionError("an FMU was instantiated before the system was checked")

    monkeypatch.setattr(master_module.FmuUnit, "__init__", no_instantiation)
    with pytest.raises(SystemDescriptionError) as info:
        master_module.Master(folder, master_module.MasterOptions(step=1e-3), log=None)
    text = str(info.value)
    assert message in text
    assert "\n" not in text


def test_orchestrator_ssp_parameter_file_errors(motion_motion_ssp, tmp_path):
    """A missing or invalid .ssv file is named."""
    folder = _edited(motion_motion_ssp, tmp_path / "ssv", drop="resources/Body.ssv")
    with pytest.raises(SystemDescriptionError, match="parameter file 'resources/Body.ssv' not "
                       "found"):
        load_system(folder)
    folder = _edited(motion_motion_ssp, tmp_path / "ssv2")
    ssv = folder / "resources" / "Body.ssv"
    ssv.write_text(ssv.read_text().replace('version="1.0"', ""))
    with pytest.raises(SystemDescriptionError, match="parameter file 'resources/Body.ssv' does "
                       "not conform to the SSP 1.0 schema"):
        load_system(folder)


def test_orchestrator_ssp_unconnected_input_without_start(systems, fmus, tmp_path):
    """An input neither connected nor given a start value is refused; binding one is enough."""
    conns = [c for c in systems.MOTION_MOTION if c[3] != "x_rotor"]
    comps = [ComponentSpec("Osc", fmus["osc"]), ComponentSpec("Body", fmus["body_no_start"])]
    with pytest.raises(SystemDescriptionError, match="component 'Body': input 'x_rotor' is not "
                       "connected and has no start value"):
        write_ssp(tmp_path / "u.ssp", comps, conns)
    comps[1] = ComponentSpec("Body", fmus["body_no_start"], {"x_rotor": 0.0})
    load_system(write_ssp(tmp_path / "v.ssp", comps, conns)).close()


def test_orchestrator_ssp_not_a_system(tmp_path):
    """Files that are not systems are named."""
    with pytest.raises(SystemDescriptionError, match="does not exist"):
        load_system(tmp_path / "none.ssp")
    junk = tmp_path / "junk.ssp"
    junk.write_text("hello")
    with pytest.raises(SystemDescriptionError, match="neither an .ssp archive"):
        load_system(junk)
    empty = tmp_path / "empty.ssp"
    with zipfile.ZipFile(empty, "w") as archive:
        archive.writestr("readme.txt", "x")
    with pytest.raises(SystemDescriptionError, match="holds no SystemStructure.ssd"):
        load_system(empty)


def test_orchestrator_ssp_rewrite_swaps_one_component(systems, fmus, motion_motion_ssp,
                                                      tmp_path):
    """Swapping a component's FMU or changing a parameter is one call; the copy is checked
    against the new FMU like any system."""
    from orchestrator.ssp import rewrite_ssp

    out = rewrite_ssp(motion_motion_ssp, tmp_path / "swapped.ssp",
                      parameters={"Osc": {"F0": 0.0}})
    system = load_system(out)
    assert system.components["Osc"].parameters["F0"].value == 0.0
    assert system.components["Body"].parameters["kc"].value == 400.0
    assert len(system.connections) == 4
    system.close()
    out = rewrite_ssp(motion_motion_ssp, tmp_path / "swapped2.ssp",
                      replace_fmu={"Body": fmus["body_no_start"]})
    system = load_system(out)
    assert system.components["Body"].fmu_path.name == "BodyNoStart.fmu"
    system.close()
    with pytest.raises(SystemDescriptionError, match="component 'Ctrl' is not in the system"):
        rewrite_ssp(motion_motion_ssp, tmp_path / "x.ssp", replace_fmu={"Ctrl": fmus["body"]})
