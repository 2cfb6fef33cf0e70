"""Setting a GL program's uniforms from Python values, shared by the evaluators and the render pipelines."""

from __future__ import annotations

import moderngl
import numpy as np


def mat4(m: np.ndarray) -> bytes:
    """A numpy 4x4 (row-major maths) as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32).tobytes()


def set_uniforms(program: moderngl.Program, values: dict) -> None:
    """Set the uniforms ``program`` uses: ``bytes`` values are written raw (matrices, arrays), others
    assigned; names the program lacks (or the linker optimized away) are skipped."""
    for name, value in values.items():
        uniform = program.get(name, None)  # a dict lookup (``name in program`` scans every member)
        if uniform is None:
            continue
        if isinstance(value, (bytes, bytearray)):
            uniform.write(value)
        else:
            uniform.value = value
