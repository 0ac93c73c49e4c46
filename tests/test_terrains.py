"""Every terrain: height and analytic gradient (vs central differences), and its file form."""

from __future__ import annotations

import numpy as np
import pytest

from vhwalkgen.errors import ConfigError
from vhwalkgen.terrain import (
    FlatTerrain,
    HeightmapTerrain,
    Sine2DTerrain,
    SineTerrain,
    SlopeTerrain,
    StairsTerrain,
    terrain_from_dict,
)

RNG = np.random.default_rng(7)
MAP = RNG.normal(size=(30, 12)) * 0.02

TERRAINS = {
    "flat": FlatTerrain(0.2),
    "sine": SineTerrain(0.3, 1.0),
    "slope": SlopeTerrain(0.12, 35.0, 0.1),
    "sine2d": Sine2DTerrain(0.2, 1.3, 0.05, 4.0, 0.1),
    "stairs": StairsTerrain.staircase(0.6, 0.3, 0.05, 3, 2),
    "heightmap": HeightmapTerrain(MAP, 0.1, (-0.5, -0.6)),
}


def points(terrain, n=200):
    if isinstance(terrain, HeightmapTerrain):
        return RNG.uniform(-0.45, 2.3, n), RNG.uniform(-0.55, 0.45, n)
    return RNG.uniform(-1.0, 3.5, n), RNG.uniform(-0.5, 0.5, n)


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_gradient_matches_central_differences(name):
    terrain = TERRAINS[name]
    x, y = points(terrain)
    h = 1e-6
    gx, gy = terrain.gradient(x, y)
    fx = (terrain.height(x + h, y) - terrain.height(x - h, y)) / (2 * h)
    fy = (terrain.height(x, y + h) - terrain.height(x, y - h)) / (2 * h)
    assert np.max(np.abs(gx - fx)) < 1e-6
    assert np.max(np.abs(gy - fy)) < 1e-6
    assert terrain.height(x, y).shape == x.shape


@pytest.mark.parametrize("name", sorted(TERRAINS))
@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
def test_height_and_gradient_in_one_call_equal_the_two_calls(name, shape):
    terrain = TERRAINS[name]
    x, y = points(terrain, int(np.prod(shape)))
    x, y = x.reshape(shape), y.reshape(shape)
    height, gx, gy = terrain.height_and_gradient(x, y)
    expected_gx, expected_gy = terrain.gradient(x, y)
    for value, expected in ((height, terrain.height(x, y)), (gx, expected_gx), (gy, expected_gy)):
        assert np.shape(value) == shape
        np.testing.assert_array_equal(value, expected)


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_one_point_as_floats_equals_the_array_query_bit_for_bit(name):
    """A query with Python floats (the loops' scalar fast path) gives the array query's values."""
    terrain = TERRAINS[name]
    x, y = points(terrain, 50)
    height, gx, gy = terrain.height_and_gradient(x, y)
    for i in range(x.size):
        one = terrain.height_and_gradient(float(x[i]), float(y[i]))
        assert [np.shape(v) for v in one] == [(), (), ()]
        assert [float(v) for v in one] == [height[i], gx[i], gy[i]]
        assert float(terrain.height(float(x[i]), 0)) == terrain.height(x[i : i + 1], np.zeros(1))[0]


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_round_trip_through_dict(name):
    terrain = TERRAINS[name]
    again = terrain_from_dict(terrain.to_dict())
    x, y = points(terrain, 50)
    assert np.allclose(again.height(x, y), terrain.height(x, y), atol=1e-12)


def test_slope_rises_along_its_direction():
    t = SlopeTerrain(0.1, 90.0)
    assert t.height(0.0, 1.0) == pytest.approx(0.1)
    assert t.height(1.0, 0.0) == pytest.approx(0.0, abs=1e-15)


def test_stairs_treads_are_flat_and_levels_exact():
    t = StairsTerrain.staircase(start=0.6, tread=0.3, rise=0.05, up=3, down=3)
    treads = np.array([0.0, 0.75, 1.05, 1.5, 1.95, 2.25, 3.5])
    assert np.allclose(t.height(treads, 0.0), [0.0, 0.05, 0.1, 0.15, 0.1, 0.05, 0.0])
    assert np.allclose(t.gradient(treads, 0.0)[0], 0.0)
    # The riser is smooth: the slope is continuous and peaks mid-riser at 1.875 rise / width.
    gx, _ = t.gradient(np.array([0.6]), 0.0)
    assert gx[0] == pytest.approx(1.875 * 0.05 / 0.05)


def test_stairs_reject_overlapping_risers():
    with pytest.raises(ConfigError, match="terrain.edges"):
        StairsTerrain((0.0, 0.02), (0.1, 0.2), 0.05)


def test_heightmap_interpolates_its_grid_and_loads_files(tmp_path):
    t = TERRAINS["heightmap"]
    i, j = 7, 5
    assert t.height(-0.5 + 0.1 * i, -0.6 + 0.1 * j) == pytest.approx(MAP[i, j], abs=1e-12)
    np.save(tmp_path / "map.npy", MAP)
    loaded = terrain_from_dict(
        {"kind": "heightmap", "file": str(tmp_path / "map.npy"), "resolution": 0.1, "origin": [-0.5, -0.6]}
    )
    assert loaded.height(0.33, -0.2) == pytest.approx(t.height(0.33, -0.2))


def test_heightmap_from_greyscale_image(tmp_path):
    import matplotlib.image as mpimg

    grey = np.linspace(0.0, 1.0, 8)[None, :].repeat(6, axis=0)  # brighter to the right (+x)
    mpimg.imsave(tmp_path / "map.png", grey, cmap="gray", vmin=0.0, vmax=1.0)
    t = HeightmapTerrain.from_file(tmp_path / "map.png", resolution=0.1, scale=0.2)
    assert t.heights.shape == (8, 6)
    assert t.height(0.7, 0.2) > t.height(0.0, 0.2)
    assert t.height(0.7, 0.2) == pytest.approx(0.2, abs=0.01)


@pytest.mark.parametrize(
    "spec, field",
    [
        ({"kind": "sine", "amplitude": float("nan")}, "terrain.amplitude"),
        ({"kind": "slope", "tilt": 1.0}, "terrain.tilt"),
        ({"kind": "stairs", "edges": 1.0, "levels": [0.1]}, "terrain.edges"),
        ({"kind": "heightmap", "file": "/nonexistent.npy", "resolution": 0.1}, "terrain.file"),
        ({"kind": ["sine"]}, "terrain.kind"),
        ({"kind": "lava"}, "terrain.kind"),
    ],
)
def test_bad_terrain_specs_name_the_field(spec, field):
    with pytest.raises(ConfigError) as error:
        terrain_from_dict(spec)
    assert error.value.field == field
