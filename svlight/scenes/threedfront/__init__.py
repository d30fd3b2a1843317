"""Houses from 3D-FRONT (house JSON files) furnished with 3D-FUTURE models.

One module per concern: ``house_json`` (the house file), ``transform`` (instance placement),
``catalogue`` (the 3D-FUTURE folder: categories and models), ``lamps`` (which faces emit),
``labels`` (mesh types and categories -> record labels), ``orient`` (face winding from
geometry: the files' normals are not normals), ``openings`` (reveals, portals, bay-window
panes), ``units`` (centimetre models), ``house_loader`` (the record), ``checks`` (figures of a
loaded record), ``listing`` (house files of a folder, house ids and content digests).
Rules: docs/scenes.md.
"""

from svlight.scenes.threedfront.listing import front_house_refs, house_digest
from svlight.scenes.threedfront.house_loader import LOADER_VERSION, MISSING_POLICIES, FrontOptions, load_front_house

__all__ = ["LOADER_VERSION", "MISSING_POLICIES", "FrontOptions", "front_house_refs", "house_digest",
           "load_front_house"]
