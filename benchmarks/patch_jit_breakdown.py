"""What the first-use JIT time of the patch kernel is spent on (docs/gpu.md, "Compile time").

Run: ``MESA_SHADER_CACHE_DISABLE=true .venv/bin/python -m curvepatch.benchmarks.patch_jit_breakdown [--shader-root DIR]``

Compiles ``compute/patches.comp`` (float32, the general 8-point tables) and
draws nothing: one dispatch of zero samples makes llvmpipe JIT it. Then the
same kernel with one library function at a time replaced by a stub (its body
becomes ``return`` of zeros), in a temporary copy of the shader tree, so the
difference is what that function costs the JIT. ``--shader-root`` measures
another tree (e.g. an older commit's, ``git archive REV shaders | tar -x -C
/tmp/rev``); the stubbed names exist in every version. Each row is the CPU
time of a fresh process (one compile each, so the driver's in-process state
does not carry over), best of ``--runs``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: (label, functions stubbed)
ABLATIONS = (
    ("whole kernel", ()),
    ("without limit_normal", ("limit_normal",)),
    ("without project_patch_table", ("project_patch_table",)),
    ("without both", ("limit_normal", "project_patch_table")),
)

_CHILD = """
import sys, time
import numpy as np
from curvepatch import shaders
from pathlib import Path
shaders.SHADER_ROOT = Path(sys.argv[1])
from curvepatch.renderer.gpu.context import create_context
ctx = create_context("egl")
start = time.process_time()
shader = shaders.compile_compute(ctx, "compute/patches.comp", {"CURVEPATCH_BASIS_POINTS": 8})
buffers = [ctx.buffer(np.zeros(64, np.float32).tobytes()) for _ in range(5)]
for binding, buffer in enumerate(buffers):
    buffer.bind_to_storage_buffer(binding)
shader["u_sample_count"].value = 0
shader.run(1)
ctx.finish()
print(time.process_time() - start)
"""

_DEFAULT_RETURN = {"void": "return;", "real": "return real(0);", "realvec3": "return realvec3(0);",
                   "realvec4": "return realvec4(0);"}


def stub(text: str, name: str) -> str:
    """``text`` with the body of GLSL function ``name`` replaced by a default return."""
    match = re.search(rf"^(\w+)\s+{name}\s*\([^)]*\)\s*\{{", text, flags=re.MULTILINE)
    if match is None:
        raise ValueError(f"function {name} not found")
    depth, end = 1, match.end()
    while depth:
        depth += {"{": 1, "}": -1}.get(text[end], 0)
        end += 1
    return text[: match.end()] + "\n    " + _DEFAULT_RETURN[match.group(1)] + "\n}" + text[end:]


def measure(root: Path, runs: int) -> float:
    times = []
    for _ in range(runs):
        result = subprocess.run([sys.executable, "-c", _CHILD, str(root)], capture_output=True, text=True, check=True,
                                env={**os.environ, "MESA_SHADER_CACHE_DISABLE": "true"})
        times.append(float(result.stdout.strip().splitlines()[-1]))
    return min(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shader-root", type=Path, default=Path(__file__).resolve().parents[1] / "shaders")
    parser.add_argument("--runs", type=int, default=4)
    args = parser.parse_args(argv)
    print(f"compute/patches.comp float32, 8-point tables, from {args.shader_root}: JIT CPU seconds")
    with tempfile.TemporaryDirectory() as scratch:
        for label, names in ABLATIONS:
            tree = Path(scratch) / label.replace(" ", "_")
            shutil.copytree(args.shader_root, tree, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
            for name in names:
                for path in tree.rglob("*.glsl"):
                    text = path.read_text()
                    if re.search(rf"^\w+\s+{name}\s*\(", text, flags=re.MULTILINE):
                        path.write_text(stub(text, name))
            print(f"   {label:30s} {measure(tree, args.runs):5.2f}")


if __name__ == "__main__":
    main()
