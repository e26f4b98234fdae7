"""Running the `lumitree` executable from Blender without blocking its UI (bpy-free).

A Pipeline runs reconstruct -> export -> render (test views) -> compare, one subprocess at a
time. `poll()` never blocks: a reader thread collects stderr, where lumitree prints progress as
"<label> <done>/<total>" lines, and the caller (a modal operator's timer) asks for the state.
"""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import threading
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

_PROGRESS = re.compile(r"^(.*?)\s+(\d+)/(\d+)\s*$")


class PipelineError(Exception):
    """One line for the user's report."""


def resolve_executable(path: str) -> str:
    """An absolute path to a runnable lumitree, or PipelineError saying where to set it."""
    found = shutil.which(path) if os.sep not in path else (path if os.path.isfile(path) else None)
    if not found or not os.access(found, os.X_OK):
        raise PipelineError(f"lumitree executable not found or not executable: '{path}' "
                            "(build it with tools/setup; set it in Preferences > Add-ons > "
                            "lumitree)")
    return os.path.abspath(found)


@dataclass
class Outputs:
    folder: str

    @property
    def model(self) -> str:
        return os.path.join(self.folder, "model.lumitree")

    @property
    def ply(self) -> str:
        return os.path.join(self.folder, "model.ply")

    @property
    def renders(self) -> str:
        return os.path.join(self.folder, "render")

    @property
    def metrics(self) -> str:
        return os.path.join(self.folder, "metrics.json")


def steps(exe: str, dataset: str, out: Outputs, method: str,
          extra: Sequence[str] = ()) -> List[Tuple[str, List[str]]]:
    return [
        ("reconstruct", [exe, "reconstruct", dataset, "-o", out.model, "--method", method, *extra]),
        ("export", [exe, "export", out.model, "-o", out.ply]),
        ("render", [exe, "render", out.model, "--dataset", dataset, "--split", "test",
                    "-o", out.renders]),
        ("compare", [exe, "compare", out.renders, "--dataset", dataset, "--json", out.metrics]),
    ]


class Pipeline:
    def __init__(self, commands: List[Tuple[str, List[str]]]):
        self._commands = list(commands)
        self._index = -1
        self._proc: Optional[subprocess.Popen] = None
        self._lines: "queue.Queue[str]" = queue.Queue()
        self._tail: List[str] = []
        self.message = "starting"
        self.fraction = 0.0
        self.error: Optional[str] = None
        self.done = False

    def _start_next(self) -> None:
        self._index += 1
        if self._index >= len(self._commands):
            self.done = True
            self.fraction = 1.0
            self.message = "done"
            return
        label, argv = self._commands[self._index]
        self.message = label
        self._tail = []
        try:
            self._proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                          text=True, errors="replace")
        except OSError as e:
            self.error = f"{label}: cannot start {argv[0]}: {e.strerror}"
            return
        threading.Thread(target=self._read, args=(self._proc.stderr,), daemon=True).start()

    def _read(self, stream) -> None:
        for line in stream:
            self._lines.put(line.rstrip("\n"))
        stream.close()

    def poll(self) -> bool:
        """Advances the state; True while work remains (and no error)."""
        if self.done or self.error:
            return False
        if self._proc is None:
            self._start_next()
            return not (self.done or self.error)
        while True:
            try:
                line = self._lines.get_nowait()
            except queue.Empty:
                break
            self._tail = (self._tail + [line])[-20:]
            m = _PROGRESS.match(line)
            label = self._commands[self._index][0]
            if m and int(m.group(3)) > 0:
                inner = int(m.group(2)) / int(m.group(3))
                self.fraction = (self._index + inner) / len(self._commands)
                self.message = f"{label}: {m.group(1)} {m.group(2)}/{m.group(3)}"
        code = self._proc.poll()
        if code is None:
            return True
        self._proc.wait()
        # Drain what the reader thread still holds, for the error message.
        while not self._lines.empty():
            self._tail = (self._tail + [self._lines.get_nowait()])[-20:]
        if code != 0:
            label = self._commands[self._index][0]
            detail = next((line for line in reversed(self._tail) if line.strip()),
                          f"exit code {code}")
            self.error = f"lumitree {label} failed: {detail.strip()}"
            return False
        self._proc = None
        self.fraction = (self._index + 1) / len(self._commands)
        return self.poll()

    def cancel(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
        self.error = self.error or "cancelled"

    def run_to_end(self, on_progress=None) -> None:
        """Blocking, for headless use: raises PipelineError on failure."""
        import time
        while self.poll():
            if on_progress:
                on_progress(self.fraction, self.message)
            time.sleep(0.02)
        if self.error:
            raise PipelineError(self.error)
