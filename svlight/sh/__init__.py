"""Spherical harmonics toolkit: basis, fitting, reconstruction, transforms, irradiance.

Conventions (docs/conventions.md): real orthonormal SH with the Condon–Shortley phase, equal to
Dr.Jit's ``dr.sh_eval``; index k = l(l+1) + m; directions in the probe frame. Array
layouts and the ``channels`` rule: ``svlight.sh.layout``.
"""

from svlight.sh.basis import (
    degree_of,
    degrees,
    lmax_of,
    n_coeffs,
    order_of,
    sh_basis,
    sh_basis_drjit,
    sh_index,
)
from svlight.sh.direction import LUMINANCE_WEIGHTS, angle_between_deg, dominant_direction, luminance_coeffs
from svlight.sh.irradiance import clamped_cosine_factor, irradiance, irradiance_coeffs, shade_diffuse
from svlight.sh.projection import cube_projection_weights, fit_residual, project_cubemap, project_latlong
from svlight.sh.reconstruct import evaluate, reconstruct_cubemap, reconstruct_latlong
from svlight.sh.transforms import (
    flip_cubemap_horizontal,
    mirror_x,
    mirror_x_signs,
    rotate,
    rotate_y,
    rotation_matrix_sh,
    rotation_y,
)
from svlight.sh.windowing import WINDOW_KINDS, apply_window, window_weights

__all__ = [
    "LUMINANCE_WEIGHTS",
    "WINDOW_KINDS",
    "angle_between_deg",
    "apply_window",
    "clamped_cosine_factor",
    "cube_projection_weights",
    "degree_of",
    "degrees",
    "dominant_direction",
    "evaluate",
    "fit_residual",
    "flip_cubemap_horizontal",
    "irradiance",
    "irradiance_coeffs",
    "lmax_of",
    "luminance_coeffs",
    "mirror_x",
    "mirror_x_signs",
    "n_coeffs",
    "order_of",
    "project_cubemap",
    "project_latlong",
    "reconstruct_cubemap",
    "reconstruct_latlong",
    "rotate",
    "rotate_y",
    "rotation_matrix_sh",
    "rotation_y",
    "sh_basis",
    "sh_basis_drjit",
    "sh_index",
    "shade_diffuse",
    "window_weights",
]
