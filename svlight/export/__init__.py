"""Probes and camera images out of the dataset as EXR files that third-party tools open.

One module per format: ``cube`` (OpenEXR's own cube-map strip), ``latlong`` (OpenEXR's and
skylibs' latitude-longitude maps), ``cross`` (skylibs' vertical cross); ``skylibs_meta`` the
``.meta.xml`` sidecar skylibs reads the format from; ``exr`` reads and writes the files;
``dataset`` walks a consolidated dataset and writes them.
"""

FORMATS = ("exr-cube", "exr-latlong", "skylibs-latlong", "skylibs-cross")

# Which format a user of each tool should pick (``svlight export --help``, docs/dataset.md).
FORMAT_ADVICE = ("skylibs (envmap.EnvironmentMap): skylibs-latlong or skylibs-cross (a .meta.xml sidecar "
                 "names the format); OpenEXR's envmap tools and readers that honour the envmap attribute: "
                 "exr-latlong or exr-cube; Blender (World > Environment Texture, equirectangular): "
                 "skylibs-latlong (same handedness and pixel centres; Blender shows its +X at the centre "
                 "column, where this map has the camera's view, -Z: turn the mapping 90 degrees about Z "
                 "to line the frames up)")
