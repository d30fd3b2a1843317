"""Probes and camera images out of the dataset as EXR files that third-party tools open.

One module per format: ``cube`` (OpenEXR's own cube-map strip), ``latlong`` (OpenEXR's
latitude-longitude map), ``cross`` (skylibs' vertical cross); ``exr`` reads and writes the
files; ``dataset`` walks a consolidated dataset and writes them.
"""

FORMATS = ("exr-cube", "exr-latlong", "skylibs-cross")
