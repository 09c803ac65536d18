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
