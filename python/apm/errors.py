"""The exceptions of the Python API (docs/PYTHON.md)."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene the loader refused: the message is the command line's ``error:`` line.

    ``file`` is the scene file (``<dict>`` for a dict, ``--set`` problems name the
    override), ``line`` and ``column`` count from 1 and are 0 where unknown, ``message``
    is the text after the location.
    """

    def __init__(self, text: str, file: str = "", line: int = 0, column: int = 0,
                 message: str = ""):
        super().__init__(text)
        self.file, self.line, self.column = file, line, column
        self.message = message or text
