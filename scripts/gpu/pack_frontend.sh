#!/usr/bin/env bash
# Packs numba and llvmlite, which the event frontend's compiled loops need and the GPU machine lacks, for that
# machine's Python 3.12 at the versions installed here, into .gpu/frontend/site.tar.xz (about 44 MiB; .gpu/ is
# ignored by git). Run it here from the repository root, then carry .gpu/frontend to frontend_speed.sh.
# The first run downloads and compresses (about a minute); later runs copy from the cache.
set -euo pipefail
cd "$(dirname "$0")/../.."
pins=$(python -c "import llvmlite, numba; print(f'numba=={numba.__version__} llvmlite=={llvmlite.__version__}')")
cache=${XDG_CACHE_HOME:-$HOME/.cache}/gpu-frontend-pack/$(echo "$pins" | sha1sum | cut -c1-12)
if [[ ! -f $cache/site.tar.xz ]]; then
  rm -rf "$cache" && mkdir -p "$cache/wheels" "$cache/site"
  # shellcheck disable=SC2086  # the pins are words
  (cd "$cache" && python -m pip download --quiet --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux2014_x86_64 -d wheels $pins)
  for wheel in "$cache"/wheels/*.whl; do python -m zipfile -e "$wheel" "$cache/site"; done
  echo "pack_frontend: compressing $pins ..."
  tar -C "$cache" -cf - site | xz -T0 -6 > "$cache/site.tar.xz.partial" && mv "$cache/site.tar.xz.partial" "$cache/site.tar.xz"
fi
mkdir -p .gpu/frontend && cp "$cache/site.tar.xz" .gpu/frontend/site.tar.xz
echo "pack_frontend: .gpu/frontend/site.tar.xz ($pins, $(du -m .gpu/frontend/site.tar.xz | cut -f1) MiB)"
