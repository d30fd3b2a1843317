"""Houses from mesh files (OBJ+MTL, GLB/glTF, PLY, STL, OFF), optionally described by a TOML sidecar.

One module per concern: ``sidecar`` (the sidecar and the files a house may read), ``obj`` /
``mtl`` (Wavefront parsing), ``gltf`` (trimesh formats), ``materials`` (source materials ->
record materials), ``labelling`` (labels, glass panes and windows), ``loader`` (the record),
``writer`` (record -> mesh file + sidecar). The rules are documented in docs/scenes.md.
"""

from svlight.scenes.meshfile.record_loader import LOADER_VERSION, load_mesh_house
from svlight.scenes.meshfile.sidecar import READ_FORMATS, Sidecar, mesh_files, read_sidecar, referenced_files
from svlight.scenes.meshfile.writer import WRITE_FORMATS, write_mesh_house

__all__ = ["LOADER_VERSION", "READ_FORMATS", "WRITE_FORMATS", "Sidecar", "load_mesh_house", "mesh_files",
           "read_sidecar", "referenced_files", "write_mesh_house"]
