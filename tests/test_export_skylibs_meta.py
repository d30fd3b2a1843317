"""skylibs reads svlight's exports as they are: latlong (with its sidecar) against the cross, converted by skylibs."""

from __future__ import annotations

import envmap  # skylibs, in the test extra: the reader this export is for, not a re-implementation of it
import numpy as np
import pytest

from svlight.export.dataset import probe_layout
from svlight.export.exr import write_exr
from svlight.export.latlong import skylibs_latlong_directions
from svlight.export.skylibs_meta import sidecar_path, write_sidecar
from svlight.geometry.cubemap import face_axes, texel_directions

N, H = 32, 64
AXIS = np.array([0.48, 0.6, -0.64])  # no symmetry of the cube or of either latlong layout maps it to itself


def _radiance(d: np.ndarray) -> np.ndarray:
    """A smooth, strongly directional RGB radiance: a 180-degree turn or a half-pixel shift shows."""
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    lobe = np.exp(2.0 * (d @ AXIS))
    return np.stack([lobe, 0.5 * lobe + d[..., 0] + 1.5, 1.0 + 0.3 * d[..., 1]], axis=-1)


def _face_edge_texels(d: np.ndarray, n: int) -> np.ndarray:
    """Distance of each direction from the nearest cube-face edge, in texels of an n x n face."""
    d = d.reshape(-1, 3)
    best = np.full(len(d), -np.inf)
    for f in range(6):
        fwd, right, down = (np.asarray(a) for a in face_axes(f))
        depth = d @ fwd
        a, b = (d @ right) / np.where(depth > 0, depth, 1), (d @ down) / np.where(depth > 0, depth, 1)
        inside = (depth > 0) & (np.abs(a) <= 1) & (np.abs(b) <= 1)
        best = np.where(inside, (1 - np.maximum(np.abs(a), np.abs(b))) * n / 2, best)
    return best


def _write(tmp_path, fmt: str, cube: np.ndarray, depth: np.ndarray, skylibs_format: str | None):
    rgb, z, attr = probe_layout(fmt, cube, depth, H)
    path = tmp_path / f"{fmt}.exr"
    write_exr(path, rgb, envmap=attr)
    if skylibs_format:
        write_sidecar(path, skylibs_format)
    return path


def test_skylibs_latlong_agrees_with_the_cross_converted_by_skylibs(tmp_path) -> None:
    cube = _radiance(texel_directions(N)).astype(np.float32)
    depth = np.ones(cube.shape[:3], np.float32)
    lat_path = _write(tmp_path, "skylibs-latlong", cube, depth, "latlong")
    cross_path = _write(tmp_path, "skylibs-cross", cube, depth, "cube")
    assert sidecar_path(lat_path).name == "skylibs-latlong.meta.xml"

    lat = envmap.EnvironmentMap(str(lat_path))  # no format argument: the sidecar says latlong
    cross = envmap.EnvironmentMap(str(cross_path))
    assert (lat.format_, cross.format_) == ("latlong", "cube")
    converted = cross.copy().convertTo("latlong", H).data

    # skylibs' own pixel directions are the ones the exporter sampled
    x, y, z, _ = lat.worldCoordinates()
    assert np.allclose(np.stack([x, y, z], -1), skylibs_latlong_directions(H), atol=1e-5)

    dirs = skylibs_latlong_directions(H)
    away = _face_edge_texels(dirs, N).reshape(H, 2 * H) > 1.5  # skylibs' cross interpolation blends cells there
    rel = np.abs(lat.data - converted) / np.abs(converted)
    assert away.mean() > 0.6
    assert rel[away].max() < 0.01, rel[away].max()
    # and both are the radiance svlight stored, at skylibs' pixel centres
    assert np.median(np.abs(lat.data - _radiance(dirs)) / _radiance(dirs)) < 0.005


def test_openexr_latlong_is_not_skylibs_latlong(tmp_path) -> None:
    """The guard can fail: OpenEXR's layout read as skylibs' latlong is off by far more than 1%."""
    cube = _radiance(texel_directions(N)).astype(np.float32)
    path = _write(tmp_path, "exr-latlong", cube, np.ones(cube.shape[:3], np.float32), "latlong")
    wrong = envmap.EnvironmentMap(str(path)).data
    truth = _radiance(skylibs_latlong_directions(H))
    assert np.median(np.abs(wrong - truth) / truth) > 0.1


def test_sidecar_names_the_format_and_refuses_others(tmp_path) -> None:
    path = write_sidecar(tmp_path / "p_depth.exr", "cube")
    assert path == tmp_path / "p_depth.meta.xml"
    from envmap.xmlhelper import EnvmapXMLParser

    assert EnvmapXMLParser(str(path)).getFormat() == "cube"
    with pytest.raises(ValueError, match="skylibs format"):
        write_sidecar(tmp_path / "x.exr", "sphere-ish")
