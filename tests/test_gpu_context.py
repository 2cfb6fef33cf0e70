"""Context creation on every backend, the aggregated failure message, and gl_info against raw GL.

The OSMesa and window backends run in a child process each: making one of
their contexts current would take the current-context slot from the session's
shared EGL context in this process.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from curvepatch.renderer.gpu import context as context_module
from curvepatch.renderer.gpu.context import BACKEND_ENV, ContextError, create_context, gl_info, make_current

REPO = Path(__file__).resolve().parents[1]

# Child process: create a context (backend from argv, "auto" honours the
# environment), run a compute shader that writes 3*i, report gl_info as JSON.
_CHILD = r"""
import json, sys
import numpy as np
from curvepatch.renderer.gpu.context import create_context, gl_info
ctx = create_context(sys.argv[1])
shader = ctx.compute_shader('''#version 430
layout(local_size_x = 8) in;
layout(std430, binding = 0) buffer Out { float values[]; };
void main() { values[gl_GlobalInvocationID.x] = 3.0 * float(gl_GlobalInvocationID.x); }
''')
buffer = ctx.buffer(np.full(16, np.nan, dtype=np.float32).tobytes())
buffer.bind_to_storage_buffer(0)
shader.run(2)
ctx.memory_barrier()
values = np.frombuffer(buffer.read(), dtype=np.float32).tolist()
print(json.dumps({"info": gl_info(ctx).as_dict(), "values": values}))
ctx.release()
"""


def run_child(backend: str, env_overrides: dict[str, str | None]) -> dict:
    env = dict(os.environ)
    for key, value in env_overrides.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    completed = subprocess.run(
        [sys.executable, "-c", _CHILD, backend], cwd=REPO, env=env, capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr
    return json.loads(completed.stdout.strip().splitlines()[-1])


def check_report(report: dict, backend: str) -> None:
    info = report["info"]
    assert info["backend"] == backend
    assert info["version_code"] >= 430
    assert info["max_tess_gen_level"] >= 64  # GL 4.0 minimum
    assert info["max_patch_vertices"] >= 32
    np.testing.assert_array_equal(report["values"], 3.0 * np.arange(16))


def test_egl_context_runs_compute(gl_context):
    info = gl_info(gl_context)
    assert info.backend == "egl"
    assert gl_context.version_code >= 430
    shader = gl_context.compute_shader(
        "#version 430\nlayout(local_size_x = 4) in;\n"
        "layout(std430, binding = 0) buffer Out { int values[]; };\n"
        "void main() { values[gl_GlobalInvocationID.x] = int(gl_GlobalInvocationID.x) * 7; }\n"
    )
    buffer = gl_context.buffer(np.full(12, -1, dtype=np.int32).tobytes())
    buffer.bind_to_storage_buffer(0)
    shader.run(3)
    gl_context.memory_barrier()
    np.testing.assert_array_equal(np.frombuffer(buffer.read(), dtype=np.int32), 7 * np.arange(12))
    buffer.release()
    shader.release()


def test_osmesa_backend():
    check_report(run_child("osmesa", {BACKEND_ENV: None}), "osmesa")


def test_window_backend_under_xvfb(xvfb_display):
    check_report(run_child("window", {BACKEND_ENV: None, "DISPLAY": xvfb_display}), "window")


def test_window_backend_in_process(xvfb_display):
    ctx = create_context("window")
    try:
        info = gl_info(ctx)
        assert info.backend == "window"
        assert info.version_code >= 430
        framebuffer = ctx.simple_framebuffer((4, 4))
        framebuffer.use()
        framebuffer.clear(0.25, 0.5, 0.75, 1.0)
        pixels = np.frombuffer(framebuffer.read(components=4), dtype=np.uint8).reshape(4, 4, 4)
        np.testing.assert_array_equal(pixels[0, 0], [64, 128, 191, 255])
    finally:
        ctx.release()


def test_environment_overrides_auto():
    assert run_child("auto", {BACKEND_ENV: "osmesa"})["info"]["backend"] == "osmesa"


def test_auto_prefers_egl():
    assert run_child("auto", {BACKEND_ENV: None})["info"]["backend"] == "egl"


def test_unknown_backend_names_the_source(monkeypatch):
    with pytest.raises(ContextError, match="backend: unknown backend 'vulkan'"):
        create_context("vulkan")
    monkeypatch.setenv(BACKEND_ENV, "metal")
    with pytest.raises(ContextError, match=f"{BACKEND_ENV}: unknown backend 'metal'"):
        create_context()


def test_window_without_display_explains(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ContextError) as caught:
        create_context("window")
    message = str(caught.value)
    assert "window: no display" in message
    assert "xvfb" in message


def test_auto_failure_lists_every_attempt(monkeypatch):
    def failing(reason):
        def create():
            raise OSError(reason)

        return create

    monkeypatch.setattr(
        context_module,
        "_CREATORS",
        {"egl": failing("libEGL.so.1: cannot open"), "osmesa": failing("libOSMesa not found"), "window": failing("no display")},
    )
    monkeypatch.delenv(BACKEND_ENV, raising=False)
    with pytest.raises(ContextError) as caught:
        create_context()
    lines = str(caught.value).splitlines()
    attempts = [line.strip() for line in lines if line.startswith("  ")]
    assert [a.split(":")[0] for a in attempts] == ["egl", "osmesa", "window"]
    assert "libEGL.so.1: cannot open" in attempts[0] and "libegl-mesa0" in attempts[0]
    assert "libOSMesa not found" in attempts[1] and "libosmesa6" in attempts[1]
    assert "no display" in attempts[2] and "xvfb" in attempts[2]


def _raw_get_integer(name: int) -> int:
    """glGetIntegerv through libEGL's own entry point (an oracle independent of gl_info)."""
    egl = ctypes.CDLL(ctypes.util.find_library("EGL"))
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    address = egl.eglGetProcAddress(b"glGetIntegerv")
    get_integer = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.POINTER(ctypes.c_int))(address)
    value = ctypes.c_int(-1)
    get_integer(name, ctypes.byref(value))
    return value.value


def test_gl_info_matches_raw_gl(gl_context):
    GL_MAX_TESS_GEN_LEVEL = 0x8E7E
    GL_MAX_PATCH_VERTICES = 0x8E7D
    GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS = 0x90EB
    GL_MAX_RENDERBUFFER_SIZE = 0x84E8
    make_current(gl_context)
    info = gl_info(gl_context)
    assert info.max_tess_gen_level == _raw_get_integer(GL_MAX_TESS_GEN_LEVEL)
    assert info.max_patch_vertices == _raw_get_integer(GL_MAX_PATCH_VERTICES)
    assert info.max_work_group_invocations == _raw_get_integer(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS)
    assert info.max_renderbuffer_size == _raw_get_integer(GL_MAX_RENDERBUFFER_SIZE)
    assert info.fp64  # llvmpipe runs GL_ARB_gpu_shader_fp64
    assert info.is_software == ("llvmpipe" in info.renderer.lower() or "softpipe" in info.renderer.lower())
    assert gl_info(gl_context) is info  # cached
