#!/usr/bin/env bash
# Build the one-file-to-install artifacts of hospital-fleet:
#   dist/hospital-fleet-VERSION-linux-x86_64.tar.gz  the one-folder PyInstaller program
#   dist/hospital-fleet_VERSION_amd64.deb            the same folder under /opt/hospital-fleet
#
# usage: packaging/build.sh [--venv DIR] [--no-deb]
#   --venv DIR  use (and update) this virtual environment instead of a fresh build/package-venv;
#               the project is installed into it non-editable with its `package` extra
#   --no-deb    only the tar.gz
# Environment: DEB_COMPRESSION=xz for a smaller, much slower to build .deb (default gzip).
# Needs python3 (3.11, with a shared libpython, as PyInstaller requires), and dpkg-deb for the .deb.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

VENV=build/package-venv
FRESH_VENV=1
BUILD_DEB=1
while [ $# -gt 0 ]; do
  case "$1" in
    --venv) VENV=$2; FRESH_VENV=0; shift 2 ;;
    --no-deb) BUILD_DEB=0; shift ;;
    -h|--help) sed -n "2,12p" "$0"; exit 0 ;;
    *) echo "build.sh: unknown argument: $1" >&2; exit 2 ;;
  esac
done

VENV=$(realpath -m "$VENV")
if [ "$BUILD_DEB" = 1 ] && ! command -v dpkg-deb >/dev/null 2>&1; then
  echo "build.sh: no dpkg-deb on this machine: building the tar.gz only" >&2
  BUILD_DEB=0
fi
VERSION=$(python3 -c 'import re,sys; print(re.search(r"__version__\s*=\s*\"([^\"]+)\"", open("hospital_fleet/_version.py").read()).group(1))')
ARCH=x86_64
DEB_ARCH=amd64
[ "$(uname -m)" = "$ARCH" ] || { echo "build.sh: this script builds linux-$ARCH artifacts only" >&2; exit 2; }
NAME=hospital-fleet-$VERSION-linux-$ARCH
TARBALL=dist/$NAME.tar.gz
DEB=dist/hospital-fleet_${VERSION}_$DEB_ARCH.deb
started=$(date +%s)
step() { echo "== build.sh [$(( $(date +%s) - started ))s] $*"; }

step "version $VERSION; build venv $VENV"
if [ "$FRESH_VENV" = 1 ]; then
  rm -rf "$VENV"
  python3 -m venv "$VENV"
fi
pip_install() {  # quiet; without the "Location ... is ignored" notes some pip configurations print
  "$VENV/bin/python" -m pip install -q --no-warn-script-location "$@" 2>&1 | { grep -v 'is ignored: it is neither' || true; }
  return "${PIPESTATUS[0]}"
}
pip_install --upgrade pip
# Non-editable: PyInstaller then finds the packages and the package data exactly as pip installs them.
pip_install "$ROOT[package]"
installed=$("$VENV/bin/python" -c 'import hospital_fleet; print(hospital_fleet.__version__)')
[ "$installed" = "$VERSION" ] || { echo "build.sh: the venv has hospital-fleet $installed, not $VERSION" >&2; exit 1; }

step "PyInstaller"
rm -rf build/pyinstaller build/pyinstaller-work
# Run from build/ so that the project's source tree is not on sys.path: modules come from the venv.
(cd build && "$VENV/bin/python" -m PyInstaller --noconfirm --log-level WARN \
  --distpath pyinstaller --workpath pyinstaller-work "$ROOT/packaging/hospital-fleet.spec")
APP=build/pyinstaller/hospital-fleet
# Some wheels ship their extension modules with full debug info (pybullet's: 134 MB of 139 MB);
# dropping the debug sections only (symbols stay) is safe and keeps the bundle a third smaller.
if command -v strip >/dev/null 2>&1 && command -v file >/dev/null 2>&1; then
  find "$APP" -type f \( -name '*.so' -o -name '*.so.*' \) -print0 | xargs -0 file | grep 'with debug_info' \
    | cut -d: -f1 | while read -r lib; do strip --strip-debug "$lib"; done
else
  echo "build.sh: no strip/file here: libraries keep their debug info (the bundle is ~125 MB larger)" >&2
fi
cp packaging/hospital-fleet.desktop resources/icons/hospital-fleet.png resources/icons/hospital-fleet.svg "$APP/"
frozen=$(QT_QPA_PLATFORM=offscreen "$APP/hospital-fleet" --version)
[ "$frozen" = "hospital-fleet $VERSION" ] || { echo "build.sh: the frozen program says '$frozen'" >&2; exit 1; }

step "archive $TARBALL"
mkdir -p dist
rm -rf "build/$NAME" && cp -a "$APP" "build/$NAME"
tar -C build -czf "$TARBALL" "$NAME"
rm -rf "build/$NAME"

if [ "$BUILD_DEB" = 1 ]; then
  step "Debian package $DEB"
  DEBROOT=build/deb/hospital-fleet_${VERSION}_$DEB_ARCH
  rm -rf build/deb && mkdir -p "$DEBROOT/DEBIAN" "$DEBROOT/opt" "$DEBROOT/usr/bin" \
    "$DEBROOT/usr/share/applications" "$DEBROOT/usr/share/icons/hicolor/256x256/apps" \
    "$DEBROOT/usr/share/icons/hicolor/scalable/apps" "$DEBROOT/usr/share/doc/hospital-fleet"
  cp -a "$APP" "$DEBROOT/opt/hospital-fleet"
  ln -s /opt/hospital-fleet/hospital-fleet "$DEBROOT/usr/bin/hospital-fleet"
  install -m 644 packaging/hospital-fleet.desktop "$DEBROOT/usr/share/applications/hospital-fleet.desktop"
  install -m 644 resources/icons/hospital-fleet.png "$DEBROOT/usr/share/icons/hicolor/256x256/apps/hospital-fleet.png"
  install -m 644 resources/icons/hospital-fleet.svg "$DEBROOT/usr/share/icons/hicolor/scalable/apps/hospital-fleet.svg"
  install -m 644 docs/INSTALL.md "$DEBROOT/usr/share/doc/hospital-fleet/INSTALL.md"
  installed_kb=$(du -sk --exclude=DEBIAN "$DEBROOT" | cut -f1)
  # The newest glibc symbol version any bundled library needs: the bundle carries this machine's
  # libstdc++, libexpat, ... so it runs on this distribution's glibc or newer.
  glibc=$(find "$APP" -type f -name '*.so*' -print0 | xargs -0 objdump -T 2>/dev/null \
    | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -Vu | tail -1)
  sed -e "s/@VERSION@/$VERSION/" -e "s/@ARCH@/$DEB_ARCH/" -e "s/@INSTALLED_SIZE@/$installed_kb/" \
    -e "s/@GLIBC@/${glibc:-2.36}/" \
    packaging/debian/control.in > "$DEBROOT/DEBIAN/control"
  install -m 755 packaging/debian/postinst packaging/debian/postrm "$DEBROOT/DEBIAN/"
  # gzip: every dpkg reads it, and it takes seconds where xz takes minutes for ~15% less.
  dpkg-deb --root-owner-group -Z"${DEB_COMPRESSION:-gzip}" --build "$DEBROOT" "$DEB" >/dev/null
  rm -rf build/deb
fi

step "done"
size() { du -sh --apparent-size "$1" | cut -f1; }
echo "program folder  $APP  $(size "$APP") ($(find "$APP" -type f | wc -l) files)"
echo "archive         $TARBALL  $(size "$TARBALL")"
[ "$BUILD_DEB" = 1 ] && echo "Debian package  $DEB  $(size "$DEB")"
echo "build time      $(( $(date +%s) - started )) s"
