"""Typed configuration sections: every paper parameter is a named default (Garon et al. 2019).

Field metadata:
- ``range``: inclusive (low, high) bounds for a number, or for both ends of a (low, high) pair;
- ``choices``: the allowed values (strings, or numbers and tuples a network fixes);
- ``ordered=False``: a pair that is not a (low, high) range (e.g. width x height);
- ``key=False``: left out of unit keys (e.g. input paths, whose content digests are keyed instead).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


def opt(default: Any, *, range: tuple[float, float] | None = None, choices: tuple[Any, ...] | None = None,
        key: bool = True, ordered: bool = True, doc: str = "") -> Any:
    """A config field with validation metadata (``ordered``: a (low, high) pair must have low ≤ high)."""
    meta = {"range": range, "choices": choices, "key": key, "ordered": ordered, "doc": doc}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class BuildConfig:
    seed: int = opt(0, range=(0, 2**62), doc="global seed; every unit's generator is seeded from its key")
    name: str = opt("svlight", key=False, doc="dataset name shown in the card")


@dataclass
class ProceduralConfig:
    n_rooms: int = opt(0, range=(0, 32), doc="force a room count; 0 draws from [min_rooms, max_rooms]")
    min_rooms: int = opt(1, range=(1, 32))
    max_rooms: int = opt(4, range=(1, 32))
    room_size: tuple[float, float] = opt((3.0, 6.0), range=(1.5, 30.0), doc="room width/depth range, m")
    room_height: tuple[float, float] = opt((2.5, 3.0), range=(2.0, 6.0), doc="ceiling height range, m")
    furniture_per_room: tuple[int, int] = opt((6, 14), range=(0, 40),
                                              doc="furniture pieces wanted per room (homes: lamps not counted; "
                                                  "as many as fit)")
    window_probability: float = opt(0.6, range=(0.0, 1.0), doc="per exterior wall")
    lamp_probability: float = opt(0.3, range=(0.0, 1.0))
    lights_per_room: tuple[int, int] = opt((1, 2), range=(0, 8), doc="ceiling fixtures (panels or pendants)")
    style: str = opt("homes", choices=("homes", "boxes"),
                     doc="homes: furnished, textured rooms (docs/scenes.md); boxes: plain box rooms (smoke house)")
    l_shape_probability: float = opt(0.4, range=(0.0, 1.0),
                                     doc="homes: chance a room with a free exterior corner is L-shaped")
    glass_panes: bool = opt(True, doc="homes: a thin dielectric pane in every window (the opening stays the window)")
    light_base_radiance: float = opt(0.015, range=(1e-6, 1e3),
                                     doc="emitter radiance before the lights stage's e~U[100,500] rescale; "
                                         "with lights.window_scale 13 it puts the median image luminance of the "
                                         "homes style, lamps and daylight together, near 0.18 at e=300 "
                                         "(docs/render_calibration.md)")


@dataclass
class ThreedFrontConfig:
    future_path: str = opt("", key=False, doc="the 3D-FUTURE-model folder (model_info.json + one folder per model "
                                              "jid); its models' content is keyed, not the path")
    texture_path: str = opt("", key=False, doc="the 3D-FRONT-texture folder for floor / wall / ceiling textures; "
                                               "empty = those meshes keep their colours")
    missing: str = opt("fail", choices=("fail", "skip"), key=False,
                       doc="keyed through each house's digest; a missing model, texture or category: fail the house naming the file, or skip the "
                           "object and record it (meta skipped / skipped_count); real 3D-FRONT needs skip for "
                           "its unpublished models")
    lamp_radiance: float = opt(0.12, range=(1e-6, 1e3), key=False,
                               doc="keyed through each house's digest; radiance of lamp shades / bulbs and LightBand meshes before the lights stage "
                                   "(normalised like every foreign source; 0.12 = the procedural lights)")


@dataclass
class ScenesConfig:
    source: str = opt("procedural", choices=("procedural", "mesh", "mitsuba_xml", "3dfront"))
    n_houses: int = opt(8, range=(1, 10_000_000), doc="procedural houses to generate")
    max_files: int = opt(0, range=(0, 10_000_000), doc="mesh / XML sources: at most this many files; 0 = all")
    seed: int = opt(0, range=(0, 2**31 - 1), doc="procedural generator seed")
    paths: list = opt([], key=False, doc="mesh sidecars / XML files / 3D-FRONT house files or folders (content "
                                         "is keyed, not the path)")
    allow_outside_files: bool = opt(False, key=False,
                                    doc="XML scenes and mesh sidecars (their mesh, MTL, textures, glTF buffers) "
                                        "may name files outside their own folder (refused by "
                                        "default); not keyed: it decides whether a unit fails, not what it makes, "
                                        "so rerun refused units with --retry-failed")
    procedural: ProceduralConfig = field(default_factory=ProceduralConfig)
    # Not keyed here: each 3D-FRONT house's digest (an ingest input) carries its keyed values, so the
    # other sources' ingest keys stay what they were.
    threedfront: ThreedFrontConfig = field(default_factory=ThreedFrontConfig, metadata={"key": False})


@dataclass
class RenderConfig:
    variant: str = opt("auto", choices=("auto", "cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb"), key=False,
                       doc="Mitsuba variant; renders are keyed on content, not on the backend")
    threads: int = opt(0, range=(0, 1024), key=False, doc="Dr.Jit threads per worker; 0 = the worker's cores")


@dataclass
class PanoramasConfig:
    count: int = opt(200, range=(0, 100_000), doc="sunsky panoramas in the pool (paper: 200)")
    height: int = opt(256, range=(8, 8192))
    width: int = opt(512, range=(16, 16384))
    hdri_dir: str = opt("", key=False, doc="folder of user EXR/HDR panoramas added to the pool")
    exclude: list = opt([], key=False, doc="file-name globs in hdri_dir left out (e.g. interior panoramas)")
    sun_elevation_deg: tuple[float, float] = opt((5.0, 70.0), range=(-10.0, 90.0))
    turbidity: tuple[float, float] = opt((2.0, 6.0), range=(1.0, 10.0))
    ground_albedo: tuple[float, float] = opt((0.1, 0.4), range=(0.0, 1.0))
    sun_scale: float = opt(1.0, range=(0.0, 100.0))
    sky_scale: float = opt(1.0, range=(0.0, 100.0))


@dataclass
class LightsConfig:
    scale_range: tuple[float, float] = opt((100.0, 500.0), range=(0.0, 1e6), doc="e ~ U[low, high] per emitter")
    variants_per_house: int = opt(1, range=(1, 1000), doc="lighting variants (scenes) per house")
    remove_erroneous: bool = opt(True, doc="drop floor/wall/ceiling area emitters (paper §3.2)")
    window_scale: float = opt(13.0, range=(0.0, 1e6),
                              doc="multiplier on the outdoor panorama; with light_base_radiance 0.015 lamps and "
                                  "daylight together give a median near 0.18 at e=300 (docs/render_calibration.md)")
    normalise_foreign: bool = opt(True, doc="bring every non-procedural scene to the procedural houses' exposure "
                                            "(median 0.18 at e=300) with a pilot render before e is applied")
    pilot_views: int = opt(16, range=(1, 64), doc="low-resolution views the normalisation pilot renders (more "
                                                 "views: a factor less dependent on the views drawn)")
    pilot_width: int = opt(64, range=(8, 1024), doc="pilot image width (4:3)")
    pilot_spp: int = opt(16, range=(1, 4096), doc="pilot samples per pixel")
    source_sky: str = opt("replace", choices=("replace", "keep"),
                          doc="a source's own sky: replaced by a pool panorama when windows or openings let it in "
                              "(replace), or always kept (keep)")
    min_openings_fraction: float = opt(0.01, range=(0.0, 1.0),
                                       doc="share of pilot rays leaving the scene above which it has openings "
                                           "a pool panorama can shine through")


@dataclass
class CamerasConfig:
    per_room: int = opt(2, range=(1, 1000))
    height_m: tuple[float, float] = opt((1.2, 1.8), range=(0.1, 10.0))
    pitch_deg: tuple[float, float] = opt((-15.0, 10.0), range=(-89.0, 89.0))
    fov_deg: tuple[float, float] = opt((50.0, 70.0), range=(10.0, 150.0), doc="horizontal field of view")
    min_wall_distance: float = opt(0.5, range=(0.0, 10.0), doc="m; closer views are rejected")
    max_single_surface_fraction: float = opt(0.5, range=(0.0, 1.0),
                                             doc="views where one shape takes more of the ray grid are rejected")
    min_visible_objects: int = opt(3, range=(0, 1000),
                                   doc="views seeing fewer objects (furniture, lamps) are rejected; a room with "
                                       "fewer objects asks for all of them (docs/pipeline.md)")
    min_hit_fraction: float = opt(0.6, range=(0.0, 1.0),
                                  doc="views whose rays mostly leave the house (windows, doors) are rejected")
    max_light_fraction: float = opt(0.12, range=(0.0, 1.0),
                                    doc="views where more of the ray grid sees a light directly, an emitter (a lamp "
                                        "shade, a ceiling panel) or the sky through a window, are rejected before "
                                        "rendering: they render blown out (docs/pipeline.md, light-dominated views)")
    max_tries: int = opt(20, range=(1, 10_000))
    min_headroom_m: float = opt(2.0, range=(0.1, 20.0),
                                doc="a horizontal surface is walkable floor when the next surface above is at least "
                                    "this far (table tops are not); docs/pipeline.md")
    min_inside_fraction: float = opt(0.7, range=(0.0, 1.0),
                                     doc="a point is inside the house when this share of rays in all directions hit "
                                         "geometry (cameras, walkable floor, probes)")
    min_room_area_m2: float = opt(1.0, range=(0.0, 1e4),
                                  doc="rooms found by ray casting (sources without rooms) smaller than this are dropped")


_INTEGRATOR_DOC = ("'auto': 'volpath' for scenes with thin glass or masks, else 'path'; 'volpath': shadow rays pass "
                   "thin window panes with their Fresnel transmittance (exact); 'path' blocks them, so sun behind glass "
                   "is a caustic (docs/render_calibration.md); 'bdpt' (this project's): its connections pass panes "
                   "as 'volpath''s shadow rays do")


@dataclass
class CameraRenderConfig:
    width: int = opt(640, range=(8, 8192))
    height: int = opt(480, range=(8, 8192))
    spp: int = opt(128, range=(1, 1 << 20),
                   doc="RGB samples per pixel; 128 denoised match the paper's 512 noisy (relative MSE, 2 of 3 images) "
                       "(docs/render_calibration.md); the paper preset keeps 512")
    integrator: str = opt("auto", choices=("auto", "volpath", "path", "bdpt"), doc=_INTEGRATOR_DOC)
    max_depth: int = opt(-1, range=(-1, 1024), doc="-1 = Russian roulette (a fixed 8 loses 2-3% of the energy in a closed bright room)")
    denoise: str = opt("oidn", choices=("oidn", "none"),
                       doc="Open Image Denoise (HDR, albedo + normal AOVs) on the RGB image; 'none' keeps it raw")
    keep_raw: bool = opt(True, doc="also store the noisy image as 'rgb_raw' when the image is denoised")
    aov_spp: int = opt(64, range=(1, 1 << 16), doc="samples per pixel of the albedo/depth/normal pass")


@dataclass
class ProbeSamplingConfig:
    border: float = opt(0.05, range=(0.0, 0.45), doc="image fraction excluded at each border")
    offset_m: float = opt(0.10, range=(0.0, 2.0), doc="probe offset along the camera-facing normal")
    max_tries: int = opt(10, range=(1, 10_000), doc="redraws per quadrant before rejecting it")
    max_bright_fraction: float = opt(0.05, range=(0.0, 1.0),
                                     doc="an image with more pixels brighter than bright_factor x its median "
                                         "luminance (a lamp or a window filling the frame) is rejected with its probes")
    bright_factor: float = opt(10.0, range=(1.0, 1e6), doc="see max_bright_fraction")


@dataclass
class ProbesConfig:
    face_size: int = opt(64, range=(2, 4096))
    spp: int = opt(1024, range=(1, 1 << 20), doc="samples per texel when sampling = 'fixed'")
    integrator: str = opt("auto", choices=("auto", "volpath", "path", "bdpt"), doc=_INTEGRATOR_DOC)
    max_depth: int = opt(-1, range=(-1, 1024))
    portals: bool = opt(False, doc="sample the outdoor environment through the windows (portal NEE; BDPT light "
                                   "subpaths start on them); unbiased, off by default: at equal time it wins in "
                                   "window rooms but loses in sun-lit houses (docs/design_notes.md)")
    sampling: str = opt("fixed", choices=("fixed", "adaptive"),
                        doc="'adaptive': rounds of round_spp until the SH coefficients' estimated relative error "
                            "is within tol_l2 and tol_l5 (or max_spp); at the paper's error it costs more than "
                            "'fixed' (docs/render_calibration.md)")
    round_spp: int = opt(32, range=(1, 1 << 16), doc="adaptive: samples per texel per round (distinct seeds)")
    min_rounds: int = opt(8, range=(2, 1 << 16),
                          doc="adaptive: rounds before the error estimate is trusted (4 let a heavy-tailed probe stop "
                              "early at twice its estimated error)")
    max_spp: int = opt(2048, range=(2, 1 << 20), doc="adaptive: stop here even if not converged")
    tol_l2: float = opt(0.0011, range=(1e-6, 1.0),
                        doc="adaptive: relative L2 error of SH degrees <= 2 to reach; 0.0011 is what the paper's "
                            "fixed 1,024 spp reaches on the median probe (docs/render_calibration.md)")
    tol_l5: float = opt(0.0020, range=(1e-6, 1.0),
                        doc="adaptive: relative L2 error of SH degrees <= 5 to reach; 0.0020 is the paper's "
                            "median at 1,024 spp (docs/render_calibration.md)")
    confidence: float = opt(0.95, range=(0.5, 0.999),
                            doc="adaptive: stop when this quantile of each probe's estimated error is within "
                                "tolerance (0.5: its median)")
    far_m: float = opt(20.0, range=(0.1, 1e5), doc="depth given to texels that see no surface")


@dataclass
class FilterConfig:
    min_mean_intensity: float = opt(0.01, range=(0.0, 1e6),
                                    doc="mean over texels and RGB channels, solid-angle weighted")
    min_probe_inside: float = opt(0.5, range=(0.0, 1.0),
                                  doc="probe_sampling: a probe whose rays in all directions hit geometry less often "
                                      "than this is outside the house (redrawn, then rejected)")
    enclosed_m: float = opt(0.05, range=(0.0, 10.0),
                            doc="a probe whose depth cubemap is nearer than this over 95% of the sphere is enclosed "
                                "(inside an object) and rejected; 0 disables")
    max_black_fraction: float = opt(0.9, range=(0.0, 1.0),
                                    doc="probe_sampling: an image with more pixels black at exposure 1 (8-bit code 0 "
                                        "after gamma 2.2) is rejected with its probes")
    max_clipped_fraction: float = opt(0.5, range=(0.0, 1.0),
                                      doc="probe_sampling: an image with more pixels at or above 1 (blown out) is "
                                          "rejected with its probes")


@dataclass
class ShConfig:
    lmax: int = opt(5, range=(0, 10))
    batch_size: int = opt(64, range=(1, 100_000), doc="probes per sh_fit unit")


@dataclass
class SplitConfig:
    val_fraction: float = opt(0.104, range=(0.0, 1.0), doc="paper: 2,800 of 26,800 images")
    salt: str = opt("svlight-split-v1")
    min_val_houses: int = opt(1, range=(0, 1_000_000),
                              doc="with >= 2 houses, move the lowest-hash houses to val until it has this many "
                                  "(one train house always stays); 0 = the hash rule alone")
    cubemaps: bool = opt(True, doc="store the probes' light and depth cubemaps beside their SH "
                                   "(about 1.5 MiB per image at 4 probes of 64x64 faces, as much as the image)")


@dataclass
class TrainConfig:
    # The network's input sizes are fixed (paper §4.1; svlight.train.model): one allowed value each,
    # refused when the config is read rather than by the model mid-run.
    image_size: tuple[int, int] = opt((341, 256), choices=((341, 256),), ordered=False,
                                      doc="global path input, width x height (fixed by the network)")
    patch_size: int = opt(150, choices=(150,), doc="local patch side, pixels (fixed by the network)")
    mask_size: tuple[int, int] = opt((16, 21), choices=((16, 21),), ordered=False,
                                     doc="coordinate mask rows x cols (fixed by the network)")
    batch_size: int = opt(20, range=(1, 4096))
    lr: float = opt(1e-4, range=(0.0, 1.0))
    lr_late: float = opt(1e-5, range=(0.0, 1.0))
    epochs: int = opt(60, range=(0, 100_000))
    epochs_late: int = opt(30, range=(0, 100_000))
    betas: tuple[float, float] = opt((0.9, 0.999), range=(0.0, 1.0), ordered=False)
    exposure: tuple[float, float] = opt((0.16, 3.0), range=(1e-4, 1e4))
    gamma: tuple[float, float] = opt((1.8, 2.4), range=(0.1, 10.0))
    loader_workers: int = opt(2, range=(0, 256))
    max_steps: int = opt(0, range=(0, 1 << 40), doc="stop after this many steps; 0 = the full schedule")
    hflip: bool = opt(True, doc="random horizontal flip (probability 1/2) of synthetic and real samples")
    seed: int = opt(0, range=(0, 2**31 - 1), doc="seeds the weights, the shard order and every augmentation draw")
    checkpoint_every: int = opt(500, range=(1, 1 << 40), doc="steps between checkpoints (also at every epoch end)")
    val_max_batches: int = opt(50, range=(0, 1 << 40), doc="validation batches after each epoch; 0 = the whole val split")
    threads: int = opt(0, range=(0, 1024), key=False,
                       doc="torch CPU threads; 0 = torch's default (one per core). Use 1 when other jobs share "
                           "the cores: oversubscribed OpenMP threads slow a step down 10x or more")


@dataclass
class EvaluateConfig:
    bootstrap: int = opt(1000, range=(10, 1_000_000))
    ci: float = opt(0.95, range=(0.5, 0.9999))
    center_fraction: float = opt(0.25, range=(0.0, 1.0),
                                 doc="a probe is 'center' when within this fraction of the image diagonal of the centre")
    seed: int = opt(0, range=(0, 2**31 - 1), doc="bootstrap resampling seed")
    relight_size: int = opt(64, range=(8, 1024), doc="pixels across the relit sphere / bunny renders")
    max_probes: int = opt(0, range=(0, 1 << 40), doc="evaluate at most this many val probes (seeded pick); 0 = all")
    batch_size: int = opt(16, range=(1, 4096), doc="probes per inference batch")
    grid_rows: int = opt(6, range=(1, 64), doc="probes shown in the relit-sphere grid")
    threads: int = opt(0, range=(0, 1024), key=False, doc="torch CPU threads; 0 = torch's default (see train.threads)")


@dataclass
class ClusterConfig:
    kind: str = opt("local", choices=("local", "threads", "sync", "scheduler", "slurm", "pbs"), key=False)
    workers: int = opt(0, range=(0, 100_000), key=False, doc="0 = one per core")
    scheduler: str = opt("", key=False, doc="address of a running dask scheduler")
    retries: int = opt(2, range=(0, 100), key=False, doc="re-runs of a unit whose worker died")
    max_in_flight: int = opt(0, range=(0, 1_000_000), key=False, doc="0 = 4 x workers")
    jobs: int = opt(1, range=(1, 100_000), key=False, doc="jobqueue: jobs to start")
    cores: int = opt(8, range=(1, 1024), key=False, doc="jobqueue: cores per job")
    memory: str = opt("16GB", key=False)
    walltime: str = opt("24:00:00", key=False)
    queue: str = opt("", key=False)
    account: str = opt("", key=False)
    python: str = opt("", key=False, doc="python on the compute nodes; empty = this one")
    job_extra: list = opt([], key=False, doc="extra scheduler directives")


@dataclass
class Config:
    build: BuildConfig = field(default_factory=BuildConfig)
    scenes: ScenesConfig = field(default_factory=ScenesConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    panoramas: PanoramasConfig = field(default_factory=PanoramasConfig)
    lights: LightsConfig = field(default_factory=LightsConfig)
    cameras: CamerasConfig = field(default_factory=CamerasConfig)
    camera_render: CameraRenderConfig = field(default_factory=CameraRenderConfig)
    probe_sampling: ProbeSamplingConfig = field(default_factory=ProbeSamplingConfig)
    probes: ProbesConfig = field(default_factory=ProbesConfig)
    filter: FilterConfig = field(default_factory=FilterConfig)
    sh: ShConfig = field(default_factory=ShConfig)
    split: SplitConfig = field(default_factory=SplitConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
