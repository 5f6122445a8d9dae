# Sourced by the tools: where things are, and how to configure a build.
DERMIS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="${JOBS:-$(nproc)}"
# A hand-built OpenUSD is used when present (see DEVELOPERS.md); without one the
# Hydra plugin and the USD tests are skipped.
PXR_HINTS=()
for d in "${PXR_ROOT:-}" /opt/openusd /usr/local/openusd; do
  if [ -n "$d" ] && [ -f "$d/pxrConfig.cmake" ]; then PXR_HINTS=(-DCMAKE_PREFIX_PATH="$d"); break; fi
done
configure() { # configure BUILD_DIR [cmake args...]
  local dir="$1"; shift
  cmake -S "$DERMIS_ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${PXR_HINTS[@]}" "$@" >/dev/null
}
