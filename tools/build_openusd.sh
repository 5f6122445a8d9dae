#!/usr/bin/env bash
# Builds and installs OpenUSD (24.11) from a source tree you give, for the Dermis plugin:
# imaging, Python, usdview and the hdEmbree peer, against Debian's OpenSubdiv, TBB and Embree.
# Nothing is downloaded but Debian packages through apt.
#
#   tools/build_openusd.sh SOURCE_TREE [PREFIX]      (PREFIX defaults to /opt/openusd)
#
# Environment: OPENUSD_LEAN=1 builds only what the plugin, dermis-hdrender and the C++ USD tests
# need (no Python, no GL: so no usdview, usdrecord, Storm or hdEmbree), in about half the time;
# OPENUSD_LEAN=gl keeps GL, so Storm and the hdEmbree peer are built for C++ hosts such as
# dermis-hdrender (still no Python, usdview or usdrecord).
# OPENUSD_BUILD_DIR (default SOURCE_TREE/../openusd-build), OPENEXR_SOURCE (a
# Debian openexr source tree that supplies dwaLookups.h when the snapshot lacks it; without
# one, the script fetches the source package with `apt-get source`, adding a deb-src entry).
# Over two hours on two cores (4,170 steps; the imaging libraries are the slower half).
set -euo pipefail
src="${1:?usage: tools/build_openusd.sh SOURCE_TREE [PREFIX]}"
prefix="${2:-/opt/openusd}"
src="$(cd "$src" && pwd)"
here="$(cd "$(dirname "$0")" && pwd)"
build="${OPENUSD_BUILD_DIR:-$(dirname "$src")/openusd-build}"
[ -f "$src/pxr/pxrConfig.cmake.in" ] || { echo "build_openusd: $src is not an OpenUSD source tree" >&2; exit 2; }

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo

# Dermis' own packages, and what OpenUSD's imaging, Python bindings and usdview build with.
"$here/deps.sh" python3-dev python3-jinja2 libgl-dev libx11-dev libxt-dev qtbase5-dev-tools \
  python3-pyside2.qtcore python3-pyside2.qtgui python3-pyside2.qtwidgets python3-pyside2.qtopengl \
  python3-opengl xvfb dpkg-dev

# A source snapshot without files of 4 MiB or more lacks this generated OpenEXR table;
# Debian's openexr source package has the same file (OpenEXR 3.1).
dwa="$src/pxr/imaging/hio/OpenEXR/OpenEXRCore/dwaLookups.h"
if [ ! -s "$dwa" ]; then
  exr_src="${OPENEXR_SOURCE:-}"
  if [ -z "$exr_src" ]; then
    exr_src="$build/openexr-source"
    if [ ! -d "$exr_src" ]; then
      if ! apt-get source --print-uris openexr >/dev/null 2>&1; then
        echo "build_openusd: adding a deb-src entry for Debian's openexr source package"
        $SUDO tee /etc/apt/sources.list.d/dermis-deb-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
        $SUDO apt-get update -qq
      fi
      mkdir -p "$exr_src"
      (cd "$exr_src" && apt-get source -qq openexr >/dev/null)
    fi
  fi
  found="$(find "$exr_src" -name dwaLookups.h -path '*OpenEXR*' | head -n 1)"
  [ -n "$found" ] || { echo "build_openusd: no dwaLookups.h under $exr_src" >&2; exit 1; }
  echo "build_openusd: dwaLookups.h from $found"
  cp "$found" "$dwa"
fi

# Debian's PySide2 has no pyside2-uic; Qt's own uic writes Python.
mkdir -p "$build/bin"
cat >"$build/bin/pyside2-uic" <<'EOF'
#!/bin/sh
exec /usr/lib/qt5/bin/uic -g python "$@"
EOF
chmod +x "$build/bin/pyside2-uic"

lean=(-DPXR_ENABLE_PYTHON_SUPPORT=ON -DPXR_BUILD_USDVIEW=ON -DPXR_ENABLE_GL_SUPPORT=ON)
case "${OPENUSD_LEAN:-0}" in
  1) lean=(-DPXR_ENABLE_PYTHON_SUPPORT=OFF -DPXR_BUILD_USDVIEW=OFF -DPXR_ENABLE_GL_SUPPORT=OFF) ;;
  gl) lean=(-DPXR_ENABLE_PYTHON_SUPPORT=OFF -DPXR_BUILD_USDVIEW=OFF -DPXR_ENABLE_GL_SUPPORT=ON) ;;
esac

cmake -S "$src" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=Release \
  "${lean[@]}" \
  -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DPXR_BUILD_IMAGING=ON -DPXR_BUILD_USD_IMAGING=ON \
  -DPXR_BUILD_EMBREE_PLUGIN=ON -DEMBREE_LOCATION=/usr \
  -DPXR_BUILD_TESTS=OFF -DPXR_BUILD_EXAMPLES=OFF -DPXR_BUILD_TUTORIALS=OFF \
  -DPXR_ENABLE_MATERIALX_SUPPORT=OFF -DPXR_ENABLE_PTEX_SUPPORT=OFF \
  -DPXR_ENABLE_OPENVDB_SUPPORT=OFF -DPXR_BUILD_DOCUMENTATION=OFF \
  -DPYSIDEUICBINARY="$build/bin/pyside2-uic" -DPYSIDE_USE_PYSIDE2=ON
cmake --build "$build" -j "$(nproc)"
$SUDO cmake --install "$build"
echo "build_openusd: installed to $prefix (Dermis finds it there, or set PXR_ROOT=$prefix)"
