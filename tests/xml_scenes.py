"""A third-party-style Mitsuba XML room the tests write: textures, render settings svlight must
ignore, ``$default`` parameters and emitters whose ``to_world`` mirrors them.

``write_room(folder, reference=False)`` writes ``folder/scene.xml`` plus its PNG texture and OBJ
mesh. The user's version carries an integrator plugin Mitsuba does not have and a film
property Mitsuba 3 rejects (``high_quality_edges``); ``reference=True`` writes the same scene
as Mitsuba itself can load it (``path`` integrator, box filter, independent sampler) for
the reference renders.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

WIDTH, HEIGHT = 64, 48
FOV_DEG = 70.0
CAMERA = {"origin": (0.3, 1.4, 1.9), "target": (-0.1, 0.9, -0.5), "up": (0.0, 1.0, 0.0)}
ROOM_HALF, ROOM_HEIGHT = 2.0, 2.5
FLOOR_UV_REPEAT = 2  # the floor texture's to_uv scale: whole repeats, so its mean is the texel mean
# Emitters whose winding faces away from where Mitsuba emits: (shape id, the direction it must light).
MIRRORED_EMITTERS = {"lamp_mirrored": (0.0, -1.0, 0.0), "lamp_flipped": (0.0, -1.0, 0.0),
                     "wall_lamp_mirrored": (1.0, 0.0, 0.0)}


def texture_pixels() -> np.ndarray:
    """16x16 sRGB uint8, top half bright warm, bottom half dark, plus noise: flips and gamma show."""
    rng = np.random.default_rng(7)
    px = rng.integers(20, 90, (16, 16, 3))
    px[:8] += np.array([150, 110, 60])
    return np.clip(px, 0, 255).astype(np.uint8)


def _obj_panel() -> str:
    """A quad with normals and UVs (v up) facing +x, 1.2 m wide and 1.5 m high, centred at the origin."""
    return ("o cabinet_door\n"
            "v 0 -0.75 -0.6\nv 0 -0.75 0.6\nv 0 0.75 0.6\nv 0 0.75 -0.6\n"
            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
            "vn 1 0 0\n"
            "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")


def write_room(folder: Path, reference: bool = False, name: str = "scene.xml") -> Path:
    import mitsuba as mi

    folder.mkdir(parents=True, exist_ok=True)
    mi.Bitmap(texture_pixels()).write(str(folder / "wood.png"))
    (folder / "cabinet.obj").write_text(_obj_panel())
    h, r = ROOM_HEIGHT, ROOM_HALF
    integrator = ('<integrator type="path"><integer name="max_depth" value="-1"/></integrator>' if reference else
                  '<integrator type="svlight_missing_integrator"><integer name="max_depth" value="$depth"/>'
                  '</integrator>')
    film_extra = '<rfilter type="box"/>' if reference else '<boolean name="high_quality_edges" value="true"/>'
    sampler = "independent" if reference else "multijitter"
    cam = CAMERA
    xml = f"""<scene version="3.0.0">
  <default name="spp" value="64"/>
  <default name="depth" value="12"/>
  <default name="res_x" value="{WIDTH}"/>
  <default name="wall" value="0.6, 0.58, 0.55"/>
  {integrator}
  <sensor type="perspective" id="main_camera">
    <float name="fov" value="{FOV_DEG}"/>
    <transform name="to_world">
      <lookat origin="{', '.join(map(str, cam['origin']))}" target="{', '.join(map(str, cam['target']))}"
              up="0, 1, 0"/>
    </transform>
    <sampler type="{sampler}"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="$res_x"/><integer name="height" value="{HEIGHT}"/>
      {film_extra}</film>
  </sensor>
  <bsdf type="diffuse" id="wall_paint"><rgb name="reflectance" value="$wall"/></bsdf>
  <bsdf type="twosided" id="oak">
    <bsdf type="diffuse">
      <texture type="bitmap" name="reflectance">
        <string name="filename" value="wood.png"/>
        <transform name="to_uv"><scale x="{FLOOR_UV_REPEAT}" y="{FLOOR_UV_REPEAT}"/></transform>
      </texture>
    </bsdf>
  </bsdf>
  <texture type="bitmap" id="door_tex"><string name="filename" value="wood.png"/></texture>
  <shape type="rectangle" id="floor">
    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="{r}"/></transform>
    <ref id="oak"/>
  </shape>
  <shape type="rectangle" id="ceiling">
    <transform name="to_world"><rotate x="1" angle="90"/><scale value="{r}"/><translate y="{h}"/></transform>
    <ref id="wall_paint"/>
  </shape>
  <shape type="rectangle">
    <transform name="to_world"><scale x="-{r}" y="{h / 2}"/><translate y="{h / 2}" z="-{r}"/></transform>
    <ref id="wall_paint"/>
  </shape>
  <shape type="rectangle" id="wall_front">
    <transform name="to_world"><rotate y="1" angle="180"/><scale x="{r}" y="{h / 2}"/>
      <translate y="{h / 2}" z="{r}"/></transform>
    <ref id="wall_paint"/>
  </shape>
  <shape type="rectangle" id="wall_left">
    <transform name="to_world"><rotate y="1" angle="90"/><scale x="{r}" y="{h / 2}" z="{r}"/>
      <translate x="-{r}" y="{h / 2}"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.55, 0.2, 0.15"/></bsdf>
  </shape>
  <shape type="rectangle" id="wall_right">
    <transform name="to_world"><rotate y="1" angle="-90"/><scale x="{r}" y="{h / 2}" z="{r}"/>
      <translate x="{r}" y="{h / 2}"/></transform>
    <ref id="wall_paint"/>
  </shape>
  <shape type="obj">
    <string name="filename" value="cabinet.obj"/>
    <transform name="to_world"><scale x="-1"/><rotate y="1" angle="180"/>
      <translate x="-1.98" y="0.9" z="-0.6"/></transform>
    <bsdf type="diffuse"><ref name="reflectance" id="door_tex"/></bsdf>
  </shape>
  <shape type="sphere" id="ball">
    <point name="center" x="0.6" y="0.35" z="-0.4"/><float name="radius" value="0.35"/>
    <bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.1, 0.3, 0.6"/>
      <float name="alpha" value="0.15"/><string name="distribution" value="ggx"/></bsdf>
  </shape>
  <shape type="cube" id="metal_block">
    <transform name="to_world"><scale x="0.3" y="0.25" z="0.3"/><translate x="-0.8" y="0.25" z="-1.0"/></transform>
    <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.2"/></bsdf>
  </shape>
  <shape type="cube" id="side_table">
    <transform name="to_world"><scale x="0.35" y="0.2" z="0.25"/><translate x="1.3" y="0.2" z="0.6"/></transform>
    <bsdf type="principled"><rgb name="base_color" value="0.7, 0.5, 0.3"/><float name="roughness" value="0.4"/>
      <float name="metallic" value="0.3"/><float name="eta" value="1.4"/></bsdf>
  </shape>
  <shape type="sphere" id="glass_ball">
    <point name="center" x="-0.2" y="0.25" z="0.3"/><float name="radius" value="0.25"/>
    <bsdf type="dielectric"><string name="int_ior" value="bk7"/></bsdf>
  </shape>
  <shape type="rectangle" id="glass_pane">
    <transform name="to_world"><scale x="0.4" y="0.3"/><translate x="0.9" y="0.9" z="-1.2"/></transform>
    <bsdf type="thindielectric"><float name="int_ior" value="1.52"/></bsdf>
  </shape>
  <shape type="rectangle" id="lamp_mirrored">
    <transform name="to_world"><rotate x="1" angle="90"/><scale x="-0.35" y="0.35" z="0.35"/>
      <translate x="-0.5" y="{h - 0.01}" z="0.2"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
    <emitter type="area"><rgb name="radiance" value="9, 8, 7"/></emitter>
  </shape>
  <shape type="rectangle" id="lamp_flipped">
    <boolean name="flip_normals" value="true"/>
    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="0.3"/>
      <translate x="0.7" y="{h - 0.01}" z="-0.6"/></transform>
    <emitter type="area"><rgb name="radiance" value="6, 6, 7"/></emitter>
  </shape>
  <shape type="rectangle" id="wall_lamp_mirrored">
    <transform name="to_world"><rotate y="1" angle="90"/><scale y="-0.2" x="0.4" z="0.4"/>
      <translate x="-{r - 0.01}" y="1.8" z="0.9"/></transform>
    <emitter type="area"><rgb name="radiance" value="5, 5, 4"/></emitter>
  </shape>
</scene>
"""
    path = folder / name
    path.write_text(xml)
    return path


# -- one BSDF under test in a tiny lit room (tests/test_scenes_mitsuba_xml_bsdf_kinds.py) ---------------
KIND_WIDTH, KIND_HEIGHT = 40, 30


def kind_texture_pixels(seed: int = 3, channels: int = 3) -> np.ndarray:
    """8x8 sRGB uint8 with a bright left half: a wrong UV flip, scale or gamma moves the mean."""
    rng = np.random.default_rng(seed)
    px = rng.integers(30, 120, (8, 8, channels))
    px[:, :4] += 120
    return np.clip(px, 0, 255).astype(np.uint8)


SKY = '<emitter type="constant"><rgb name="radiance" value="0.3, 0.35, 0.4"/></emitter>'


def sky_pixels() -> np.ndarray:
    """A 32x64 float sky: a bright spot high on one side over a blue gradient (rotations show)."""
    rows, cols = np.meshgrid(np.arange(32), np.arange(64), indexing="ij")
    px = np.stack([0.2 + 0.01 * rows, 0.3 + 0.005 * rows, 0.6 - 0.01 * rows], -1)
    px[(np.abs(rows - 8) < 3) & (np.abs(cols - 40) < 4)] = (40.0, 36.0, 30.0)
    return px.astype(np.float32)


def write_kind_scene(folder: Path, bsdf: str, name: str = "kind.xml", sky: str = SKY) -> Path:
    """A floor, a back wall, an area light and a constant sky; a cube, a panel facing the camera and a
    panel facing away (its back seen) carry ``bsdf`` (an XML ``<bsdf>`` element, id "under_test").

    Render settings are Mitsuba's own reference (path, box filter, independent sampler): svlight's
    ingest drops them, ``mi.load_file`` renders with them.
    """
    import mitsuba as mi

    folder.mkdir(parents=True, exist_ok=True)
    mi.Bitmap(kind_texture_pixels()).write(str(folder / "colour.png"))
    mi.Bitmap(kind_texture_pixels(5, 1)).write(str(folder / "grey.png"))
    mi.Bitmap(sky_pixels()).write(str(folder / "sky.exr"))
    xml = f"""<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="55"/>
    <transform name="to_world"><lookat origin="0.3, 1.3, 3.0" target="0, 0.5, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm"><integer name="width" value="{KIND_WIDTH}"/><integer name="height" value="{KIND_HEIGHT}"/>
      <rfilter type="box"/></film>
  </sensor>
  {bsdf}
  {sky}
  <shape type="rectangle" id="floor">
    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="2"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.45, 0.4"/></bsdf>
  </shape>
  <shape type="rectangle" id="back_wall">
    <transform name="to_world"><scale x="2" y="1.5"/><translate y="1.5" z="-2"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.5, 0.4"/></bsdf>
  </shape>
  <shape type="rectangle" id="lamp">
    <transform name="to_world"><rotate x="1" angle="90"/><scale value="0.5"/><translate x="0.2" y="2.4"/></transform>
    <emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter>
  </shape>
  <shape type="cube" id="block">
    <transform name="to_world"><scale value="0.35"/><rotate y="1" angle="30"/><translate x="-0.6" y="0.35"/></transform>
    <ref id="under_test"/>
  </shape>
  <shape type="rectangle" id="panel">
    <transform name="to_world"><scale x="0.45" y="0.55"/><rotate y="1" angle="-25"/>
      <translate x="0.7" y="0.6" z="-0.4"/></transform>
    <ref id="under_test"/>
  </shape>
  <shape type="rectangle" id="panel_away">
    <transform name="to_world"><scale x="0.35" y="0.3"/><rotate y="1" angle="200"/>
      <translate x="-0.1" y="1.4" z="-1.2"/></transform>
    <ref id="under_test"/>
  </shape>
</scene>
"""
    path = folder / name
    path.write_text(xml)
    return path
