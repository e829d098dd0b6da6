"""Bad files raise marey.Error subclasses that say where."""
import pytest

import marey


def test_missing_file(tmp_path):
    with pytest.raises(marey.FileError) as e:
        marey.load(tmp_path / "absent.glb")
    assert isinstance(e.value, OSError) and isinstance(e.value, marey.Error)
    assert e.value.file.endswith("absent.glb")
    assert "absent.glb" in str(e.value)


def test_gltf_syntax_error_has_line_and_column(tmp_path):
    p = tmp_path / "bad.gltf"
    p.write_text('{\n  "asset": {"version": "2.0"},\n  "nodes": [ {"name": "a",, } ]\n}\n')
    with pytest.raises(marey.ParseError) as e:
        marey.load(p)
    err = e.value
    assert err.file.endswith("bad.gltf")
    assert err.line == 3 and err.column is not None
    assert err.message and err.result == 4


def test_gltf_invalid_data_has_json_path(tmp_path):
    p = tmp_path / "bad_index.gltf"
    p.write_text('{"asset": {"version": "2.0"}, "nodes": [{"children": [5]}]}')
    with pytest.raises(marey.Error) as e:
        marey.load(p)
    assert e.value.path and "nodes[0]" in e.value.path


def test_urdf_error_has_line(tmp_path):
    p = tmp_path / "bad.urdf"
    p.write_text('<robot name="r">\n  <link name="a"/>\n  <link name="b"/>\n'
                 '  <joint name="j" type="revolute">\n    <parent link="a"/>\n    <child link="b"/>\n'
                 '  </joint>\n</robot>\n')
    with pytest.raises(marey.Error) as e:
        marey.Chain.from_urdf(p)
    assert e.value.file.endswith("bad.urdf") and e.value.line == 4


def test_truncated_glb(tmp_path, shared):
    data = (shared / "models/Fox/Fox.glb").read_bytes()
    p = tmp_path / "cut.glb"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(marey.Error) as e:
        marey.load(p)
    assert e.value.file.endswith("cut.glb")
