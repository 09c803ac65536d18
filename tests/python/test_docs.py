"""docs/control-law.md is a copy of the workspace's shared spec; where the shared copy is
present (developers' machines and CI lay it beside the checkout), the two must agree."""
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "docs" / "control-law.md"


@pytest.mark.skipif(not SHARED.is_file(), reason="no shared/ beside this checkout")
def test_control_law_copy_is_current():
    copy = (ROOT / "docs" / "control-law.md").read_text()
    body = copy.split("\n", 1)[1]  # the first line says where it comes from
    assert body == SHARED.read_text(), "docs/control-law.md differs from shared/docs"
