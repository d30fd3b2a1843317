#!/usr/bin/env bash
# Real 3D-FRONT / 3D-FUTURE sample files for trying scenes.source = "3dfront" (nothing is committed).
#
# 3D-FRONT and 3D-FUTURE are published under their own terms of use (research only, no
# redistribution): their files stay out of this repository. This script copies the few real
# files that the dataset's own tool repositories publish into a local folder:
#
#   3D-FUTURE-ToolBox  (https://github.com/3D-FRONT-FUTURE/3D-FUTURE-ToolBox)
#       data/scene_data/models/<jid>.obj  six raw 3D-FUTURE models as the dataset ships them
#       (3ds Max exports, one of them -- 598194f0-... -- in centimetres, d3eb636c-... with a
#       "glass_001" part), copied to 3D-FUTURE-model/<jid>/raw_model.obj.
#   3D-FRONT-ToolBox   (https://github.com/3D-FRONT-FUTURE/3D-FRONT-ToolBox)
#       config/model_info.json  the toolbox's model table (category ids and bounding boxes in
#       centimetres), copied to 3D-FUTURE-model/model_info_toolbox.json; scripts/scene.py is
#       the reference reader of house files (furniture kept only where "valid" is present and
#       true, UVTransform, textures by material jid).
#
#   pramishp/3d-front-script-representation  (https://github.com/pramishp/3d-front-script-representation)
#       3D-FRONT-test/*.json, dataset_toolkits/0a8d471a-....json  twelve real 3D-FRONT house files
#       as the dataset ships them, copied to 3D-FRONT-real/ (their furniture's models are not public:
#       benchmarks/threedfront_samples.py --real stands boxes of the entries' sizes in for them).
#
# For whole houses with their own furniture, put the house files you downloaded from the
# dataset's site in $OUT/3D-FRONT/ and the full 3D-FUTURE-model / 3D-FRONT-texture folders beside it.
#
# Usage: scripts/fetch_3dfront_samples.sh FUTURE_TOOLBOX_CLONE FRONT_TOOLBOX_CLONE OUT [HOUSES_CLONE]
#   (clones of the repositories, e.g. `git clone https://github.com/3D-FRONT-FUTURE/3D-FUTURE-ToolBox`;
#    bare clones work too; OUT is a folder outside the repository).
set -euo pipefail
future_tb=${1:?clone of 3D-FRONT-FUTURE/3D-FUTURE-ToolBox}
front_tb=${2:?clone of 3D-FRONT-FUTURE/3D-FRONT-ToolBox}
out=${3:?folder to write the samples to}
houses=${4:-}

show() {  # show REPO PATH: the file at HEAD of a work-tree or bare clone
  if git -C "$1" rev-parse --is-bare-repository 2>/dev/null | grep -q true; then
    git --git-dir="$1" show "HEAD:$2"
  else
    git -C "$1" show "HEAD:$2"
  fi
}

mkdir -p "$out/3D-FUTURE-model" "$out/3D-FRONT"
for jid in 0e0c9349-3e73-4623-bee0-feb9cab75dd8 1c992756-170b-4f94-aaac-788c02cfb649 \
           598194f0-6b03-4e15-a76a-683b43a55f09 79c5f514-a006-4e6d-a66f-8d4009cdedfb \
           84e2d46f-02fd-4503-99b4-d8abf7f6ea8b d3eb636c-fd8e-4fcb-a102-49812171f23a; do
  mkdir -p "$out/3D-FUTURE-model/$jid"
  show "$future_tb" "data/scene_data/models/$jid.obj" > "$out/3D-FUTURE-model/$jid/raw_model.obj"
done
show "$front_tb" config/model_info.json > "$out/3D-FUTURE-model/model_info_toolbox.json"
echo "wrote $out/3D-FUTURE-model (6 real models, no textures: the toolbox publishes none)"
if [ -n "$houses" ]; then
  mkdir -p "$out/3D-FRONT-real"
  list() {
    if git -C "$1" rev-parse --is-bare-repository 2>/dev/null | grep -q true; then
      git --git-dir="$1" ls-tree -r --name-only HEAD
    else
      git -C "$1" ls-tree -r --name-only HEAD
    fi
  }
  n=0
  for path in $(list "$houses" | grep -E '^(3D-FRONT-test|dataset_toolkits)/[0-9a-f-]{36}\.json$'); do
    # A file the clone holds only as a pointer (or not at all) is left out.
    if show "$houses" "$path" > "$out/3D-FRONT-real/$(basename "$path")" 2>/dev/null \
        && head -c 64 "$out/3D-FRONT-real/$(basename "$path")" | grep -q '"uid"'; then
      n=$((n + 1))
    else
      rm -f "$out/3D-FRONT-real/$(basename "$path")"
    fi
  done
  echo "wrote $out/3D-FRONT-real ($n real house files)"
fi
