"""Showing a finished recording in the rerun viewer without putting the run at risk.

The viewer is started only after every result file is written, on the finished ``.rrd``; a viewer
that cannot start (no display, no executable) is a :class:`ViewerWarning`, never a lost run. With no
display the rerun viewer ends within ~0.1 s (measured, rerun-sdk 0.46), so waiting ``wait`` seconds
for it to end tells a failed start from a running viewer.
"""
from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path


class ViewerWarning(RuntimeWarning):
    """The rerun viewer did not start or a live stream to it failed; the result files are complete."""


def viewer_command(path: str | Path) -> list[str]:
    """The command that opens ``path`` in the viewer of the installed rerun-sdk wheel (same version
    as the SDK that wrote it). Not ``python -m rerun_cli``: that drops the viewer's exit code."""
    return [sys.executable, "-c", "import sys; from rerun_cli.__main__ import main; sys.exit(main())", str(path)]


def open_viewer(path: str | Path, wait: float = 2.0) -> str | None:
    """Start the rerun viewer on the recording ``path``, detached from this process.

    Returns ``None`` when the viewer is running (or handed the file to a running viewer and ended
    with code 0) after ``wait`` [s], else why it did not start (its last error line)."""
    with tempfile.TemporaryFile() as err:
        try:
            proc = subprocess.Popen(viewer_command(path), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                    stderr=err, start_new_session=True)
        except OSError as exc:
            return f"could not run the viewer: {exc}"
        try:
            code = proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            return None
        if code == 0:
            return None
        err.seek(0)
        lines = [ln.strip() for ln in err.read().decode(errors="replace").splitlines() if ln.strip()]
        errors = [ln for ln in lines if "error" in ln.lower()]
        return re.sub(r"^.*\.rs:\d+: ", "", (errors or lines or [f"exit code {code}"])[-1])   # drop the Rust source path
