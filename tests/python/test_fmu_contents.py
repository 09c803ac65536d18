"""What every FMU carries besides its binaries (FMI 2.0.5 §2.3): documentation/index.html
that documents the interface actually in modelDescription.xml, the licence texts in
documentation/licenses/, and the `copyright` and `license` attributes."""
import html.parser
import pathlib
import zipfile

import pytest
from lxml import etree

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ["AdaptiveJacobianController", "PlanarArmPlant", "NullController"]


class Text(html.parser.HTMLParser):
    """The text, the headings and the links of an HTML page; fails on unbalanced tags."""

    VOID = {"meta", "br", "img", "hr", "link", "input"}

    def __init__(self):
        super().__init__()
        self.text, self.headings, self.links, self.stack = [], [], [], []

    def handle_starttag(self, tag, attrs):
        if tag not in self.VOID:
            self.stack.append(tag)
        self.links += [v for k, v in attrs if k == "href"]

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"</{tag}> closes {self.stack[-1:]}"
        self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)
        if self.stack and self.stack[-1] in ("h1", "h2"):
            self.headings.append(data.strip())


@pytest.mark.parametrize("model", MODELS)
def test_documentation_and_licences_inside_the_fmu(model):
    with zipfile.ZipFile(ROOT / "target" / "fmu" / f"{model}.fmu") as fmu:
        names = set(fmu.namelist())
        md = etree.fromstring(fmu.read("modelDescription.xml"))
        page = fmu.read("documentation/index.html").decode("utf-8")
        licences = {n: fmu.read(n).decode("utf-8") for n in names
                    if n.startswith("documentation/licenses/") and not n.endswith("/")}
    assert md.get("copyright", "").startswith("Copyright (c) ")
    assert "MIT OR Apache-2.0" in md.get("license", "")
    assert set(licences) == {f"documentation/licenses/{n}" for n in
                             ("LICENSE-MIT", "LICENSE-APACHE", "THIRD-PARTY.txt")}
    assert licences["documentation/licenses/LICENSE-MIT"] == (ROOT / "LICENSE-MIT").read_text()
    assert "Apache License" in licences["documentation/licenses/LICENSE-APACHE"]
    third = licences["documentation/licenses/THIRD-PARTY.txt"]
    assert "nalgebra" in third and "fmi-sys" in third and "libm" in third

    parser = Text()
    parser.feed(page)
    parser.close()
    assert not parser.stack, f"unclosed tags {parser.stack}"
    text = " ".join(parser.text)
    for heading in ("What it is", "Communication step", "How to couple it", "Limits",
                    "Interface", "Platforms", "Licence"):
        assert heading in parser.headings, f"{model}: no section {heading!r}"
    if model != "NullController":
        assert "Complexity" in text and "5070354" in text  # the paper
    # Every variable of the model description, with its unit, is documented.
    for v in md.iter("ScalarVariable"):
        name = v.get("name")
        base = name.split("[")[0]
        assert f">{base}<" in page or f">{base}[1.." in page, f"{model}: {name} undocumented"
        real = v.find("Real")
        if real is not None:
            assert f"<td>{real.get('unit')}</td>" in page.replace("&amp;", "&")
    # Links inside the FMU resolve.
    for link in parser.links:
        if "://" not in link:
            assert f"documentation/{link}" in names, f"broken link {link}"


FMI3_DIR = ROOT / "target" / "fmu3"
# Every FMU of scripts/build-fmus: the paper's and both of each robot in robots.txt.
ALL = MODELS + [f"{line.split()[0]}{role}"
                for line in (ROOT / "robots" / "robots.txt").read_text().splitlines()
                if line.strip() and not line.lstrip().startswith("#")
                for role in ("Controller", "Plant")]


@pytest.mark.parametrize("model", ALL)
def test_the_fmi3_archive_documents_its_fmi3_interface_and_platforms(model):
    """The FMI 3.0 archive's index.html (docs/fmi3.md) names that archive's variables as
    its modelDescription.xml has them (arrays, Float64/Int32, the FMI 3 value references)
    and its binaries/ folders, not the FMI 2 ones."""
    with zipfile.ZipFile(FMI3_DIR / f"{model}.fmu") as fmu:
        names = set(fmu.namelist())
        md = etree.fromstring(fmu.read("modelDescription.xml"))
        page = fmu.read("documentation/index.html").decode("utf-8")
    parser = Text()
    parser.feed(page)
    parser.close()
    assert md.get("fmiVersion") == "3.0"
    assert "FMI 3.0 Co-Simulation FMU" in " ".join(parser.text)
    rows = {}
    for tr in page.split("<tr>")[1:]:
        cells = [c.split("</td>")[0] for c in tr.split("<td>")[1:]]
        if cells:
            rows[cells[0].removeprefix("<code>").removesuffix("</code>")] = cells
    variables = [v for v in md.find("ModelVariables")]
    assert len(rows) == len(variables), model
    for v in variables:
        dims = v.findall("Dimension")
        name = v.get("name") + (f"[{dims[0].get('start')}]" if dims else "")
        assert name in rows, f"{model}: {name} undocumented"
        cells = rows[name]
        assert cells[2].split(" ")[0] == v.tag, (model, name)  # Float64, Int32
        assert cells[5] == v.get("valueReference"), (model, name)
        if v.get("unit"):
            assert cells[3] == v.get("unit"), (model, name)
    folders = {n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") == 2
               and not n.endswith("/")}
    assert folders and folders <= {"x86_64-linux", "x86_64-windows"}
    for f in folders:
        ext = "dll" if f.endswith("windows") else "so"
        assert f"<code>binaries/{f}/{model}.{ext}</code>" in page
    assert "binaries/linux64" not in page and "binaries/win64" not in page
