"""The stage list, in declaration order; the runner derives the DAG from their inputs."""

from svlight.stages import ingest, split

STAGES = (
    ingest.STAGE,
    split.STAGE,
)
