"""Energy of the Mitsuba BSDF each mesh-file material becomes (the table in docs/mesh_files.md).

For representative MTL statements and glTF metallic-roughness materials, the record material
svlight's mesh loader makes (``svlight.scenes.meshfile.source_materials``) is built as the
renderer builds it (``material_bsdf_dict``) and its directional albedo measured by sampling
the BSDF (2^18 samples, light arriving at 0° and 60° from the normal), split into reflected
and transmitted energy, beside the energy the source itself states (MTL: Kd + Ks; glTF: the
base colour). Prints one line per material.

    python benchmarks/mesh_material_energy.py
"""

from __future__ import annotations

from pathlib import Path

import drjit as dr
import mitsuba as mi
import numpy as np

from svlight.mitsuba.scene_builder import material_bsdf_dict
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.meshfile.mtl import MtlMaterial
from svlight.scenes.meshfile.source_materials import mtl_material, pbr_material

SAMPLES = 1 << 18
MTL = {
    "Kd 0.8 (illum 1)": ({"Kd": (0.8,) * 3}, {"illum": 1}),
    "Kd 0.6, Ks 0.3, Ns 50": ({"Kd": (0.6,) * 3, "Ks": (0.3,) * 3}, {"Ns": 50, "illum": 2}),
    "Kd 0.6, Ks 0.3, Ns 1000": ({"Kd": (0.6,) * 3, "Ks": (0.3,) * 3}, {"Ns": 1000, "illum": 2}),
    "Kd 0.1, Ks 0.9, illum 3 (mirror)": ({"Kd": (0.1,) * 3, "Ks": (0.9,) * 3}, {"illum": 3, "Ns": 900}),
    "Ni 1.5, illum 7 (glass)": ({"Kd": (0.0,) * 3}, {"illum": 7, "Ni": 1.5}),
    "Kd 0.7, d 0.5": ({"Kd": (0.7,) * 3}, {"d": 0.5, "illum": 1}),
    "Kd 0.7, Pr 0.4, Pm 0.0 (PBR ext.)": ({"Kd": (0.7,) * 3}, {"Pr": 0.4, "Pm": 0.0}),
}
GLTF = {
    "base 0.8, metallic 0, roughness 0.5": {"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1],
                                                                      "metallicFactor": 0.0, "roughnessFactor": 0.5}},
    "base 0.9, metallic 1, roughness 0.3": {"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.9, 1],
                                                                      "metallicFactor": 1.0, "roughnessFactor": 0.3}},
    "transmission 1, ior 1.5, roughness 0.1": {"pbrMetallicRoughness": {"roughnessFactor": 0.1},
                                               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                                                              "KHR_materials_ior": {"ior": 1.5}}},
}


def directional_albedo(bsdf_dict: dict, theta_deg: float) -> tuple[float, float]:
    """(reflected, transmitted) energy of light arriving ``theta_deg`` from the normal (grey mean)."""
    bsdf = mi.load_dict(bsdf_dict)
    rng = np.random.default_rng(0)
    u = rng.random((5, SAMPLES)).astype(np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, SAMPLES)
    t = np.radians(theta_deg)
    si.wi = mi.Vector3f(float(np.sin(t)), 0.0, float(np.cos(t)))
    si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
    si.n = mi.Normal3f(0.0, 0.0, 1.0)
    # Importance mode: the energy carried (radiance mode scales transmission by 1/eta^2).
    ctx = mi.BSDFContext(mi.TransportMode.Importance)
    bs, weight = bsdf.sample(ctx, si, mi.Float(u[0]), mi.Point2f(mi.Float(u[1]), mi.Float(u[2])))
    w = np.asarray(weight, np.float64).reshape(3, -1).mean(axis=0) if np.asarray(weight).ndim > 1 else \
        np.asarray(weight, np.float64)
    up = np.asarray(bs.wo.z) > 0
    w = np.where(np.isfinite(w), w, 0.0)
    return float(np.sum(w * up) / SAMPLES), float(np.sum(w * ~up) / SAMPLES)


def _source_energy_mtl(colours: dict) -> float:
    return float(max(colours.get("Kd", (0,))) + max(colours.get("Ks", (0,))))


def main() -> None:
    activate(choose_variant("auto"))
    rows = []
    for label, (colours, scalars) in MTL.items():
        m = mtl_material(MtlMaterial(label, colours=colours, scalars=scalars), Path("."), {}, (0.5, 0.5, 0.5))
        rows.append(("MTL", label, m.material, _source_energy_mtl(colours)))
    for label, gltf in GLTF.items():
        m = pbr_material(gltf, None, {}, (0.5, 0.5, 0.5))
        base = gltf["pbrMetallicRoughness"].get("baseColorFactor", [1.0])[0]
        rows.append(("glTF", label, m.material, float(base)))
    for source, label, material, stated in rows:
        bsdf = material_bsdf_dict(material)
        figures = {theta: directional_albedo(bsdf, theta) for theta in (0.0, 60.0)}
        plugin = bsdf["type"] if bsdf["type"] not in ("twosided", "mask") else f"{bsdf['type']}({bsdf['bsdf']['type']})"
        print(f"{source:4s}  {label:38s} -> {plugin:28s} stated {stated:.2f}  "
              + "  ".join(f"{int(th):2d}°: R {r:.3f} T {t:.3f}" for th, (r, t) in figures.items()), flush=True)


if __name__ == "__main__":
    main()
