"""A ``[system]`` component FMU that cannot run here is bad input (exit 2) naming the member
and the reason, before anything is written (issue 22): fmpy's errors named neither (a missing
binary was "Cannot find shared library /tmp/…", FMI 1 and 3 a list of schema errors, a
model-exchange FMU an AttributeError on None), and a model description of 10^6 variables was
read for 87 s and 2.4 GB."""
import re
import zipfile
from pathlib import Path

import pytest

from orchestrator.cli import main

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = REPO / "fmus" / "dist"
SIMULATE = """[scenario]
kind = "{kind}"
name = "foreign"
[simulation]
orbits = 0.01
fmu_dir = "{fmu_dir}"
[system]
components = {{Environment = "{fmu}"}}
"""
SWEEP = """[sweep]
parameter = "delta_T.amplitude"
values = [1.0, 2.0]
analysis = "simulate"
"""
BIG_COMMENT = "<!-- " + "x" * (17 * 2 ** 20) + " -->"
MANY = "".join(f'<ScalarVariable name="v{k}" valueReference="{10 ** 6 + k}"><Real/>'
               '</ScalarVariable>' for k in range(50_001))


@pytest.fixture(scope="module")
def environment() -> Path:
    from orchestrator.run.fmus import build_fmus

    return build_fmus(FMU_DIR)["Environment"]


def _variant(source: Path, target: Path, md=None, drop=None, replace=None) -> Path:
    """A copy of the FMU ``source`` with its model description edited by ``md``, the members
    under ``drop`` left out and those of ``replace`` replaced."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if drop and item.filename.startswith(drop):
                continue
            if item.filename == "modelDescription.xml" and md:
                data = md(data.decode()).encode()
            data = (replace or {}).get(item.filename, data)
            zout.writestr(item, data, zipfile.ZIP_STORED)
    return target


CASES = {
    "malformed": (dict(md=lambda t: t.replace("</fmiModelDescription>", "")),
                  "member modelDescription.xml is not well-formed XML"),
    "no binary": (dict(drop="binaries/linux64/"),
                  "member binaries/linux64/Environment.so is missing: the FMU has no binary "
                  "for this platform (it has: win64)"),
    "wrong binary": (dict(replace={"binaries/linux64/Environment.so": b"not an ELF file"}),
                     "member binaries/linux64/Environment.so cannot be loaded"),
    "FMI 1": (dict(md=lambda t: t.replace('fmiVersion="2.0"', 'fmiVersion="1.0"')),
              "fmiVersion '1.0' (FMI 1): only FMI 2.0 co-simulation FMUs run here"),
    "FMI 3": (dict(md=lambda t: t.replace('fmiVersion="2.0"', 'fmiVersion="3.0"')),
              "fmiVersion '3.0' (FMI 3): only FMI 2.0 co-simulation FMUs run here"),
    "model exchange": (dict(md=lambda t: re.sub(
        r"<CoSimulation[^>]*/>|<CoSimulation[^>]*>.*?</CoSimulation>",
        '<ModelExchange modelIdentifier="Environment"/>', t, flags=re.S)),
        "has no CoSimulation element (a model-exchange FMU)"),
    "huge description": (dict(md=lambda t: t.replace("<ModelVariables>",
                                                     BIG_COMMENT + "<ModelVariables>")),
                         "more than the 16,777,216 a model description may have here"),
    "many variables": (dict(md=lambda t: t.replace("<ModelVariables>",
                                                   "<ModelVariables>" + MANY)),
                       "variables, more than the 50,000 an FMU may have here"),
}


@pytest.mark.parametrize("kind", ["simulate", "sweep"])
@pytest.mark.parametrize("case", list(CASES))
def test_an_fmu_that_cannot_run_here_is_bad_input(environment, tmp_path, capsys, case, kind):
    if kind == "sweep" and case == "wrong binary":
        pytest.skip("a sweep reads the model descriptions only; the points load the binary")
    edits, words = CASES[case]
    fmu = _variant(environment, tmp_path / "foreign.fmu", **edits)
    scenario = tmp_path / "foreign.toml"
    scenario.write_text(SIMULATE.format(kind=kind, fmu_dir=FMU_DIR, fmu=fmu)
                        + (SWEEP if kind == "sweep" else ""))
    out, here = tmp_path / "out", Path.cwd()
    assert main(["run", str(scenario), "--out", str(out), "--scheduler", "none"]) == 2
    assert Path.cwd() == here, "fmpy left the process in the removed extraction folder"
    err = capsys.readouterr().err
    assert f"component 'Environment': {fmu}: " in err and words in err, err
    assert "Traceback" not in err and len(err) < 600, err
    assert not out.exists()
