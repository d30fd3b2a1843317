#!/usr/bin/env bash
# Fetch the furnished public Mitsuba scenes the XML fidelity figures were measured on
# (docs/public_scenes.md): Mitsuba ports of Benedikt Bitterli's rendering resources
# (benedikt-bitterli.me/resources, CC-BY; each folder's LICENSE.txt names the author), as kept
# in the public repository jgarciapueyo/mitsuba2-transient-scenes at a fixed commit.
#
#   scripts/fetch_public_scenes.sh [DEST]     # default DEST: ./public_scenes (outside git: ignored)
#
# DEST/<scene>/scene.xml then loads with `scenes.source = "mitsuba_xml"` and runs in
# benchmarks/xml_fidelity.py and benchmarks/bench_scene_fidelity.py. The scenes are not
# committed to this repository (about 70 MB).
set -euo pipefail

DEST=${1:-public_scenes}
REPO=${SCENES_REPO:-https://github.com/jgarciapueyo/mitsuba2-transient-scenes.git}  # or a local mirror
COMMIT=ab67c4caa9228aa9d4115aeb90c3d3bab0aaf7b5
# living-room: 'The Grey & White Room' (Wig42): envmap through windows, roughplastic, conductors, a mirror, glass.
# staircase: 'The Wooden Staircase' (Wig42): area lights, roughplastic, brass/gold/copper, a bumpmap, glass.
# staircase2: 'Modern Hall' (NewSee2l035): 13 area emitters, tiles, roughconductor, a glass balustrade.
SCENES=(living-room staircase staircase2)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git clone --quiet --filter=blob:none --no-checkout "$REPO" "$tmp/repo"
git -C "$tmp/repo" sparse-checkout set --no-cone "${SCENES[@]/%//}"
git -C "$tmp/repo" checkout --quiet "$COMMIT"
mkdir -p "$DEST"
for s in "${SCENES[@]}"; do
    rm -rf "${DEST:?}/$s"
    cp -r "$tmp/repo/$s" "$DEST/$s"
    echo "$DEST/$s/scene.xml"
done
