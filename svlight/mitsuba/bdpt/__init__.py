"""Bidirectional path tracing for Mitsuba 3 on Dr.Jit (the ``bdpt`` integrator).

Modules, one concern each: ``integrator`` (the Mitsuba plugin and its registration),
``config`` (properties), ``render`` (chunks, passes, image blocks), ``light`` (light
subpaths and their splats), ``camera`` (camera subpaths and connections), ``mis``
(recursive MIS weights), ``vertices`` (light-vertex store), ``splats``, ``bsdf``,
``null_surfaces`` (panes crossed without a vertex, and the transmittance of connections).
"""

from svlight.mitsuba.bdpt.integrator import BDPTIntegrator, register_bdpt

__all__ = ["BDPTIntegrator", "register_bdpt"]
