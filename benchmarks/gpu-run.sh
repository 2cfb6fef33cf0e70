#!/usr/bin/env bash
# Runs the GPU workloads of `curvepatch bench` (6: gpu_eval, 7: render) and
# benchmarks/host_frame_cost.py (the viewer's 60 fps goal: 1,024 patches,
# 100,000 strands) on a real GPU over headless EGL and writes their tables to a file.
#
#   bash benchmarks/gpu-run.sh [OUT.md]      (default: gpu-bench.md in the repo root)
#
# It builds its own venv from this checkout (pip install -e '.[bench]';
# peers are optional, so a failed extra falls back to a plain install; the
# Utah teapot the render workload draws is package data). On a
# machine without network access, point WHEELHOUSE at a folder of wheels made
# beforehand on a connected machine, e.g.
#   pip download -d wheelhouse numpy moderngl glcontext glfw pillow scipy setuptools wheel
# and it installs from there with --no-index. Budget: under 7 minutes (the
# runs are capped at RENDER_TIMEOUT=100, EVAL_TIMEOUT=170 and FRAME_TIMEOUT=120
# seconds; the 10,000-patch evaluation is the long one, mostly host-side
# preparation in GpuEvaluator).
# It refuses to report a software renderer (llvmpipe) as a GPU run unless
# ALLOW_SOFTWARE=1 is set.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$repo/gpu-bench.md}
venv=${VENV:-${TMPDIR:-/tmp}/curvepatch-gpu-venv}
python=${PYTHON:-python3}

echo "== venv $venv"
"$python" -m venv "$venv"
pip=("$venv/bin/pip" install --quiet --disable-pip-version-check)
if [[ -n "${WHEELHOUSE:-}" ]]; then
    pip+=(--no-index --find-links "$WHEELHOUSE")
fi
if ! "${pip[@]}" -e "$repo[bench]"; then
    echo "== '.[bench]' did not install (a peer is missing); installing without the peers"
    "${pip[@]}" -e "$repo"
fi

echo "== GL"
"$venv/bin/python" - <<'PY'
import os, sys
from curvepatch.renderer import create_context
ctx = create_context("egl")
info = ctx.info
print(info["GL_VENDOR"], "|", info["GL_RENDERER"], "|", info["GL_VERSION"])
software = any(word in info["GL_RENDERER"].lower() for word in ("llvmpipe", "softpipe", "swrast"))
if software and os.environ.get("ALLOW_SOFTWARE") != "1":
    sys.exit("EGL gave a software renderer, not a GPU: check the NVIDIA driver's EGL vendor file "
             "(/usr/share/glvnd/egl_vendor.d/10_nvidia.json) or set ALLOW_SOFTWARE=1 to run anyway")
PY
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true

# Rendering first (it is the cheaper of the two), then GPU evaluation; both
# workloads rewrite their markdown after every row, so a run stopped by its
# timeout still leaves the rows it finished.
cd "$repo"
status=0
for workload in render gpu_eval; do
    if [[ $workload == render ]]; then limit=${RENDER_TIMEOUT:-100}; else limit=${EVAL_TIMEOUT:-170}; fi
    echo "== bench: $workload (at most $limit s)"
    timeout "$limit" "$venv/bin/curvepatch" bench --only "$workload" \
        --markdown "${out%.md}.$workload.md" --json "${out%.md}.$workload.json" || status=$?
done
# The viewer goal's scale (1,024 patches, 100,000 strands): frame and host times of the viewer's
# pipelines over EGL (offscreen, same draws as the window).
echo "== host_frame_cost (at most ${FRAME_TIMEOUT:-120} s)"
timeout "${FRAME_TIMEOUT:-120}" "$venv/bin/python" -m curvepatch.benchmarks.host_frame_cost --frames 10 \
    > "${out%.md}.frames.md" || status=$?
cat "${out%.md}.render.md" "${out%.md}.gpu_eval.md" "${out%.md}.frames.md" > "$out" 2>/dev/null || true
echo "== wrote $out (and per-workload .md/.json beside it); exit status $status"
exit $status
