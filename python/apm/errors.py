"""The exceptions of the Python API (docs/PYTHON.md)."""

from __future__ import annotations

import re

# The loader's located messages: "FILE:LINE:COLUMN: MESSAGE", "FILE:LINE: MESSAGE" (a
# mesh file's line) or "FILE: MESSAGE"; an override's: "--set KEY=VALUE: MESSAGE".
_LOCATED = re.compile(r"(?P<file>.+?):(?P<line>\d+)(?::(?P<column>\d+))?: (?P<message>.*)",
                      re.DOTALL)
_FILE_ONLY = re.compile(r"(?P<file>[^:]+): (?P<message>.*)", re.DOTALL)


class SceneError(ValueError):
    """A scene the loader refused: the message is the command line's ``error:`` line.

    ``file`` is the scene file (``<dict>`` for a dict; ``""`` for a ``--set``-style
    override, whose message names it), ``line`` and ``column`` count from 1 and are 0
    where unknown, ``message`` is the text after the location.
    """

    def __init__(self, text: str, file: str = "", line: int = 0, column: int = 0,
                 message: str = ""):
        super().__init__(text)
        self.file, self.line, self.column = file, line, column
        self.message = message or text

    @classmethod
    def from_message(cls, text: str) -> SceneError:
        """The error of one of the engine's scene messages, its location taken apart."""
        if text.startswith("--set "):
            return cls(text)
        if m := _LOCATED.fullmatch(text):
            return cls(text, m["file"], int(m["line"]), int(m["column"] or 0),
                       m["message"])
        if m := _FILE_ONLY.fullmatch(text):
            return cls(text, m["file"], message=m["message"])
        return cls(text)
