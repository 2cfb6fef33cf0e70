"""OpenGL 4.3 core contexts for headless and windowed use, and the driver limits that matter.

Three ways to get a context on Linux:

* ``"egl"``    -- a standalone EGL context (headless; the primary path).
* ``"osmesa"`` -- Mesa's off-screen renderer (``libOSMesa``): a core-profile
  context made with ``OSMesaCreateContextAttribs`` and current on a small
  client-memory buffer; moderngl attaches through a loader that resolves GL
  functions with ``OSMesaGetProcAddress``. Mesa 25.1 removed OSMesa, so it is
  only a fallback.
* ``"window"`` -- a hidden GLFW window (needs an X display; under CI an Xvfb).

``create_context("auto")`` tries them in that order and, if none gives
GL >= 4.3 core, raises one :class:`ContextError` listing every attempt, why it
failed and which Debian packages provide it. The environment variable
``CURVEPATCH_BACKEND`` (``egl``, ``osmesa``, ``window`` or ``auto``) replaces
the default ``"auto"``; an explicit ``backend=`` argument wins over it.

Draw calls in a standalone context need a bound framebuffer (there is no
default one): bind ``ctx.simple_framebuffer((2, 2))`` before capture draws.
Creating a context makes it current. When one process holds several
contexts, call :func:`make_current` before using one. Avoid ``with ctx:``:
leaving the block makes *no* context current (for a standalone EGL context),
so every later GL call fails. The window backend first releases any current
EGL context (Mesa aborts on ``glXMakeCurrent`` while one is current).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import weakref
from dataclasses import dataclass
from typing import Callable

import moderngl

#: Backends tried by ``"auto"``, in order.
BACKENDS: tuple[str, ...] = ("egl", "osmesa", "window")

#: Environment variable that replaces the default ``backend="auto"``.
BACKEND_ENV = "CURVEPATCH_BACKEND"

#: Minimum GL version (moderngl version code): compute, storage buffers, tessellation.
REQUIRED_GL = 430

#: Debian packages that provide each backend's libraries.
PACKAGES: dict[str, str] = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "libosmesa6",
    "window": "libgl1 libglx-mesa0 libgl1-mesa-dri, and an X display (xvfb for headless use)",
}


class ContextError(RuntimeError):
    """No OpenGL >= 4.3 core context could be created; the message lists every attempt."""


# -- EGL --------------------------------------------------------------------------------
def _create_egl() -> moderngl.Context:
    return moderngl.create_standalone_context(backend="egl", require=REQUIRED_GL)


# -- loader-based contexts (OSMesa, GLFW) -----------------------------------------------------
class _Loader:
    """What ``moderngl.init_context`` needs: GL entry points, make-current, release."""

    def __init__(self, get_proc: Callable[[str], int], make_current: Callable[[], None], release: Callable[[], None]):
        self._get_proc = get_proc
        self._make_current = make_current
        self._release = release

    def load_opengl_function(self, name: str) -> int:
        return self._get_proc(name) or 0

    def __enter__(self) -> None:
        self._make_current()

    def __exit__(self, *exc) -> None:
        return None

    def release(self) -> None:
        self._release()


def _attach(loader: _Loader) -> moderngl.Context:
    """moderngl context on the current (already made current) foreign GL context.

    ``moderngl.init_context`` also makes the new context moderngl's process-wide
    default, which ``moderngl.create_context()`` would then hand out instead of
    detecting a window's context; the previous default is restored.
    """
    store = getattr(moderngl, "_store", None)
    previous = getattr(store, "default_context", None)
    moderngl.init_context(loader)
    ctx = moderngl.get_context()
    if store is not None:
        store.default_context = previous
    if ctx.version_code < REQUIRED_GL:
        version = ctx.info.get("GL_VERSION", ctx.version_code)
        ctx.release()
        raise RuntimeError(f"got OpenGL {version}, need >= 4.3 core")
    return ctx


# OSMesa constants (GL/osmesa.h).
_OSMESA_FORMAT = 0x22
_OSMESA_RGBA = 0x1908
_OSMESA_DEPTH_BITS = 0x30
_OSMESA_STENCIL_BITS = 0x31
_OSMESA_PROFILE = 0x33
_OSMESA_CORE_PROFILE = 0x34
_OSMESA_CONTEXT_MAJOR_VERSION = 0x36
_OSMESA_CONTEXT_MINOR_VERSION = 0x37
_GL_UNSIGNED_BYTE = 0x1401
#: The OSMesa colour buffer: rendering goes to framebuffer objects, so 1x1 is enough.
_OSMESA_BUFFER_SIZE = 1


def _load_osmesa() -> ctypes.CDLL:
    names = [n for n in ("libOSMesa.so.8", "libOSMesa.so.6", ctypes.util.find_library("OSMesa")) if n]
    errors = []
    for name in names:
        try:
            return ctypes.CDLL(name)
        except OSError as exc:
            errors.append(str(exc))
    raise RuntimeError("libOSMesa not found (" + "; ".join(errors) + ")")


def _create_osmesa() -> moderngl.Context:
    lib = _load_osmesa()
    lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
    lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
    lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
    lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
    lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
    lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
    lib.OSMesaDestroyContext.restype = None
    lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
    attributes = [
        _OSMESA_FORMAT, _OSMESA_RGBA,
        _OSMESA_DEPTH_BITS, 24,
        _OSMESA_STENCIL_BITS, 8,
        _OSMESA_PROFILE, _OSMESA_CORE_PROFILE,
        _OSMESA_CONTEXT_MAJOR_VERSION, 4,
        _OSMESA_CONTEXT_MINOR_VERSION, 5,
        0,
    ]  # fmt: skip
    handle = lib.OSMesaCreateContextAttribs((ctypes.c_int * len(attributes))(*attributes), None)
    if not handle:
        raise RuntimeError("OSMesaCreateContextAttribs returned NULL (no 4.5 core profile from this libOSMesa)")
    buffer = (ctypes.c_ubyte * (4 * _OSMESA_BUFFER_SIZE * _OSMESA_BUFFER_SIZE))()

    def make_current() -> None:
        if not lib.OSMesaMakeCurrent(handle, buffer, _GL_UNSIGNED_BYTE, _OSMESA_BUFFER_SIZE, _OSMESA_BUFFER_SIZE):
            raise RuntimeError("OSMesaMakeCurrent failed")

    try:
        make_current()
    except RuntimeError:
        lib.OSMesaDestroyContext(handle)
        raise
    # The closures keep ``lib`` and ``buffer`` alive as long as the context.
    loader = _Loader(
        lambda name: lib.OSMesaGetProcAddress(name.encode()),
        make_current,
        lambda: lib.OSMesaDestroyContext(handle),
    )
    return _attach(loader)


@functools.lru_cache(maxsize=1)
def _egl_library():
    """libEGL, looked up once (``find_library`` runs ``ldconfig`` in a subprocess), or None."""
    name = ctypes.util.find_library("EGL")
    if name is None:
        return None
    try:
        return ctypes.CDLL(name)
    except OSError:
        return None


def _release_current_egl() -> None:
    """Make no EGL context current on this thread.

    Mesa refuses ``glXMakeCurrent`` (X error BadAccess, which aborts the
    process) while an EGL context is current in the same thread, so a GLFW
    window's context can only be made current after this.
    """
    egl = _egl_library()
    if egl is None:
        return
    egl.eglGetCurrentContext.restype = ctypes.c_void_p
    egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    if egl.eglGetCurrentContext():
        egl.eglMakeCurrent(egl.eglGetCurrentDisplay(), None, None, None)


def _create_window() -> moderngl.Context:
    import glfw

    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise RuntimeError("no display: DISPLAY is not set (run under Xvfb, e.g. xvfb-run)")
    messages: list[str] = []
    previous_callback = glfw.set_error_callback(lambda code, text: messages.append(f"GLFW {code:#x}: {text!r}"))
    try:
        if not glfw.init():
            raise RuntimeError("glfw.init() failed: " + "; ".join(messages))
        glfw.default_window_hints()
        glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, glfw.TRUE)
        _release_current_egl()  # GLFW makes the new context current while creating it
        window = glfw.create_window(16, 16, "curvepatch", None, None)
        glfw.default_window_hints()
        if not window:
            raise RuntimeError("glfw.create_window failed: " + ("; ".join(messages) or "no 4.3 core context"))
    finally:
        glfw.set_error_callback(previous_callback)
    def make_current() -> None:
        _release_current_egl()
        glfw.make_context_current(window)

    make_current()
    loader = _Loader(lambda name: glfw.get_proc_address(name), make_current, lambda: glfw.destroy_window(window))
    try:
        return _attach(loader)
    except Exception:
        glfw.destroy_window(window)
        raise


_CREATORS: dict[str, Callable[[], moderngl.Context]] = {
    "egl": _create_egl,
    "osmesa": _create_osmesa,
    "window": _create_window,
}

#: Backend that made each context (for :func:`gl_info`).
_BACKEND_OF: "weakref.WeakKeyDictionary[moderngl.Context, str]" = weakref.WeakKeyDictionary()


def _choose_backend(backend: str | None) -> str:
    choice = backend
    source = "backend"
    if choice is None or choice == "auto":
        env = os.environ.get(BACKEND_ENV, "").strip()
        if env:
            choice, source = env.lower(), BACKEND_ENV
        else:
            choice = "auto"
    if choice != "auto" and choice not in _CREATORS:
        raise ContextError(
            f"{source}: unknown backend {choice!r}; choose one of 'auto', " + ", ".join(repr(b) for b in BACKENDS)
        )
    return choice


def create_context(backend: str = "auto") -> moderngl.Context:
    """A moderngl context with OpenGL >= 4.3 core.

    ``backend``: ``"auto"`` (EGL, then OSMesa, then a hidden GLFW window),
    ``"egl"``, ``"osmesa"`` or ``"window"``. With ``"auto"`` the environment
    variable ``CURVEPATCH_BACKEND`` may name the backend instead. Raises
    :class:`ContextError` listing each attempt, its failure and the Debian
    packages to install.
    """
    choice = _choose_backend(backend)
    order = BACKENDS if choice == "auto" else (choice,)
    failures = []
    for name in order:
        try:
            ctx = _CREATORS[name]()
        except Exception as exc:  # each backend fails in its own way (OSError, moderngl.Error, ...)
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            failures.append(f"  {name}: {reason} (Debian packages: {PACKAGES[name]})")
            continue
        _BACKEND_OF[ctx] = name
        return ctx
    # The first line names every backend tried, so that a one-line report of the error is complete.
    raise ContextError(
        f"no OpenGL >= 4.3 core context available; tried: {', '.join(order)}\n" + "\n".join(failures) + "\n"
        f"Install the packages of one backend, or set {BACKEND_ENV} to a backend that works here."
    )


def make_current(ctx: moderngl.Context) -> None:
    """Make ``ctx`` the current GL context of this thread (and leave it current)."""
    if _BACKEND_OF.get(ctx) == "egl":
        # EGL skips eglMakeCurrent for the context it believes is current, even after another
        # library (OSMesa, GLX) has made its own context current: release it so the switch happens.
        _release_current_egl()
    ctx.mglo.__enter__()


# -- limits -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class GLInfo:
    """Driver identity and the limits the evaluators and pipelines depend on."""

    backend: str
    vendor: str
    renderer: str
    version: str
    version_code: int
    max_tess_gen_level: int
    max_patch_vertices: int
    max_work_group_size: tuple[int, int, int]
    max_work_group_invocations: int
    max_work_group_count: tuple[int, int, int]
    max_shader_storage_block_size: int
    max_shader_storage_bindings: int
    max_tess_evaluation_storage_blocks: int
    max_renderbuffer_size: int
    fp64: bool

    @property
    def is_software(self) -> bool:
        """True on Mesa's software rasterizers (llvmpipe, softpipe)."""
        name = self.renderer.lower()
        return "llvmpipe" in name or "softpipe" in name

    def as_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.__dataclass_fields__} | {"is_software": self.is_software}


# moderngl does not report the tessellation limits; a compute shader reads
# them from GLSL's built-in constants instead (the same values by definition).
_LIMITS_SHADER = """#version 430
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Limits { int limits[]; };
void main() {
    limits[0] = gl_MaxTessGenLevel;
    limits[1] = gl_MaxPatchVertices;
}
"""

_FP64_SHADER = """#version 430
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Values { double values[]; };
void main() { values[0] = values[0] * 3.0LF + 1.0LF; }
"""

_INFO_CACHE: "weakref.WeakKeyDictionary[moderngl.Context, GLInfo]" = weakref.WeakKeyDictionary()


def _probe_fp64(ctx: moderngl.Context) -> bool:
    """Compile and run one double-precision compute shader: fp64 works iff it gives exact doubles."""
    import numpy as np

    try:
        shader = ctx.compute_shader(_FP64_SHADER)
    except moderngl.Error:
        return False
    value = 1.0 / 3.0
    buffer = ctx.buffer(np.array([value], dtype=np.float64).tobytes())
    try:
        buffer.bind_to_storage_buffer(0)
        shader.run(1)
        ctx.memory_barrier()
        result = float(np.frombuffer(buffer.read(), dtype=np.float64)[0])
    finally:
        buffer.release()
        shader.release()
    return result == value * 3.0 + 1.0


def gl_info(ctx: moderngl.Context) -> GLInfo:
    """Vendor, renderer, version and limits of ``ctx`` (cached per context)."""
    cached = _INFO_CACHE.get(ctx)
    if cached is not None:
        return cached
    import numpy as np

    info = ctx.info
    shader = ctx.compute_shader(_LIMITS_SHADER)
    buffer = ctx.buffer(reserve=8)
    try:
        buffer.bind_to_storage_buffer(0)
        shader.run(1)
        ctx.memory_barrier()
        max_level, max_patch = (int(x) for x in np.frombuffer(buffer.read(), dtype=np.int32))
    finally:
        buffer.release()
        shader.release()
    result = GLInfo(
        backend=_BACKEND_OF.get(ctx, "external"),
        vendor=str(info["GL_VENDOR"]),
        renderer=str(info["GL_RENDERER"]),
        version=str(info["GL_VERSION"]),
        version_code=int(ctx.version_code),
        max_tess_gen_level=max_level,
        max_patch_vertices=max_patch,
        max_work_group_size=tuple(int(x) for x in info["GL_MAX_COMPUTE_WORK_GROUP_SIZE"]),
        max_work_group_invocations=int(info["GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS"]),
        max_work_group_count=tuple(int(x) for x in info["GL_MAX_COMPUTE_WORK_GROUP_COUNT"]),
        max_shader_storage_block_size=int(info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"]),
        max_shader_storage_bindings=int(info["GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS"]),
        max_tess_evaluation_storage_blocks=int(info["GL_MAX_TESS_EVALUATION_SHADER_STORAGE_BLOCKS"]),
        max_renderbuffer_size=int(info["GL_MAX_RENDERBUFFER_SIZE"]),
        fp64=_probe_fp64(ctx),
    )
    _INFO_CACHE[ctx] = result
    return result
