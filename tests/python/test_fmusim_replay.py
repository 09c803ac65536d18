"""scripts/fmusim-replay (python/ajfmu/fmusim_replay.py) without fmusim: the FMI 3 form
of the cross-check inputs it gives fmusim names exactly the FMI 3 archives' input arrays,
with as many elements as their <Dimension>, and the outputs split back into the scalars of
the reference files. (fmusim itself is built beside the project, never by scripts/test:
docs/compatibility.md.)"""
import pytest
from fmpy import read_model_description

from ajfmu import fmusim_replay as fr

FMU3 = fr.FMU_DIRS[3]


@pytest.mark.parametrize("model", fr.MODELS)
def test_the_fmi3_input_file_names_the_fmi3_input_arrays(model):
    path = FMU3 / f"{model}.fmu"
    assert path.is_file(), f"{path} is missing: build the FMUs with scripts/build-fmus"
    md = read_model_description(str(path))
    arrays = {v.name: v for v in md.modelVariables}
    names, rows = fr.read_csv(fr.CROSS_CHECK / model / f"{model}_in.csv")
    grouped, cells = fr.group_arrays(names, rows)
    assert grouped[0] == "time" and len(grouped) < len(names)
    for j, name in enumerate(grouped[1:], start=1):
        v = arrays[name]
        assert v.causality == "input" and v.type == "Float64", name
        n = int(v.dimensions[0].start) if v.dimensions else 1
        assert all(len(row[j].split()) == n for row in cells), name
    # Split back, the columns are the original scalars with the same numbers.
    back = fr.split_arrays(grouped, cells)
    assert list(back) == names
    for j, name in enumerate(names):
        assert back[name] == [float(r[j]) for r in rows]


def test_elements_out_of_order_are_refused():
    with pytest.raises(ValueError, match="out of order"):
        fr.group_arrays(["time", "a[2]", "a[1]"], [["0", "1", "2"]])
    with pytest.raises(ValueError, match="out of order"):
        fr.group_arrays(["time", "a[1]", "a[3]"], [["0", "1", "2"]])


def test_without_fmusim_it_skips(monkeypatch, capsys):
    monkeypatch.delenv("FMUSIM2", raising=False)
    monkeypatch.delenv("FMUSIM3", raising=False)
    assert fr.main([]) == 0
    assert "skipped, no fmusim given" in capsys.readouterr().out
