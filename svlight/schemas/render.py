"""Manifest columns of the rendering stages (panoramas → filter)."""

import pyarrow as pa

from svlight.schemas.manifest import undigested

F32_LIST = pa.list_(pa.float32())

PANORAMAS_FIELDS = pa.schema([
    pa.field("panorama_id", pa.string()),
    pa.field("kind", pa.string()),  # "sunsky" | "file"
    undigested("location", pa.string()),
    pa.field("params", pa.string()),  # JSON: sun elevation/azimuth, turbidity, albedo, or source file
    pa.field("height", pa.int32()),
    pa.field("width", pa.int32()),
    pa.field("mean_radiance", pa.float32()),
    pa.field("max_radiance", pa.float32()),
])

LIGHTS_FIELDS = pa.schema([
    pa.field("scene_id", pa.string()),
    pa.field("house_id", pa.string()),
    pa.field("variant", pa.int32()),
    pa.field("panorama_id", pa.string()),
    pa.field("panorama_key", pa.string()),
    pa.field("rotation_deg", pa.float32()),
    pa.field("n_emitters", pa.int32()),
    pa.field("n_removed", pa.int32()),
    pa.field("removed", pa.string()),  # JSON list of {"shape", "name", "reason"}
    pa.field("scale_min", pa.float32()),
    pa.field("scale_max", pa.float32()),
    pa.field("normalisation", pa.float32()),  # per-scene factor before e (1 for procedural houses)
    pa.field("sky", pa.string()),  # "pool" | "own" | "none"
    pa.field("calibration", pa.string()),  # JSON: pilot figures, openings, why this sky
])

CAMERAS_FIELDS = pa.schema([
    pa.field("image_id", pa.string()),
    pa.field("scene_id", pa.string()),
    pa.field("house_id", pa.string()),
    pa.field("room", pa.int32()),
    pa.field("origin", F32_LIST),
    pa.field("target", F32_LIST),
    pa.field("up", F32_LIST),
    pa.field("fov_deg", pa.float32()),
    pa.field("supplied", pa.bool_()),  # a viewpoint from the source, used as it is
    pa.field("figures", pa.string()),  # JSON validity figures (wall distance, single-surface fraction)
])

RENDER_CAMERA_FIELDS = pa.schema([
    pa.field("image_id", pa.string()),
    pa.field("scene_id", pa.string()),
    pa.field("house_id", pa.string()),
    pa.field("width", pa.int32()),
    pa.field("height", pa.int32()),
    pa.field("spp", pa.int32()),
    pa.field("aov_spp", pa.int32()),
    pa.field("integrator", pa.string()),
    pa.field("median_luminance", pa.float32()),  # of the stored (denoised where it ran) image
    pa.field("clamped_pixels", pa.int64()),  # values above float16's range, clamped when stored
    pa.field("denoiser", pa.string()),  # e.g. "oidn 2.5.1 cpu"; "" when the image is not denoised
    pa.field("denoise_skipped", pa.string()),  # why denoising asked for did not run; "" otherwise
    pa.field("raw_stored", pa.bool_()),  # the noisy image is kept as array "rgb_raw"
    undigested("render_s", pa.float64()),
    undigested("denoise_s", pa.float64()),
])

PROBE_SAMPLING_FIELDS = pa.schema([
    pa.field("probe_id", pa.string()),
    pa.field("image_id", pa.string()),
    pa.field("quadrant", pa.int8()),
    pa.field("u", pa.int32()),
    pa.field("v", pa.int32()),
    pa.field("u_norm", pa.float32()),
    pa.field("v_norm", pa.float32()),
    pa.field("hit_point", F32_LIST),
    pa.field("normal", F32_LIST),
    pa.field("position", F32_LIST),
    pa.field("hit_label", pa.string()),
    pa.field("tries", pa.int32()),
])

RENDER_PROBES_FIELDS = pa.schema([
    pa.field("probe_id", pa.string()),
    pa.field("image_id", pa.string()),
    pa.field("index", pa.int32()),  # row in this unit's light/depth arrays
    pa.field("face_size", pa.int32()),
    pa.field("spp", pa.int32()),  # samples per texel used (adaptive: rounds x round_spp)
    pa.field("sampling", pa.string()),  # "fixed" | "adaptive"
    pa.field("sh_error_l2", pa.float32()),  # adaptive: estimated RMS relative L2 error, SH degrees <= 2; null if fixed
    pa.field("sh_error_l5", pa.float32()),  # ... of degrees <= 5
    pa.field("converged", pa.bool_()),  # adaptive: within both tolerances (False: stopped at max_spp)
    pa.field("heavy_tail", pa.bool_()),  # adaptive: a round dominated the variance while sampling; null if fixed
    pa.field("integrator", pa.string()),
    pa.field("mean_intensity", pa.float32()),
    pa.field("depth_min", pa.float32()),
    pa.field("far_fraction", pa.float32()),  # texels that saw no surface (windows)
    undigested("render_s", pa.float64()),
])

FILTER_FIELDS = pa.schema([
    pa.field("probe_id", pa.string()),
    pa.field("image_id", pa.string()),
    pa.field("mean_intensity", pa.float32()),
    pa.field("threshold", pa.float32()),
])

SH_FIT_FIELDS = pa.schema([
    pa.field("probe_id", pa.string()),
    pa.field("image_id", pa.string()),
    pa.field("index", pa.int32()),  # row in this unit's light_sh / depth_sh arrays
    pa.field("light_residual", pa.float32()),  # relative L2 of cubemap vs its l <= lmax reconstruction
    pa.field("depth_residual", pa.float32()),
    pa.field("energy_per_degree", F32_LIST),  # sum over m and RGB of c_lm^2, per degree l
])
