#!/usr/bin/env bash
# `cpack -G DEB` in BUILD makes toi_<version>_amd64.deb; unpacked into a throw-away root
# (dpkg -x), every ELF file finds all its libraries (ldd), every Depends: package is a real
# Debian package installed here, `toi --help` runs and `import toi` works from that root.
#   package_test.sh BUILD_DIR VERSION
set -euo pipefail
BUILD="$1" VERSION="$2"
WORK="$BUILD/package-test"
rm -rf "$WORK" "$BUILD"/toi_*_amd64.deb
mkdir -p "$WORK"
(cd "$BUILD" && cpack -G DEB > "$WORK/cpack.log" 2>&1) || { cat "$WORK/cpack.log" >&2; exit 1; }
DEB="$BUILD/toi_${VERSION}_amd64.deb"
[ -f "$DEB" ] || { echo "cpack made no $DEB" >&2; ls "$BUILD"/*.deb >&2 || true; exit 1; }
ROOT="$WORK/root"
dpkg -x "$DEB" "$ROOT"

depends=$(dpkg-deb -f "$DEB" Depends)
echo "Depends: $depends"
for want in libtorch libopencv libxgboost python3-numpy; do
  grep -q "$want" <<<"$depends" || { echo "Depends: names no $want package" >&2; exit 1; }
done
# Each dependency is satisfied here: its first alternative is an installed package, or one
# that an installed package provides (libspdlog1.10 provides libspdlog1.10-fmt9).
provided=$(dpkg-query -W -f='${db:Status-Abbrev} ${Package} ${Provides}\n' | awk '$1 == "ii" { $1 = ""; print }' |
           sed -E 's/\([^)]*\)//g; s/,/ /g')
IFS=',' read -ra groups <<<"$depends"
for g in "${groups[@]}"; do
  pkg=$(sed -E 's/^ *//; s/[ (|].*//' <<<"$g")
  grep -qw -- "$pkg" <<<"$provided" || { echo "Depends: $pkg is neither installed nor provided here" >&2; exit 1; }
done

missing=0
while IFS= read -r -d '' f; do
  if [[ "$(file -b "$f")" == ELF* ]]; then
    if [[ "$(ldd "$f" 2>&1)" == *"not found"* ]]; then
      echo "ldd $f:" >&2; ldd "$f" | grep 'not found' >&2; missing=1
    fi
  fi
done < <(find "$ROOT" -type f \( -perm -u+x -o -name '*.so*' \) -print0)
[ "$missing" = 0 ]

help=$("$ROOT/usr/bin/toi" --help)
grep -q "Subcommands:" <<<"$help" || { echo "toi --help printed no command list" >&2; exit 1; }
PYTHONPATH="$ROOT/usr/lib/python3/dist-packages" /usr/bin/python3 -c "import toi, sys; print('import toi', toi.__version__ if hasattr(toi, '__version__') else '')"
echo "package: $DEB ($(du -h "$DEB" | cut -f1)) unpacks, links and runs"
