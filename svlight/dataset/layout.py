"""The consolidated dataset's layout: what the split stage writes and training reads.

A dataset folder holds::

    card.json, CARD.md          counts, field dictionary, keyed config, versions, licences, warnings
    houses.parquet              house_id, split
    images.parquet              one row per image (IMAGES_SCHEMA), ``index`` = row in <split>.zarr/images
    probes.parquet              one row per kept probe (PROBES_SCHEMA), ``index`` = row in <split>.zarr probe arrays
    train.zarr/, val.zarr/      Zarr v3 arrays with dimension_names (DIMS) and self-describing attributes
                                (``svlight.dataset.metadata``): chunk = one item, shard = a block of items

Items are written in a seeded random order, so every shard mixes houses and a loader that
visits shards in random order and shuffles within them reads fast and well mixed.
"""

from __future__ import annotations

import pyarrow as pa

SPLITS = ("train", "val")
SH_COEFFS = 36
PATCH_TARGET = 7  # the albedo/shading decoder's output size (paper §4.2)

IMAGES_SCHEMA = pa.schema([
    pa.field("image_id", pa.string()),
    pa.field("house_id", pa.string()),
    pa.field("scene_id", pa.string()),
    pa.field("split", pa.string()),
    pa.field("index", pa.int64()),
    pa.field("width", pa.int32()),
    pa.field("height", pa.int32()),
    pa.field("fov_deg", pa.float32()),  # horizontal: spans the image width
    pa.field("fx_px", pa.float32()),  # pinhole focal length in pixels, (width / 2) / tan(fov / 2)
    pa.field("fy_px", pa.float32()),  # square pixels: = fx_px
    pa.field("cx_px", pa.float32()),  # principal point, pixels from the left edge (width / 2)
    pa.field("cy_px", pa.float32()),  # pixels from the top edge (height / 2)
    pa.field("camera_to_world", pa.list_(pa.float32())),  # 4x4 row-major, columns x right, y up, z backward
])

PROBES_SCHEMA = pa.schema([
    pa.field("probe_id", pa.string()),
    pa.field("image_id", pa.string()),
    pa.field("house_id", pa.string()),
    pa.field("split", pa.string()),
    pa.field("index", pa.int64()),
    pa.field("image_index", pa.int64()),
    pa.field("quadrant", pa.int8()),
    pa.field("u", pa.int32()),  # pixel column from the left of the render
    pa.field("v", pa.int32()),  # pixel row from the top
    pa.field("u_norm", pa.float32()),  # (u + 0.5) / width
    pa.field("v_norm", pa.float32()),  # (v + 0.5) / height
    pa.field("position", pa.list_(pa.float32())),  # world metres
    pa.field("normal", pa.list_(pa.float32())),
    pa.field("mean_intensity", pa.float32()),
    pa.field("light_residual", pa.float32()),
    pa.field("depth_residual", pa.float32()),
])

# name -> (dtype, per-item shape given (H, W) of the images; None marks image-sized axes)
IMAGE_ARRAYS = {"images": "float16"}  # [N, H, W, 3] linear HDR RGB
PROBE_ARRAYS = {
    "light_sh": ("float32", (SH_COEFFS, 3)),
    "depth_sh": ("float32", (SH_COEFFS,)),
    "albedo": ("float32", (PATCH_TARGET, PATCH_TARGET, 3)),  # linear reflectance of the local patch
    "shading": ("float32", (PATCH_TARGET, PATCH_TARGET)),  # linear shading = luminance(image) / luminance(albedo)
}
# The probe cubemaps beside their SH (optional in a SplitWriter; the split stage always writes them).
PROBE_CUBE_ARRAYS = {
    "light_cube": ("float32", 3),  # [6, N, N, 3] linear RGB radiance of the probe's 6 faces
    "depth_cube": ("float32", 0),  # [6, N, N] distance in metres along each texel direction
}

# Coordinates along sh_coeff (the degree l and order m of each flat index k = l(l+1) + m), int8 [36].
SH_COORDS = ("sh_l", "sh_m")

# Coordinate arrays named as their dimension, so xarray indexes by them: ds.sel(probe_id=...),
# ds.sel(face="+Y"); Zarr "string" arrays (the checksums hash their text). The ids are the ones of
# images.parquet / probes.parquet, so a join needs no position index.
ID_COORDS = ("image_id", "probe_id")
FACE_COORD = "face"

# Zarr v3 dimension_names of every array (xarray reads them as dims; names differ where sizes may).
DIMS = {
    "images": ("image_id", "row", "col", "channel"),
    "light_sh": ("probe_id", "sh_coeff", "channel"),
    "depth_sh": ("probe_id", "sh_coeff"),
    "albedo": ("probe_id", "patch_row", "patch_col", "channel"),
    "shading": ("probe_id", "patch_row", "patch_col"),
    "light_cube": ("probe_id", "face", "face_row", "face_col", "channel"),
    "depth_cube": ("probe_id", "face", "face_row", "face_col"),
    "sh_l": ("sh_coeff",),
    "sh_m": ("sh_coeff",),
    "image_id": ("image_id",),
    "probe_id": ("probe_id",),
    "face": ("face",),
}

IMAGES_PER_SHARD = 16
PROBES_PER_SHARD = 1024
CUBES_PER_SHARD = 64  # a 64-texel light cubemap is 288 KiB: 64 of them make an 18 MiB shard
