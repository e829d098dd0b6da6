"""marey.render: an asset drawn headless into a numpy image."""
import numpy as np
import pytest

import marey


def draw(*args, **kw):
    try:
        return marey.render(*args, **kw)
    except (marey.NoDeviceError, marey.UnsupportedError) as e:
        pytest.skip("no rendering here: %s" % e)


def test_render_fox(shared):
    a = marey.load(shared / "models/Fox/Fox.glb")
    img = draw(a, "Run", 0.3, size=(160, 120))
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    # The fox is framed in the middle: the centre differs from the background corner.
    centre = img[50:70, 70:90].reshape(-1, 3).astype(int)
    assert np.abs(centre - img[0, 0].astype(int)).sum(axis=1).max() > 30
    # Two times of the run give two different pictures.
    assert np.any(draw(a, "Run", 0.8, size=(160, 120)) != img)


def test_render_arguments(shared):
    a = marey.load(shared / "models/Fox/Fox.glb")
    with pytest.raises(ValueError, match="style"):
        draw(a, 0, 0.0, style="oil")
    with pytest.raises(ValueError, match="size"):
        draw(a, 0, 0.0, size=(0, 10))


def test_render_chrono(shared):
    a = marey.load(shared / "models/CesiumMan/CesiumMan.glb")
    one = draw(a, 0, 0.0, size=(200, 100))
    plate = marey.render_chrono(a, 0, count=4, spread=(0, 0, 1.0), size=(200, 100))
    assert plate.shape == (100, 200, 3)
    assert np.any(plate != one)
    with pytest.raises(ValueError, match="count"):
        marey.render_chrono(a, 0, count=0)
