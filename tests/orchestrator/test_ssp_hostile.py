"""SSP archives and FMU files from somebody else, run through ``ssps run`` (issue 15): a bad
member, number or annotation is bad input — exit 2, the member or attribute and the value
named, nothing written, no temporary folder left — never a traceback or a wrapped integer."""
import json
import tempfile
import zipfile
from pathlib import Path

import pytest

from crafted_zips import copy_zip, patch, write_zip
from orchestrator.safety.archive import FMU_LIMITS
from orchestrator.cli import main
from orchestrator.ssp.format import SSD_NAME

REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
FMU_DIR = REPO / "fmus" / "dist"
SHORT = ["simulation.orbits=0.01", f"simulation.fmu_dir='{FMU_DIR}'"]     # 11 steps of 5 s


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "fig19b.ssp"
    assert main(["export-ssp", str(FIG19B), "-o", str(out),
                 *[x for s in SHORT for x in ("--set", s)]]) == 0
    return out


@pytest.fixture
def private_tmp(tmp_path, monkeypatch) -> Path:
    """The temporary folder of this test alone, to count what a run leaves there."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _with_ssd(exported: Path, target: Path, old: str, new: str) -> Path:
    """A copy of ``exported`` with ``old`` replaced by ``new`` in the one XML member that holds
    it: the .ssd, or a component's .ssv parameter set."""
    with zipfile.ZipFile(exported) as zf:
        texts = {name: zf.read(name).decode() for name in zf.namelist()
                 if name == SSD_NAME or name.endswith(".ssv")}
    holders = [name for name, text in texts.items() if old in text]
    assert len(holders) == 1, (old, holders)
    member = holders[0]
    return copy_zip(exported, target, replace={member: texts[member].replace(old, new).encode()})


def _refused(archive, tmp_path, private_tmp, capsys, *words):
    out = tmp_path / "never"
    assert main(["run", str(archive), "--out", str(out)]) == 2
    message = capsys.readouterr().err
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    assert "Traceback" not in message and len(message) < 500, message
    assert not out.exists(), "nothing may be written for bad input"
    assert list(private_tmp.iterdir()) == [], "no temporary folder may be left"


@pytest.mark.parametrize("old, new, words", [
    ('tolerance="1e-09"', 'tolerance="abc"', ("ssps:Simulation@tolerance = 'abc'", "number")),
    ('max_iterations="30"', 'max_iterations="1.5"',
     ("ssps:Simulation@max_iterations = '1.5'", "integer")),
    ('baseStepSize="5.0"', 'baseStepSize="1e-320"',
     ("osp:FixedStepAlgorithm@baseStepSize", "1e-320", ">= 0.001")),
    ('stopTime="55.0"', 'stopTime="1e308"', ("stop time 1e+308 s", "more than the 1,000,000")),
    # nx = 4294967311 ran as nx = 15: FMI 2's Integer is a 32-bit int
    ('name="nx"><ssv:Integer value="15"/>', 'name="nx"><ssv:Integer value="4294967311"/>',
     ("ssv:Parameter 'nx'", "4294967311", "(an FMI 2 Integer)")),
    ('name="panel_mass"><ssv:Real value="10500000.0"/>',
     'name="panel_mass"><ssv:Real value="1e400"/>', ("'panel_mass'", "'1e400'", "finite")),
    # beyond the min the FMU declares (its port's range): bad input, not a failed start
    ('name="panel_mass"><ssv:Real value="10500000.0"/>',
     'name="panel_mass"><ssv:Real value="-5.0"/>',
     ("ssv:Parameter panel_mass = -5.0 kg", "must be in [1e-06, 1e+15]")),
])
def test_a_bad_number_in_the_ssd_or_its_ssv_is_bad_input(exported, tmp_path, private_tmp, capsys, old,
                                              new, words):
    archive = _with_ssd(exported, tmp_path / "bad.ssp", old, new)
    _refused(archive, tmp_path, private_tmp, capsys, *words)


def test_a_slave_failing_to_initialise_writes_a_summary_with_its_error(exported, tmp_path,
                                                                       private_tmp, capsys):
    """A value only the FMU itself refuses — within each parameter's min and max, but a rule
    between two (the top face's absorbed and specular fractions, 0.88 + 0.2 > 1): the run
    fails at t0, exit 1, and the folder holds a valid summary.json saying so."""
    archive = _with_ssd(exported, tmp_path / "bad.ssp",
                        'name="top_specular_fraction"><ssv:Real value="0.12"/>',
                        'name="top_specular_fraction"><ssv:Real value="0.2"/>')
    out = tmp_path / "out"
    assert main(["run", str(archive), "--out", str(out)]) == 1
    rule = "top_absorbed_fraction + top_specular_fraction = 0.88 + 0.2: must be <= 1"
    assert rule in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["simulate"]["complete"] is False
    assert "Structure failed" in summary["error"] and rule in summary["error"]
    assert summary["simulate"]["steps"] == 0
    assert (out / "timeseries.csv").read_text().count("\n") == 1, "the header only"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]
    assert list(private_tmp.iterdir()) == [], "the FMUs' folders are removed"


@pytest.mark.parametrize("extra, words", [
    ({"resources/Attitude.fmu/evil.txt": b"x"},
     ("'resources/Attitude.fmu/evil.txt'", "lies under the file member")),
    ({"resources/" + "n" * 300: b"x"}, ("(310 characters)", "255 bytes")),
])
def test_a_member_that_cannot_be_extracted_is_bad_input(exported, tmp_path, private_tmp,
                                                        capsys, extra, words):
    archive = copy_zip(exported, tmp_path / "bad.ssp", extra=extra)
    _refused(archive, tmp_path, private_tmp, capsys, *words)


@pytest.mark.parametrize("fields, words", [
    ({"flags": 0x1}, ("member 'SystemStructure.ssd' is encrypted",)),
    ({"crc": 12345}, ("member 'SystemStructure.ssd': corrupt", "CRC")),
    ({"usize": 3 * 1024 * 2 ** 20, "csize": 1024 * 2 ** 20},
     ("'SystemStructure.ssd': 3,221,225,472 bytes uncompressed",)),
])
def test_a_lying_or_flagged_header_is_bad_input(exported, tmp_path, private_tmp, capsys,
                                                fields, words):
    archive = patch(copy_zip(exported, tmp_path / "bad.ssp"), SSD_NAME, **fields)
    _refused(archive, tmp_path, private_tmp, capsys, *words)


def test_an_fmu_inside_the_archive_is_checked_with_the_fmu_limits(exported, tmp_path,
                                                                  private_tmp, capsys):
    """The FMU inside: a member of 2 GiB by its header. Its component is named, and the
    FMUs already extracted before it are removed again."""
    fmu = tmp_path / "Structure.fmu"
    with zipfile.ZipFile(exported) as zf:
        fmu.write_bytes(zf.read("resources/Structure.fmu"))
    bomb = copy_zip(fmu, tmp_path / "bomb.fmu", extra={"resources/blob.bin": b"b" * 100})
    patch(bomb, "resources/blob.bin", usize=2 * 1024 * 2 ** 20 - 1, csize=2 ** 30)
    archive = copy_zip(exported, tmp_path / "bad.ssp", drop=("resources/Structure.fmu",),
                       extra={"resources/Structure.fmu": bomb.read_bytes()})
    _refused(archive, tmp_path, private_tmp, capsys, "ssd:Component 'Structure'",
             "member 'resources/blob.bin'", f"{FMU_LIMITS.member_bytes:,}")


def test_a_structure_fmu_that_is_not_a_zip_is_bad_input_before_any_fmu_is_built(
        tmp_path, private_tmp, capsys):
    """It built four FMUs first and leaked two temporary folders."""
    (tmp_path / "bad.fmu").write_text("not a zip")
    fmu_dir = tmp_path / "fmus"
    out = tmp_path / "never"
    assert main(["run", str(FIG19B), "--out", str(out), "--set", "simulation.orbits=0.01",
                 "--set", f"simulation.fmu_dir='{fmu_dir}'",
                 "--set", f"simulation.structure_fmu='{tmp_path / 'bad.fmu'}'"]) == 2
    message = capsys.readouterr().err
    assert "simulation.structure_fmu" in message and "not a readable FMU (zip)" in message
    assert not fmu_dir.exists(), "no FMU may be built for bad input"
    assert not out.exists() and list(private_tmp.iterdir()) == []


def test_a_component_fmu_without_a_model_description_is_bad_input(tmp_path, private_tmp,
                                                                   capsys):
    fmu = write_zip(tmp_path / "Torque.fmu", {"binaries/x.so": b"\x7fELF"})
    (tmp_path / "s.toml").write_text(
        '[scenario]\nkind = "simulate"\n[simulation]\norbits = 0.01\n'
        f'[system]\ncomponents = {{Torque = "{fmu}"}}\n')
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "never")]) == 2
    message = capsys.readouterr().err
    assert "system.components.Torque" in message and "no modelDescription.xml" in message
    assert list(private_tmp.iterdir()) == []


@pytest.mark.slow
def test_a_real_bomb_inside_an_fmu_inside_the_archive_writes_nothing(exported, tmp_path,
                                                                     private_tmp, capsys):
    """Not a crafted header: 300 MiB of zeros deflated to ~300 kB in the Structure's FMU
    (itself ~2 MB with the kernels it carries), which sits in the SSP archive (this is what
    wrote GiBs to /tmp). The archive passes its own check; the FMU is refused from its
    headers before a byte of the member is written."""
    fmu = tmp_path / "Structure.fmu"
    with zipfile.ZipFile(exported) as zf:
        fmu.write_bytes(zf.read("resources/Structure.fmu"))
    bomb = copy_zip(fmu, tmp_path / "bomb.fmu")
    with zipfile.ZipFile(bomb, "a", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("resources/zeros.bin", bytes(300 * 2 ** 20))
    assert bomb.stat().st_size < fmu.stat().st_size + 2 ** 20, "the zeros deflated"
    archive = copy_zip(exported, tmp_path / "bomb.ssp", drop=("resources/Structure.fmu",),
                       extra={"resources/Structure.fmu": bomb.read_bytes()})
    _refused(archive, tmp_path, private_tmp, capsys, "ssd:Component 'Structure'",
             "member 'resources/zeros.bin'", "314,572,800 bytes uncompressed")


def test_an_unwritable_out_is_refused_before_the_archive_is_extracted(exported, tmp_path,
                                                                      private_tmp, capsys):
    (tmp_path / "afile").write_text("a file")
    assert main(["run", str(exported), "--out", str(tmp_path / "afile" / "out")]) == 2
    assert "lies under the file" in capsys.readouterr().err
    assert list(private_tmp.iterdir()) == [], "nothing extracted before the folder is known"


ALTITUDE = 'name="altitude"><ssv:Real value="500000.0"/>'
SSV_KM = ('<ssv:Units xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
          '<ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit></ssv:Units>'
          '</ssv:ParameterSet>')


def _environment_parameters(archive: Path) -> dict:
    from orchestrator.ssp.load import load_archive

    with load_archive(archive) as plan:
        return plan.structure.parameters["Environment"]


@pytest.mark.parametrize("where", ["ssv", "ssd"])
def test_a_value_in_a_defined_unit_is_converted(exported, tmp_path, where):
    """altitude 500 with unit="km" ran at 500 m: the unit was not read. Defined by the .ssv's
    ssv:Units or by the .ssd's ssd:Units (factor 1000), it is 500 km in the FMU's metres."""
    archive = _with_ssd(exported, tmp_path / "km.ssp", ALTITUDE,
                        'name="altitude"><ssv:Real value="500" unit="km"/>')
    if where == "ssv":
        with zipfile.ZipFile(archive) as zf:
            text = zf.read("resources/Environment.ssv").decode()
        archive = copy_zip(archive, tmp_path / "km_ssv.ssp", replace={
            "resources/Environment.ssv": text.replace("</ssv:ParameterSet>", SSV_KM).encode()})
    else:
        archive = _with_ssd(archive, tmp_path / "km_ssd.ssp", "<ssd:Units>",
                            '<ssd:Units><ssc:Unit name="km"><ssc:BaseUnit m="1" '
                            'factor="1000"/></ssc:Unit>')
    assert _environment_parameters(archive)["altitude"] == 500_000.0


@pytest.mark.parametrize("value, words", [
    ('value="500" unit="km"', ("ssv:Parameter 'altitude'", "unit 'km' is not defined")),
    ('value="5000" unit="rad"', ("unit 'rad' (rad) does not convert", "'m' (m)")),
])
def test_a_value_in_an_undefined_or_foreign_unit_is_refused(exported, tmp_path, private_tmp,
                                                            capsys, value, words):
    archive = _with_ssd(exported, tmp_path / "unit.ssp", ALTITUDE,
                        f'name="altitude"><ssv:Real {value}/>')
    _refused(archive, tmp_path, private_tmp, capsys, *words)


def test_a_connector_whose_unit_contradicts_the_fmu_is_refused(exported, tmp_path, private_tmp,
                                                               capsys):
    archive = _with_ssd(exported, tmp_path / "connector.ssp",
                        '<ssd:Connector name="altitude" kind="parameter"><ssc:Real unit="m"/>',
                        '<ssd:Connector name="altitude" kind="parameter"><ssc:Real unit="K"/>')
    _refused(archive, tmp_path, private_tmp, capsys, "ssd:Connector 'altitude' has unit 'K'",
             "its FMU's variable 'm'")


def test_a_parameter_given_twice_in_one_set_is_refused(exported, tmp_path, private_tmp, capsys):
    archive = _with_ssd(exported, tmp_path / "twice.ssp", ALTITUDE,
                        f'{ALTITUDE}</ssv:Parameter><ssv:Parameter '
                        'name="altitude"><ssv:Real value="600000.0"/>')
    _refused(archive, tmp_path, private_tmp, capsys, "ssv:Parameter 'altitude' is given twice")



def test_units_convert_through_si_with_their_factors_and_offsets():
    """value_SI = factor · value + offset (SSP 1.0 ssc:BaseUnit, FMI 2.0 BaseUnit): 20 degC
    is 293.15 K, 1.5 km is 1500 m, 2 h in a variable of minutes is 120 min."""
    from orchestrator.ssp.units import Unit, converted

    K, m, s = ((0, 0, 0, 0, 1, 0, 0, 0), (0, 1, 0, 0, 0, 0, 0, 0), (0, 0, 1, 0, 0, 0, 0, 0))
    known = {"K": Unit(K), "degC": Unit(K, 1.0, 273.15), "m": Unit(m), "km": Unit(m, 1e3),
             "h": Unit(s, 3600.0), "min": Unit(s, 60.0)}
    assert converted(20.0, "degC", "K", known, "x") == pytest.approx(293.15, abs=1e-12)
    assert converted(1.5, "km", "m", known, "x") == 1500.0
    assert converted(2.0, "h", "min", known, "x") == 120.0


def test_an_ssv_size_beyond_the_machine_is_refused_before_the_fmu_starts(exported, tmp_path):
    """An .ssv nx = 100000 went straight to the Structure FMU (6.7 GB): our components'
    sizes are estimated from the archive's values before anything is initialised."""
    from orchestrator.safety.errors import BadInput
    from orchestrator.ssp.load import load_archive

    archive = _with_ssd(exported, tmp_path / "nx.ssp", 'name="nx"><ssv:Integer value="15"/>',
                        'name="nx"><ssv:Integer value="100000"/>')
    with pytest.raises(BadInput, match="ssd:Component 'Structure': the 100000 x 14 panel"):
        load_archive(archive).close()
