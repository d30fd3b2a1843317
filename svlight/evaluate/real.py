"""Real photographs with HDR light probes at given pixels (the paper's §5.2 test set), read and scored.

Folder layout (one sub-folder per scene; names are free)::

    real/
      <scene>/
        image.exr | image.hdr | image.png | image.jpg     exactly one: the photograph
        probes.json                                     the probes measured in it
        probe_0.exr, probe_1.exr, ...                   one HDR light probe each

``probes.json``::

    {"probes": [{"u": 412, "v": 305, "probe": "probe_0.exr"},
                {"u": 120, "v": 350, "probe": "probe_1.exr", "format": "latlong", "center": false}]}

- ``u``, ``v``: pixel column / row of the probe in the photograph, from its top-left corner.
- ``probe``: an EXR/HDR file (relative to the scene folder) holding linear radiance, **in the
  camera's axes** (x image right, y image up, z backward: the probe frame of docs/conventions.md; rotate a
  chrome-ball or panorama capture into it first, as the paper does), either
  - a **cubemap** strip ``N × 6N``: the faces side by side in the order +X, −X, +Y, −Y, +Z, −Z,
    each as its 90° camera sees it (the face table of docs/conventions.md; what the batch sensor renders), or
  - a **latlong** map ``H × 2H`` in Mitsuba's envmap parameterisation
    (``svlight.geometry.cubemap.latlong_directions``: row 0 up, column 0 looking along −z).
- ``format`` (optional): ``"cubemap"`` or ``"latlong"``; by default 6:1 means cubemap, 2:1 latlong.
- ``center`` (optional): the paper's manual center / off-center label; without it the
  evaluation applies ``EvaluateConfig.center_fraction``.

The true SH of a probe is its projection (``svlight.sh.projection``, degrees 0-5); the true relit
objects are rendered from the full probe (``relight.relight_envmap``) after averaging it down to at
most 32×32 per face or 64×128 (latlong): irradiance is so smooth that this changes it by < 0.1%.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from svlight.evaluate.baselines import global_estimate
from svlight.sh.relight import NormalMap, relight_envmap
from svlight.evaluate.scoring import TrueRenderer
from svlight.geometry.cubemap import latlong_directions, latlong_solid_angles, texel_directions, texel_solid_angles
from svlight.sh.projection import project_cubemap, project_latlong
from svlight.train.image_io import IMAGE_SUFFIXES, read_image, write_exr
from svlight.train.augment import Augmentation
from svlight.train.inference import predict_batches
from svlight.train.batches import collate
from svlight.train.samples import build_sample, resize_image

PROBES_FILE = "probes.json"
MAX_FACE = 32
MAX_LATLONG_H = 64


@dataclass
class Envmap:
    """A probe as texels: ``radiance [T, 3]``, unit ``dirs [T, 3]``, ``solid_angles [T]``."""

    radiance: np.ndarray
    dirs: np.ndarray
    solid_angles: np.ndarray


@dataclass
class RealProbe:
    u: int
    v: int
    light_sh: np.ndarray  # [36, 3]
    env: Envmap  # reduced resolution, for the true relighting
    center: bool | None = None


@dataclass
class RealScene:
    name: str
    image: np.ndarray  # [H, W, 3]
    is_hdr: bool
    probes: list[RealProbe] = field(default_factory=list)


def strip_to_cubemap(strip: np.ndarray) -> np.ndarray:
    """``[N, 6N, C]`` strip -> ``[6, N, N, C]`` cubemap."""
    n = strip.shape[0]
    if strip.shape[1] != 6 * n:
        raise ValueError(f"a cubemap strip must be N × 6N, got {strip.shape[:2]}")
    return np.ascontiguousarray(strip.reshape(n, 6, n, -1).transpose(1, 0, 2, 3))


def cubemap_to_strip(cube: np.ndarray) -> np.ndarray:
    """``[6, N, N, C]`` cubemap -> ``[N, 6N, C]`` strip (faces side by side)."""
    _, n, _, c = cube.shape
    return np.ascontiguousarray(cube.transpose(1, 0, 2, 3).reshape(n, 6 * n, c))


def _envmap_cubemap(cube: np.ndarray) -> Envmap:
    n = cube.shape[1]
    if n > MAX_FACE:
        cube = np.stack([resize_image(f, MAX_FACE, MAX_FACE) for f in cube])
        n = MAX_FACE
    return Envmap(cube.reshape(-1, 3), texel_directions(n).reshape(-1, 3), texel_solid_angles(n).reshape(-1))


def _envmap_latlong(img: np.ndarray) -> Envmap:
    h = img.shape[0]
    if h > MAX_LATLONG_H:
        img = resize_image(img, 2 * MAX_LATLONG_H, MAX_LATLONG_H)
        h = MAX_LATLONG_H
    return Envmap(img.reshape(-1, 3), latlong_directions(h, 2 * h).reshape(-1, 3),
                  latlong_solid_angles(h, 2 * h).reshape(-1))


def read_probe(path: str | Path, fmt: str | None = None) -> tuple[np.ndarray, Envmap]:
    """``(light_sh [36, 3], reduced envmap)`` of a cubemap-strip or latlong probe file."""
    img, is_hdr = read_image(path)
    if not is_hdr:
        raise ValueError(f"{path}: a light probe must be HDR (EXR or HDR), not an LDR image")
    h, w = img.shape[:2]
    fmt = fmt or ("cubemap" if w == 6 * h else "latlong" if w == 2 * h else None)
    if fmt == "cubemap":
        cube = strip_to_cubemap(img)
        return project_cubemap(cube).astype(np.float32), _envmap_cubemap(cube)
    if fmt == "latlong":
        if w != 2 * h:
            raise ValueError(f"{path}: a latlong probe must be H × 2H, got {h} × {w}")
        return project_latlong(img).astype(np.float32), _envmap_latlong(img)
    raise ValueError(f"{path}: {w}×{h} is neither a 6:1 cubemap strip nor a 2:1 latlong (set 'format')")


def _scene_image(folder: Path) -> Path:
    found = [p for p in sorted(folder.iterdir()) if p.stem == "image" and p.suffix.lower() in IMAGE_SUFFIXES]
    if len(found) != 1:
        raise ValueError(f"{folder}: expected exactly one image.{{exr,hdr,png,jpg}}, found {len(found)}")
    return found[0]


def load_real_folder(real_dir: str | Path) -> list[RealScene]:
    """Every scene folder under ``real_dir`` that holds a ``probes.json``, sorted by name."""
    root = Path(real_dir)
    if not root.is_dir():
        raise FileNotFoundError(f"{real_dir}: not a folder")
    scenes = []
    for folder in sorted(p for p in root.iterdir() if (p / PROBES_FILE).is_file()):
        image, is_hdr = read_image(_scene_image(folder))
        h, w = image.shape[:2]
        scene = RealScene(folder.name, image, is_hdr)
        for i, entry in enumerate(json.loads((folder / PROBES_FILE).read_text())["probes"]):
            u, v = int(entry["u"]), int(entry["v"])
            if not (0 <= u < w and 0 <= v < h):
                raise ValueError(f"{folder / PROBES_FILE}: probe {i} at ({u}, {v}) is outside the {w}×{h} image")
            sh, env = read_probe(folder / entry["probe"], entry.get("format"))
            scene.probes.append(RealProbe(u, v, sh, env, entry.get("center")))
        scenes.append(scene)
    if not scenes:
        raise FileNotFoundError(f"{real_dir}: no <scene>/{PROBES_FILE} found")
    return scenes


def write_real_scene(folder: str | Path, image: np.ndarray, probes: list[dict], image_name: str = "image.exr") -> None:
    """Write one scene in the layout above; ``probes``: ``{"u", "v", "cubemap" [6,N,N,3] | "latlong" [H,2H,3], ...}``.

    Extra keys (``center``) go to ``probes.json`` unchanged. For converting captures and for tests.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if image_name.lower().endswith((".png", ".jpg", ".jpeg")):
        import matplotlib.image as mpimg

        mpimg.imsave(folder / image_name, np.clip(image, 0, 1))
    else:
        write_exr(folder / image_name, image)
    entries = []
    for i, p in enumerate(probes):
        name = f"probe_{i}.exr"
        if "cubemap" in p:
            write_exr(folder / name, cubemap_to_strip(np.asarray(p["cubemap"], np.float32)))
        else:
            write_exr(folder / name, np.asarray(p["latlong"], np.float32))
        extra = {k: v for k, v in p.items() if k not in ("u", "v", "cubemap", "latlong")}
        entries.append({"u": int(p["u"]), "v": int(p["v"]), "probe": name, **extra})
    (folder / PROBES_FILE).write_text(json.dumps({"probes": entries}, indent=1))


@dataclass
class RealSet:
    """The real probes flattened: truth, per-probe geometry and the estimates to compare."""

    true_sh: np.ndarray  # [N, 36, 3]
    envs: list[Envmap]
    scene: np.ndarray  # [N] scene name per probe
    u_norm: np.ndarray
    v_norm: np.ndarray
    width: np.ndarray
    height: np.ndarray
    center: list[bool | None]
    estimates: dict[str, np.ndarray]


def real_estimates(scenes: list[RealScene], model: torch.nn.Module, dataset_mean: np.ndarray | None,
                   device: torch.device | str = "cpu", batch_size: int = 16) -> RealSet:
    """Model, perfect-global and (when given) dataset-mean estimates for every real probe."""
    rows = [(s, p) for s in scenes for p in s.probes]
    true_sh = np.stack([p.light_sh for _, p in rows]).astype(np.float64)
    names = np.array([s.name for s, _ in rows])
    # Same input pipeline as ``predict``: no random draw, HDR exposed at 1, LDR as it is.
    samples = [build_sample(s.image, p.u, p.v, Augmentation(), None, ldr_input=not s.is_hdr) for s, p in rows]
    batches = (collate(samples[i:i + batch_size]) for i in range(0, len(samples), batch_size))
    estimates = {"model": predict_batches(model, batches, device)["light_sh"],
                 "global": global_estimate(true_sh, names)}
    if dataset_mean is not None:
        estimates["dataset_mean"] = np.asarray(dataset_mean, np.float64)
    wh = np.array([(s.image.shape[1], s.image.shape[0]) for s, _ in rows])
    return RealSet(true_sh=true_sh, envs=[p.env for _, p in rows], scene=names,
                   u_norm=np.array([(p.u + 0.5) / w for (_, p), (w, _) in zip(rows, wh)]),
                   v_norm=np.array([(p.v + 0.5) / h for (_, p), (_, h) in zip(rows, wh)]),
                   width=wh[:, 0], height=wh[:, 1], center=[p.center for _, p in rows], estimates=estimates)


def envmap_renderer(envs: list[Envmap], objects: dict[str, NormalMap]) -> TrueRenderer:
    """A ``scoring.TrueRenderer`` relighting each object by the full (reduced) probes."""
    def render(obj: str, rows: np.ndarray) -> np.ndarray:
        normals = objects[obj].visible
        return np.stack([relight_envmap(envs[r].radiance, envs[r].dirs, envs[r].solid_angles, normals)
                         for r in rows])

    return render
