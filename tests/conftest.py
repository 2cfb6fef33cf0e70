"""Fixtures shared by the whole suite: a private X server and a headless GL context.

``xvfb_display`` starts one ``Xvfb`` per test session on a display number the
server picks itself (``-displayfd``, so parallel sessions never collide), points
``DISPLAY`` at it for the session, and stops it afterwards. Only tests start X
servers; library code never does.

``gl_context`` is one EGL context (GL 4.3 core, Mesa llvmpipe here) shared by
the GPU tests of a session.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import sys
import time

import pytest

#: Screen of the test X server.
XVFB_SCREEN = "1280x1024x24"
#: Seconds to wait for Xvfb to report its display number.
XVFB_START_TIMEOUT = 20.0


def _read_display_number(fd: int, log_path) -> str:
    """The display number Xvfb writes to ``fd`` once it accepts connections.

    Xvfb writes the number and the newline separately and treats a failed
    write as fatal, so the pipe stays open until the newline has arrived.
    """
    deadline = time.monotonic() + XVFB_START_TIMEOUT
    data = b""
    while not data.endswith(b"\n"):
        ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(fd, 64) if ready else b""
        if not chunk:
            break
        data += chunk
    text = data.decode().strip()
    if not text.isdigit():
        log = log_path.read_text(errors="replace").strip()
        raise RuntimeError(f"Xvfb did not report a display within {XVFB_START_TIMEOUT} s: {log or 'no output'}")
    return text


@pytest.fixture(scope="session")
def xvfb_display(tmp_path_factory):
    """``":N"`` of a private Xvfb (``DISPLAY`` is set to it for the session).

    The server's messages go to a log file in the session's temporary
    directory (quoted in the error if it fails to start).
    """
    executable = shutil.which("Xvfb")
    if executable is None:
        raise RuntimeError("Xvfb is not installed (Debian package: xvfb); window tests need it")
    log_path = tmp_path_factory.mktemp("xvfb") / "xvfb.log"
    read_fd, write_fd = os.pipe()
    with open(log_path, "wb") as log:
        process = subprocess.Popen(
            [executable, "-displayfd", str(write_fd), "-screen", "0", XVFB_SCREEN, "-nolisten", "tcp"],
            pass_fds=(write_fd,),
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    os.close(write_fd)
    try:
        display = ":" + _read_display_number(read_fd, log_path)
    except Exception:
        process.kill()
        process.wait()
        raise
    finally:
        os.close(read_fd)
    previous = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = display
    try:
        yield display
    finally:
        # A GLFW still connected to the server would abort the process
        # (Xlib's fatal I/O error) when the server goes away: close it first.
        glfw = sys.modules.get("glfw")
        if glfw is not None:
            glfw.terminate()
        if previous is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = previous
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture(scope="session")
def _session_gl_context():
    from curvepatch.renderer.gpu.context import create_context

    ctx = create_context("egl")
    yield ctx
    ctx.release()


@pytest.fixture()
def gl_context(_session_gl_context):
    """The session's headless EGL context, made current for this test.

    (A test that creates another context, e.g. a window, takes the
    current-context slot; the next test gets this one back.)
    """
    from curvepatch.renderer.gpu.context import make_current

    make_current(_session_gl_context)
    return _session_gl_context
