"""The dataset's self-description matches the code: face table, intrinsics, a complete field dictionary."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from svlight.dataset.layout import DIMS, IMAGES_SCHEMA, PROBES_SCHEMA
from svlight.dataset.metadata import array_attrs, face_table, field_dictionary
from svlight.geometry.cubemap import texel_directions
from svlight.mitsuba.sensors import camera_frame, pixel_directions
from svlight.schemas.split import HOUSE_INDEX_SCHEMA
from svlight.stages.split import camera_to_world, intrinsics

DOC = Path(__file__).resolve().parent.parent / "docs" / "conventions.md"


def test_face_table_matches_the_texel_directions_and_the_docs() -> None:
    n = 4
    dirs = texel_directions(n)
    axis = {"+X": (0, 1), "-X": (0, -1), "+Y": (1, 1), "-Y": (1, -1), "+Z": (2, 1), "-Z": (2, -1)}
    doc_rows = re.findall(r"^\| ([+−-][XYZ]) \| (\d) \| ([+−-][XYZ]) \| ([+−-][XYZ]) \| ([+−-][XYZ]) \|$",
                          DOC.read_text(), flags=re.M)
    assert len(doc_rows) == 6
    for f, row in enumerate(face_table()):
        i, s = axis[row["looks_along"]]
        assert np.all(np.sign(dirs[f, ..., i]) == s)  # the face looks along its axis
        i, s = axis[row["image_right"]]
        assert s * (dirs[f, 0, -1, i] - dirs[f, 0, 0, i]) > 0  # columns grow along "image right"
        i, s = axis[row["image_down"]]
        assert s * (dirs[f, -1, 0, i] - dirs[f, 0, 0, i]) > 0  # rows grow along "image down"
        doc = tuple(c.replace("−", "-") for c in doc_rows[f])
        assert doc == (row["face"], str(f), row["looks_along"], row["image_right"], row["image_down"])


def test_intrinsics_reproject_the_camera_rays() -> None:
    w, h, fov = 64, 48, 57.0
    k = intrinsics(w, h, fov)
    pose = {"origin": [1.0, 1.5, 2.0], "target": [0.3, 1.2, 0.5], "up": [0.0, 1.0, 0.0]}
    m = np.asarray(camera_to_world(pose)).reshape(4, 4)
    frame = camera_frame(pose["origin"], pose["target"], pose["up"])
    assert np.allclose(m[:3, :3], frame) and np.allclose(m[:3, 3], pose["origin"])
    u, v = np.array([0.5, 10.5, 63.5]), np.array([0.5, 30.5, 47.5])
    d_cam = pixel_directions(frame, fov, w, h, u, v) @ frame  # camera-frame directions (x right, y up, z back)
    # pinhole with y up and z backward: u = cx + fx x / -z, v = cy - fy y / -z
    assert np.allclose(k["cx_px"] + k["fx_px"] * d_cam[:, 0] / -d_cam[:, 2], u)
    assert np.allclose(k["cy_px"] - k["fy_px"] * d_cam[:, 1] / -d_cam[:, 2], v)


def test_every_column_and_array_is_described() -> None:
    fields = field_dictionary(64, 20.0)
    assert set(fields["images.parquet"]) == set(IMAGES_SCHEMA.names)
    assert set(fields["probes.parquet"]) == set(PROBES_SCHEMA.names)
    assert set(fields["houses.parquet"]) == set(HOUSE_INDEX_SCHEMA.names)
    assert set(fields["<split>.zarr"]) == set(DIMS)
    for name in DIMS:
        a = array_attrs(name, 20.0, 64)
        assert a["long_name"] and a["units"] and a["dimensions"] == list(DIMS[name])
    assert array_attrs("depth_cube", 12.5, 8)["no_hit_value"] == 12.5
