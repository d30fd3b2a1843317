"""The stage list, in declaration order; the runner derives the DAG from their inputs."""

from svlight.stages import (cameras, filter, ingest, lights, panoramas, probe_sampling, render_camera,
                            render_probes, sh_fit, split)

STAGES = (
    ingest.STAGE,
    panoramas.STAGE,
    lights.STAGE,
    cameras.STAGE,
    render_camera.STAGE,
    probe_sampling.STAGE,
    render_probes.STAGE,
    filter.STAGE,
    sh_fit.STAGE,
    split.STAGE,
)
