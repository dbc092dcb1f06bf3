"""apm.SceneError.from_message takes the engine's scene messages apart (the forms of
engine/scene's errors: a YAML mark, a mesh file's line, a file alone, an override)."""

import pytest

from apm.errors import SceneError


@pytest.mark.parametrize("text, file, line, column, message", [
    ("my scene.yaml:12:5: unknown key 'radus' in sphere", "my scene.yaml", 12, 5,
     "unknown key 'radus' in sphere"),
    ("meshes/m.obj:7: face index 9: out of range", "meshes/m.obj", 7, 0,
     "face index 9: out of range"),
    ("x.yaml: scene file not found", "x.yaml", 0, 0, "scene file not found"),
    ("<dict>:3:14: expected an integer, got 'wide'", "<dict>", 3, 14,
     "expected an integer, got 'wide'"),
    ("--set image.width=-5: must be at least 1", "", 0, 0,
     "--set image.width=-5: must be at least 1"),
])
def test_location_taken_apart(text, file, line, column, message):
    e = SceneError.from_message(text)
    assert isinstance(e, ValueError) and str(e) == text
    assert (e.file, e.line, e.column, e.message) == (file, line, column, message)
