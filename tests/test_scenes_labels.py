"""Label inference from names: tokens, preferences, compound words, furniture and decor vocabulary."""

from __future__ import annotations

import pytest

from svlight.scenes.labels import infer_label, name_tokens
from svlight.scenes.meshfile.labelling import shape_label


@pytest.mark.parametrize("name, label", [
    ("room1_TableLeg_3", "furniture"), ("ceiling_light", "light"), ("window_frame", "window"),
    ("backWall", "wall"), ("Floor_01", "floor"), ("CeilingLamp", "light"), ("backwall", "wall"),
    ("woodfloor_tiles", "floor"), ("diningtable", "furniture"), ("Bookcase.001", "furniture"),
    ("potted_plant", "furniture"), ("Curtains", "furniture"), ("tv_stand", "furniture"),
    ("Door_Frame", "door"), ("skirting_board", "wall"), ("Mesh_0012", None), ("shortBox", None),
    ("bedroom_misc", None),  # "bed" is too short to be found inside "bedroom"
    # What authors of public Mitsuba scenes write (shape ids are Mesh000..., so BSDF ids decide)
    ("Paneling", "wall"), ("Walls", "wall"), ("WallPaint", "wall"), ("MattePaint", "wall"), ("WhitePaint2", "wall"),
    ("FloorTiles", "floor"), ("WoodStairs", "floor"), ("Ceiling", "ceiling"), ("Window", "window"),
    ("Curtain", "furniture"), ("Sofa", "furniture"), ("Lamp", "light"), ("Lampshade", "light"),
    ("Emission", "light"), ("Painting1", "furniture"), ("Leaves", "furniture"), ("Branches", "furniture"),
    # ... in other languages
    ("Wand_01", "wall"), ("boden", "floor"), ("Decke", "ceiling"), ("Fenster", "window"), ("porte", "door"),
    ("mur_salon", "wall"), ("plafond", "ceiling"), ("ventana", "window"), ("suelo", "floor"), ("Lampe", "light"),
    ("pavimento", "floor"), ("soffitto", "ceiling"), ("finestra", "window"), ("tavolo", "furniture"),
    ("vloer", "floor"), ("deur", "door"),
    # Material names, not objects: left to the caller ("other"); glass is panes, bottles and balustrades alike
    ("Glass", None), ("Brass", None), ("BrushedStainlessSteel", None), ("Wood", None), ("Chrome", None),
])
def test_infer_label(name: str, label: str | None) -> None:
    assert infer_label(name) == label


def test_tokens_split_camel_case_digits_and_punctuation() -> None:
    assert name_tokens("room1_TableLeg_3") == ["room", "table", "leg"]
    assert name_tokens("HDRWindow.002") == ["hdr", "window"]


def test_shape_label_order_name_material_texture_emitter_file_stem() -> None:
    args = dict(window_globs=(), label_globs=(), file_stem=None)
    assert shape_label("Mesh_3", "Material.001", ("tex/Oak_Floor_diffuse.jpg",), False, **args) == "floor"
    assert shape_label("Mesh_3", "WallPaint", (), False, **args) == "wall"
    assert shape_label("Mesh_3", None, (), True, **args) == "light"
    assert shape_label("Mesh_3", None, (), False, window_globs=(), label_globs=(), file_stem="sofa") == "furniture"
    assert shape_label("Mesh_3", None, (), False, window_globs=("mesh_*",), label_globs=(), file_stem=None) == "window"
    assert shape_label("floor_rug", None, (), False, window_globs=(), label_globs=(("*rug*", "furniture"),),
                       file_stem=None) == "furniture"
    assert shape_label("Mesh_3", None, (), False, **args) == "other"
