"""The Rust library's top-level modules (src/<module>.rs and src/<module>/) import each other
without a cycle (issue 17, item 6: control.rs and robust.rs imported each other). An edge
m -> d is any `crate::d` path in m's non-test code (comments and the `mod tests` blocks
and *_tests.rs files excluded), so `use` lines and inline paths both count. The Python
package's check is tests/python/test_cli.py::test_the_package_has_no_import_cycle."""
import pathlib
import re

SRC = pathlib.Path(__file__).resolve().parents[2] / "src"
TEST_MODULE = re.compile(r"^#\[cfg\(test\)\]\s*\n(\s*#\[path[^\n]*\]\s*\n)?\s*mod tests", re.M)


def top_level_modules():
    return ({p.stem for p in SRC.glob("*.rs")} - {"lib"}) | {
        p.name for p in SRC.iterdir() if p.is_dir() and p.name != "bin"}


def graph():
    modules = top_level_modules()
    edges = {m: set() for m in modules}
    for path in SRC.rglob("*.rs"):
        parts = path.relative_to(SRC).parts
        owner = parts[0] if len(parts) > 1 else path.stem
        if owner not in modules or path.name == "tests.rs" or path.name.endswith("_tests.rs"):
            continue
        text = path.read_text()
        test_block = TEST_MODULE.search(text)
        if test_block:
            text = text[:test_block.start()]
        code = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("//"))
        edges[owner] |= {d for d in re.findall(r"crate::(\w+)", code) if d in modules} - {owner}
    return edges


def test_the_graph_sees_the_known_imports():
    g = graph()
    # a check that cannot see an import could not find a cycle
    assert {"control", "robot"} <= g["robust"]
    assert {"adaptive", "robot"} <= g["control"]
    assert "chain" in g["models"]


def test_the_library_modules_have_no_import_cycle():
    g = graph()

    def visit(m, path):
        for d in sorted(g[m]):
            assert d not in path, f"import cycle: {' -> '.join(path + [d])}"
            visit(d, path + [d])

    for m in sorted(g):
        visit(m, [m])
