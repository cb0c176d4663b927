"""Map files read as Nav2's map_server reads them: shade, negate, the three modes, alpha, and the y axis."""

import numpy as np
import pytest
import yaml
from PIL import Image

from sepso_sim.map_file import load_map_yaml, occupancy_values, shipped_map


def write_map(tmp_path, pixels, image_mode="L", name="m.pgm", **fields):
    """An image of ``pixels`` (rows top first) and its YAML; returns the YAML path."""
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), image_mode).save(tmp_path / name)
    doc = {"image": name, "resolution": 0.5, "origin": [1.0, 2.0, 0.0], "negate": 0, "occupied_thresh": 0.65,
           "free_thresh": 0.25, **fields}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path / "m.yaml"


def grid(path):
    ov = occupancy_values(load_map_yaml(path))
    return ov.values.reshape(ov.height, ov.width)


def test_trinary_thresholds_the_darkness_and_the_first_image_row_is_the_top(tmp_path):
    # occupancy 1 - shade: 0 -> 1.0 (occupied), 254 -> 0.004 (free), 205 -> 0.196 (free below 0.25), 128 -> 0.498 (unknown)
    path = write_map(tmp_path, [[0, 254, 205], [128, 255, 0]])
    assert grid(path).tolist() == [[-1, 0, 100], [100, 0, 0]]  # row 0 is the image's bottom row


def test_negate_makes_white_occupied(tmp_path):
    assert grid(write_map(tmp_path, [[0, 255, 128]], negate=1)).tolist() == [[0, 100, -1]]


def test_thresholds_are_strict_as_in_map_server(tmp_path):
    # 1 - 89/255 = 0.651 > 0.65 is occupied; 1 - 90/255 = 0.647 is not; 1 - 192/255 = 0.247 < 0.25 is free
    assert grid(write_map(tmp_path, [[89, 90, 192, 191]])).tolist() == [[100, -1, 0, -1]]


def test_scale_maps_between_the_thresholds_linearly_and_transparent_pixels_are_unknown(tmp_path):
    rgba = [[[0, 0, 0, 255], [128, 128, 128, 255], [128, 128, 128, 100], [255, 255, 255, 255]]]
    path = write_map(tmp_path, rgba, "RGBA", name="m.png", mode="scale")
    occ = 1 - 128 / 255
    assert grid(path).tolist() == [[100, round((occ - 0.25) / 0.4 * 100), -1, 0]]


def test_raw_takes_the_pixel_value_when_it_is_an_occupancy(tmp_path):
    assert grid(write_map(tmp_path, [[0, 37, 100, 101, 255]], mode="raw")).tolist() == [[0, 37, 100, -1, -1]]


def test_colour_pixels_are_read_by_the_mean_of_their_channels(tmp_path):
    rgb = [[[255, 0, 0], [0, 0, 0], [255, 255, 200]]]  # means 85 (occ 0.67), 0, 236.7 (occ 0.07)
    assert grid(write_map(tmp_path, rgb, "RGB", name="m.png")).tolist() == [[100, 100, 0]]


def test_trinary_averages_alpha_in_as_opacity(tmp_path):
    # a white pixel, fully transparent: mean of (255, 255, 255, 0) = 191.25, occupancy 0.25: unknown, not free
    path = write_map(tmp_path, [[[255, 255, 255, 0], [255, 255, 255, 255]]], "RGBA", name="m.png")
    assert grid(path).tolist() == [[-1, 0]]


def test_resolution_and_origin_place_the_grid(tmp_path):
    ov = occupancy_values(load_map_yaml(write_map(tmp_path, [[0, 255], [255, 255], [255, 255]])))
    g = ov.grid_map()
    assert (ov.width, ov.height) == (2, 3)
    b = g.bounds
    assert (b.xmin, b.ymin, b.xmax, b.ymax) == (1.0, 2.0, 2.0, 3.5)
    assert g.occupied[g.cell_of(1.2, 3.3)]  # the image's top-left pixel is the map's top-left cell


@pytest.mark.parametrize("fields, reason", [
    ({"resolution": 0}, "resolution: must be > 0"),
    ({"origin": [0, 0]}, "origin: expected [x, y, yaw]"),
    ({"free_thresh": 0.7}, "need 0 <= free < occupied <= 1"),
    ({"mode": "fancy"}, "mode: expected one of"),
    ({"negate": 2}, "negate: expected 0 or 1"),
    ({"colour": "blue"}, "unknown field colour"),
    ({"resolution": float("nan")}, "resolution: expected a finite number"),
])
def test_bad_map_yaml_names_the_file_and_the_field(tmp_path, fields, reason):
    with pytest.raises(ValueError) as err:
        load_map_yaml(write_map(tmp_path, [[0]], **fields))
    assert "m.yaml" in str(err.value) and reason in str(err.value)


def test_a_missing_image_names_the_image(tmp_path):
    path = write_map(tmp_path, [[0]])
    (tmp_path / "m.pgm").unlink()
    with pytest.raises(ValueError, match="m.pgm"):
        occupancy_values(load_map_yaml(path))


@pytest.mark.parametrize("name, size, resolution", [("depot", (604, 307), 0.05), ("warehouse", (1006, 1674), 0.03)])
def test_the_shipped_maps_read_with_their_sizes(name, size, resolution):
    ov = occupancy_values(load_map_yaml(shipped_map(name)))
    assert (ov.width, ov.height) == size and ov.resolution == resolution
    assert (ov.values == 100).sum() > 1000 and (ov.values == 0).sum() > ov.values.size // 2
