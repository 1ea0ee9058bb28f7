#!/usr/bin/env bash
# GPU figures on a machine with a GPU, in one command: the dam-break family of `sph bench gpu`
# (docs/gpu.md) and the app's teapot scene headless on both backends at 2,000 and 8,000
# particles (docs/performance.md). Made for a lent machine that has no Rust toolchain and
# whose time is short: everything is built here, it only runs there.
#
#   tools/device_bench.sh pack    here: release build of `sph` and `teapot`, stripped and
#                                 compressed into .device/ (the teapot binary is about 96 MB
#                                 stripped, 30 MB compressed), and the Vulkan loader packages
#                                 into .gl/; both are kept out of git (.git/info/exclude)
#   tools/device_bench.sh run     there, in a copy of the repository that carries .device/
#                                 and .gl/: unpacks the loaders, runs the benchmarks and
#                                 writes into $OUT (or ./device-out): gpu.md (the page
#                                 `sph bench gpu` writes), teapot.jsonl (one JSON line per
#                                 headless run), adapter.txt and log.txt
#
# Each part of `run` has its own time limit (DEVICE_BENCH_GPU_S for `sph bench gpu`, 180 s by
# default; DEVICE_BENCH_TEAPOT_S per teapot run, 90 s; together inside the device tool's
# 600 s per command): a part that runs out is logged and the next one starts, so one slow
# part does not cost the others' figures. A teapot run prints its JSON line at its end: one
# that runs out leaves none.
#
# With the device tool (its README in the library): `pack` here, then one call of
#   run(command: "tools/device_bench.sh run", carry: [".device", ".gl"], timeout_s: 600)
# and the files come back from $OUT; the adapter's name is in adapter.txt and gpu.md.
set -euo pipefail
cd "$(dirname "$0")/.."

pack() {
  cargo build --release --locked
  cargo build --release --locked -p sph_cli
  mkdir -p .device .gl
  for bin in sph teapot; do
    strip -o ".device/$bin" "target/release/$bin"
    gzip -f -9 ".device/$bin"
  done
  for path in /.device/ /.gl/; do
    grep -qxF "$path" .git/info/exclude 2>/dev/null || echo "$path" >>.git/info/exclude
  done
  # the Vulkan loader and the EGL/GL dispatch libraries (the device README's list)
  local lists=/tmp/amd64-lists
  mkdir -p "$lists/partial"
  local o=(-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 "-oDir::State::Lists=$lists")
  apt-get "${o[@]}" update -qq
  (cd .gl && apt-get "${o[@]}" download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 \
    libglx0 libgles2)
  du -ch .device/* .gl/* | tail -1
}

run() {
  for b in sph teapot; do
    if [ ! -s ".device/$b.gz" ]; then
      echo "device_bench: .device/$b.gz is missing: run \`tools/device_bench.sh pack\` here and carry .device" >&2
      exit 1
    fi
  done
  local out="${OUT:-$PWD/device-out}"
  mkdir -p "$out"
  local log="$out/log.txt"
  : >"$log"
  if ls .gl/*.deb >/dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
  fi
  # the driver's files where the loader does not look for them by itself
  local icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  if [ -f "$icd" ] && [ -z "${VK_DRIVER_FILES:-}" ]; then
    export VK_DRIVER_FILES="$icd"
    export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  fi
  local bin=/tmp/device-bin
  mkdir -p "$bin"
  for b in sph teapot; do
    gzip -dc ".device/$b.gz" >"$bin/$b"
    chmod +x "$bin/$b"
  done
  { nvidia-smi -L 2>&1 || true; nproc; } >"$out/adapter.txt"
  export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
  export BEVY_ASSET_ROOT="$PWD"
  echo "sph bench gpu" | tee -a "$log"
  timeout "${DEVICE_BENCH_GPU_S:-180}" "$bin/sph" bench gpu --markdown "$out/gpu.md" \
    --budget 30 >>"$log" 2>&1 || echo "sph bench gpu: exit $?" | tee -a "$log"
  : >"$out/teapot.jsonl"
  for n in 2000 8000; do
    for backend in gpu cpu; do
      echo "teapot --headless --backend $backend --particles $n" | tee -a "$log"
      timeout "${DEVICE_BENCH_TEAPOT_S:-90}" "$bin/teapot" --headless --backend "$backend" \
        --particles "$n" --seconds 15 2>>"$log" | tail -1 >>"$out/teapot.jsonl" ||
        echo "teapot $backend $n: exit $?" | tee -a "$log"
    done
  done
  cat "$out/teapot.jsonl"
}

case "${1:-}" in
  pack) pack ;;
  run) run ;;
  *)
    echo "usage: tools/device_bench.sh pack|run" >&2
    exit 2
    ;;
esac
