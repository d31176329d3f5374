#!/usr/bin/env bash
# Build OpenFAST v5.0.0's libopenfastlib.so once per machine and cache it, so every clone reuses it.
#   source: $OPENFAST_SRC (a tree or a .tar.gz) | ../shared/vendor/openfast-5.0.0-src.tar.gz
#           | a shallow clone of tag v5.0.0 (users with a network)
#   or, with no OPENFAST_SRC: the prebuilt copy of this cache in ../shared/vendor (sha256-checked)
#   cache:  ${XDG_CACHE_HOME:-~/.cache}/fowt/openfast/<version>-<flags>/lib/libopenfastlib.so
# Prints the library's path on stdout as its last line; everything else goes to stderr.
# COMPILE_LABVIEW: without it ServoDyn refuses external pitch and torque (PCMode/VSContrl 4;
# OpenFAST issue 3143); COMPILE_SIMULINK would do the same but renames the output files.
set -euo pipefail
VERSION=5.0.0
TAG=v$VERSION
KEY="$VERSION-release-double-labview"
here="$(cd "$(dirname "$0")/.." && pwd)"
cache="${XDG_CACHE_HOME:-$HOME/.cache}/fowt/openfast/$KEY"
lib="$cache/lib/libopenfastlib.so"
log() { echo "make openfast: $*" >&2; }

need=()
command -v gfortran >/dev/null || need+=(gfortran)
command -v cmake >/dev/null || need+=(cmake)
for p in libblas-dev liblapack-dev; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
    log "installing Debian packages: ${need[*]}"
    sudo=$([ "$(id -u)" -eq 0 ] || echo sudo)
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        "${need[@]}" >/dev/null
fi

if [ -f "$cache/BUILT" ] && [ -f "$lib" ]; then
    log "cached: $lib (built $(cat "$cache/BUILT"))"
    echo "$lib"; exit 0
fi

# A prebuilt copy of this very cache (../shared/vendor/README.md: built by this script from the
# vendored source on this machine kind) saves the 25-55 min build; taken only with its sha256.
prebuilt="$here/../shared/vendor/openfast-$VERSION-release-double-labview-linux-$(uname -m).tar.gz"
PREBUILT_SHA256=149ac4d395e7241383b132471f840296b27ce1fc60f7b97413487f7e25582cc3
if [ -z "${OPENFAST_SRC:-}" ] && [ -f "$prebuilt" ]; then
    if [ "$(sha256sum "$prebuilt" | cut -d' ' -f1)" = "$PREBUILT_SHA256" ]; then
        mkdir -p "$(dirname "$cache")"
        tar -xzf "$prebuilt" -C "$(dirname "$cache")"
        if [ -f "$cache/BUILT" ] && [ -f "$lib" ]; then
            log "unpacked the prebuilt library $prebuilt (built $(cat "$cache/BUILT"))"
            echo "$lib"; exit 0
        fi
        log "the prebuilt $prebuilt holds no $KEY/lib/libopenfastlib.so: building from source"
    else
        log "the prebuilt $prebuilt is not the one of ../shared/vendor/README.md (sha256): building from source"
    fi
fi

mkdir -p "$(dirname "$cache")"
work="$(mktemp -d "$(dirname "$cache")/.build-XXXXXX")"
trap 'rm -rf "$work"' EXIT
src="${OPENFAST_SRC:-}"
vendored="$here/../shared/vendor/openfast-$VERSION-src.tar.gz"
if [ -z "$src" ] && [ -f "$vendored" ]; then src="$vendored"; fi
origin="${src:-git clone of $TAG}"
if [ -z "$src" ]; then
    log "no OPENFAST_SRC and no vendored tarball: cloning OpenFAST $TAG"
    git clone -q --depth 1 -b "$TAG" https://github.com/OpenFAST/openfast.git "$work/src"
    src="$work/src"
elif [ -f "$src" ]; then
    mkdir "$work/src"
    tar -xzf "$src" -C "$work/src" --strip-components=1
    src="$work/src"
elif [ ! -f "$src/CMakeLists.txt" ]; then
    log "error: OPENFAST_SRC=$src is neither a .tar.gz nor a tree with CMakeLists.txt"; exit 2
fi

log "building $KEY from $src (tens of minutes on 2 cores; log: $cache.log)"
start=$(date +%s)
{
    cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DDOUBLE_PRECISION=ON \
        -DBUILD_TESTING=OFF -DVARIABLE_TRACKING=OFF -DCMAKE_Fortran_FLAGS=-DCOMPILE_LABVIEW
    cmake --build "$work/build" --target openfastlib -j "$(nproc)"
} >"$cache.log" 2>&1 || { log "build failed; the last lines of $cache.log:"; tail -20 "$cache.log" >&2; exit 1; }
built="$(find "$work/build" -name libopenfastlib.so -print -quit)"
mkdir -p "$work/out/lib"
cp "$built" "$work/out/lib/"
echo "$(date -u +%FT%TZ) in $(( $(date +%s) - start )) s from $origin" >"$work/out/BUILT"
rm -rf "$cache"
mv "$work/out" "$cache"
log "built in $(( $(date +%s) - start )) s: $lib"
echo "$lib"
