#!/usr/bin/env bash
# Time to first image through Hydra, Dermis beside OpenUSD's hdEmbree in one run: each stage is
# rendered by both delegates through dermis-hdrender, alternately (so that both see the same
# state of the machine), ROUNDS times; prints each delegate's median and their ratio.
#
#   tools/first_image.sh [-n ROUNDS] [-w WIDTH] [STAGE...]   (default: the plugin test scenes)
#
# Needs a Dermis build against an OpenUSD that has hdEmbree (tools/build_openusd.sh with
# OPENUSD_LEAN=gl or without OPENUSD_LEAN): DERMIS_BUILD (default build/) holds dermis-hdrender
# and the plugin; PXR_PLUGINPATH_NAME is set to its plugin folder unless given.
set -euo pipefail
source "$(dirname "$0")/common.sh"
rounds=5 width=512
while getopts "n:w:" o; do
  case "$o" in
    n) rounds="$OPTARG" ;;
    w) width="$OPTARG" ;;
    *) echo "usage: tools/first_image.sh [-n ROUNDS] [-w WIDTH] [STAGE...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
build="${DERMIS_BUILD:-$DERMIS_ROOT/build}"
hdrender="$build/bin/dermis-hdrender"
[ -x "$hdrender" ] || { echo "first_image: no $hdrender (a build with OpenUSD is needed)" >&2; exit 2; }
export PXR_PLUGINPATH_NAME="${PXR_PLUGINPATH_NAME:-$build/plugin/usd}"
stages=("$@")
if [ ${#stages[@]} -eq 0 ]; then
  for s in base instancer light_distant light_dome light_rect light_sphere skin subdiv textured; do
    stages+=("$DERMIS_ROOT/tests/plugin/scenes/$s.usda")
  done
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
# The "time to first image" line dermis-hdrender prints; "-" where the render failed.
first_image() {
  "$hdrender" "$1" -o "$out/x.exr" --renderer "$2" --width "$width" --spp 16 2>"$out/err" |
    sed -n 's/.*time to first image \([0-9.]*\) s.*/\1/p' | head -n 1 | grep . || echo -
}
median() { tr ' ' '\n' | grep -v '^-$' | sort -g | awk '{a[NR]=$1} END {print NR ? a[int((NR+1)/2)] : "-"}'; }
if [ "$(first_image "${stages[0]}" Embree)" = - ]; then
  echo "first_image: hdEmbree does not render here ($(head -c 300 "$out/err"))" >&2
  exit 2
fi
printf "%-28s %12s %12s %18s\n" stage "Dermis s" "hdEmbree s" "Dermis/hdEmbree"
for stage in "${stages[@]}"; do
  d=() e=()
  for ((i = 0; i < rounds; ++i)); do
    d+=("$(first_image "$stage" Dermis)")
    e+=("$(first_image "$stage" Embree)")
  done
  md="$(echo "${d[*]}" | median)" me="$(echo "${e[*]}" | median)"
  ratio="$(awk -v a="$md" -v b="$me" 'BEGIN { if (a == "-" || b == "-" || b == 0) print "-"; else printf "%.2f", a / b }')"
  printf "%-28s %12s %12s %18s\n" "$(basename "$stage")" "$md" "$me" "$ratio"
done
echo "(time to first image from dermis-hdrender: median of $rounds, ${width} px wide, each delegate alternately)"
