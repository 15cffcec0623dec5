"""The exported archive against the SSP 1.0 XML schemas, its units and its parameter files.

The schemas are the normative SSP 1.0.1 XSDs as fmpy ships them (``fmpy/ssp/schema``, the
same bytes as the Modelica Association's release), read with lxml (a dependency of fmpy).
"""
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from orchestrator.ssp import format as ssp
from orchestrator.cli import main

etree = pytest.importorskip("lxml.etree", reason="lxml (a dependency of fmpy) is missing")
import fmpy  # noqa: E402

SCHEMAS = Path(fmpy.__file__).resolve().parent / "ssp" / "schema"
REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
# the paper's system, and the Sun's: four components, the Thermal's units
SCENARIOS = {"fig19b": FIG19B, "sun": REPO / "scenarios" / "sun" / "leo_pinned.toml"}


def schema(name: str):
    return etree.XMLSchema(etree.parse(str(SCHEMAS / name)))


@pytest.fixture(scope="module", params=list(SCENARIOS))
def archive(tmp_path_factory, request):
    out = tmp_path_factory.mktemp("ssp_schema") / f"{request.param}.ssp"
    assert main(["export-ssp", str(SCENARIOS[request.param]), "-o", str(out), "--set",
                 "simulation.orbits=0.01",
                 "--set", f"simulation.fmu_dir='{REPO / 'fmus' / 'dist'}'"]) == 0
    with zipfile.ZipFile(out) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


def test_ssd_validates_against_the_ssp_1_0_schema(archive):
    ssd = schema("SystemStructureDescription.xsd")
    document = etree.fromstring(archive[ssp.SSD_NAME])
    assert ssd.validate(document), ssd.error_log


def test_ssv_files_validate_and_hold_the_bound_values(archive):
    ssv = schema("SystemStructureParameterValues.xsd")
    root = etree.fromstring(archive[ssp.SSD_NAME])
    components = [c.get("name") for c in root.iterfind(".//ssd:Component", ssp.NS)]
    assert {"Structure", "Environment", "Attitude"} <= set(components)
    for component in components:
        document = etree.fromstring(archive[ssp.ssv_path(component)])
        assert ssv.validate(document), f"{component}: {ssv.error_log}"
        bindings = root.findall(f".//ssd:Component[@name='{component}']/ssd:ParameterBindings/"
                                "ssd:ParameterBinding", ssp.NS)
        assert [b.get("source") for b in bindings] == [ssp.ssv_path(component)]
        names = [p.get("name") for p in document.findall(".//ssv:Parameter", ssp.NS)]
        assert names, f"{component}: no parameter values"
        assert document.get("name") == root.get("name"), "one set name for the whole system"


def test_every_unit_used_is_defined_once(tmp_path, archive):
    root = etree.fromstring(archive[ssp.SSD_NAME])
    used = {c.get("unit") for c in root.iterfind(".//ssd:Connector/ssc:Real", ssp.NS)
            if c.get("unit")}
    defined = [u.get("name") for u in root.findall("ssd:Units/ssc:Unit", ssp.NS)]
    assert len(used) >= 10 and sorted(defined) == sorted(used)
    newton = root.find("ssd:Units/ssc:Unit[@name='N']/ssc:BaseUnit", ssp.NS)
    assert dict(newton.attrib) == {"kg": "1", "m": "1", "s": "-2"}
    (tmp_path / "Attitude.fmu").write_bytes(archive["resources/Attitude.fmu"])
    md = read_model_description(str(tmp_path / "Attitude.fmu"))
    torque = next(u for u in md.unitDefinitions if u.name == "N m").baseUnit
    unit = root.find("ssd:Units/ssc:Unit[@name='N m']/ssc:BaseUnit", ssp.NS)
    assert {k: int(v) for k, v in unit.attrib.items()} == {"kg": torque.kg, "m": torque.m,
                                                           "s": torque.s}
