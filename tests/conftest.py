"""Fixtures shared by several test modules.

``smoke_build``: the smoke build (``svlight smoke``'s config: the 2-room house at the smoke preset's
sizes), built once per session in this process. Tests only read it; a test that changes a setting
and re-builds copies it first (``shutil.copytree``) so the other modules see it as built.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from svlight.cli import smoke_config
from svlight.pipeline.runner import BuildOptions, run_build


@pytest.fixture(scope="session")
def smoke_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("smoke") / "build"
    report = run_build(smoke_config(str(root)), str(root), BuildOptions(cluster="sync"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    return root
