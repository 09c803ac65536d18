"""terminalsAndIcons/terminalsAndIcons.xml of every FMI 3 archive (target/fmu3, issue 21,
docs/fmi3.md "Terminals"; FMI 3.0.2 §2.4.9):

- valid against fmpy's copy of the standard's schema (fmpy/schema/fmi3/
  fmi3TerminalsAndIcons.xsd), with the model description's fmiVersion;
- a controller has the terminals `measurement` (theta, theta_dot, x, x_dot: its inputs)
  and `command` (u: its output), a plant the same terminals with the same member names
  and the opposite causality (the names are the connector's of control-law.md: the
  plant measures θ, θ̇, x, ẋ and is driven by u); every member names a variable of the
  model description, as a whole array or, for a vector with elements in different units,
  as its scalars;
- so a tool can connect each pair terminal to terminal ("plug": every member present and
  matching by memberName): each controller/plant pair of scripts/build-fmus matches,
  member by member, output to input of the same size.
"""

import pathlib
import zipfile

import fmpy
import pytest
from fmpy import read_model_description
from lxml import etree

from ajfmu import cosim

FMU3_DIR = cosim.REPO / "target" / "fmu3"
ROBOTS = [line.split()[0] for line in (cosim.REPO / "robots" / "robots.txt").read_text()
          .splitlines() if line.strip() and not line.lstrip().startswith("#")]
PAIRS = [("AdaptiveJacobianController", "PlanarArmPlant"), ("NullController", "PlanarArmPlant")] \
    + [(f"{r}Controller", f"{r}Plant") for r in ROBOTS]
ALL = sorted({name for pair in PAIRS for name in pair})
PATH = "terminalsAndIcons/terminalsAndIcons.xml"
SCHEMA = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3TerminalsAndIcons.xsd"
# The connectors of the closed loop (control-law.md): what the plant measures, what drives it.
CONNECTORS = {"measurement": ["theta", "theta_dot", "x", "x_dot"], "command": ["u"]}


def fmu3(name):
    path = FMU3_DIR / f"{name}.fmu"
    assert path.is_file(), f"{path} is missing: build the FMUs with scripts/build-fmus"
    return path


@pytest.fixture(scope="module")
def schema():
    # lxml resolves the schema's includes (fmi3Terminal.xsd, fmi3Annotation.xsd) beside it.
    return etree.XMLSchema(etree.parse(str(SCHEMA)))


def terminals(name):
    """{terminal name: (element, [(variableName, memberName, variableKind)])}."""
    with zipfile.ZipFile(fmu3(name)) as z:
        root = etree.fromstring(z.read(PATH))
    return root, {t.get("name"): (t, [(m.get("variableName"), m.get("memberName"),
                                       m.get("variableKind"))
                                      for m in t.findall("TerminalMemberVariable")])
                  for t in root.iter("Terminal")}


def variables(name):
    return {v.name: v for v in read_model_description(str(fmu3(name))).modelVariables}


def size(v):
    return int(v.dimensions[0].start) if v.dimensions else 1


@pytest.mark.parametrize("name", ALL)
def test_the_terminals_are_valid_and_name_the_connectors_variables(name, schema):
    root, found = terminals(name)
    schema.assertValid(root)
    md = read_model_description(str(fmu3(name)))
    assert root.get("fmiVersion") == md.fmiVersion == "3.0"
    assert list(found) == ["measurement", "command"]
    controller = name.endswith("Controller")
    by_name = variables(name)
    for terminal, bases in CONNECTORS.items():
        element, members = found[terminal]
        assert element.get("matchingRule") == "plug"
        # A controller reads the measurement and writes the command; a plant the reverse.
        want = "input" if (terminal == "measurement") == controller else "output"
        names = [m[0] for m in members]
        assert [m[1] for m in members] == names, "memberName = variableName"
        assert {m[2] for m in members} == {"signal"}
        assert len(set(names)) == len(names)
        # Each connector variable is there, whole or as its scalars, and nothing else.
        assert sorted({n.split("[")[0] for n in names}) == sorted(bases)
        for n in names:
            assert n in by_name, f"{name}: {terminal} member {n} is no variable"
            assert by_name[n].causality == want, f"{name}: {n}"
        # Every input or output of a connector variable is a member.
        for v in by_name.values():
            if v.name.split("[")[0] in bases and v.causality in ("input", "output"):
                assert v.name in names, f"{name}: {v.name} is in no terminal"


@pytest.mark.parametrize("controller,plant", PAIRS)
def test_each_pair_connects_terminal_to_terminal(controller, plant):
    _, c_terms = terminals(controller)
    _, p_terms = terminals(plant)
    c_vars, p_vars = variables(controller), variables(plant)
    assert list(c_terms) == list(p_terms)
    for terminal in c_terms:
        c_members = {m[1]: m[0] for m in c_terms[terminal][1]}
        p_members = {m[1]: m[0] for m in p_terms[terminal][1]}
        assert set(c_members) == set(p_members), f"{terminal}: plug matching by memberName"
        for member in c_members:
            cv, pv = c_vars[c_members[member]], p_vars[p_members[member]]
            assert {cv.causality, pv.causality} == {"input", "output"}, member
            assert size(cv) == size(pv) and cv.unit == pv.unit, member
