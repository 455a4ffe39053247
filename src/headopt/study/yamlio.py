"""Safe YAML reading that remembers the line of every key.

Study files are read with :class:`yaml.SafeLoader` only (no object construction). The
composed node tree is walked once more to record, for each field path such as
``("sampler", "n")`` or ``("cases", 0, "drive")``, the 1-based line where it appears,
so validation messages can point at the line a user has to fix.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from headopt.errors import InputError, utf8_error_place

__all__ = ["YamlDocument", "YamlReadError", "load_yaml", "load_yaml_text"]

Path_ = tuple[str | int, ...]


class YamlReadError(InputError):
    """A study file that cannot be read as YAML (not UTF-8 text, or a syntax error).

    Attributes
    ----------
    source : str
        The file.
    line, column : int or None
        1-based place of the error, where known.
    detail : str
        What is wrong, without the place.
    """

    def __init__(self, source: str, line: int | None, column: int | None,
                 detail: str) -> None:
        self.source, self.line, self.column, self.detail = source, line, column, detail
        where = f"line {line}, column {column}: " if line is not None else ""
        super().__init__(f"{source}: {where}{detail}")


class YamlDocument:
    """A parsed YAML document with the line of each field path.

    Attributes
    ----------
    data : Any
        The plain Python data (dicts, lists, str, int, float, bool, None).
    lines : dict
        Field path (tuple of keys and list indices) -> 1-based line number.
    duplicates : list
        ``(path, line)`` of keys given twice in one mapping.
    text : str
        The source text.
    source : str
        Where the text came from (a file path or ``"<string>"``).
    """

    def __init__(self, data: Any, lines: dict[Path_, int], duplicates: list[tuple[Path_, int]],
                 text: str, source: str) -> None:
        self.data = data
        self.lines = lines
        self.duplicates = duplicates
        self.text = text
        self.source = source

    def line_of(self, path: Path_) -> int | None:
        """Line of ``path``, or of its closest recorded parent; None if nothing is known."""
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), None)


def _walk(node: yaml.Node, path: Path_, lines: dict[Path_, int],
          duplicates: list[tuple[Path_, int]]) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            sub = (*path, key)
            if key in seen:
                duplicates.append((sub, key_node.start_mark.line + 1))
            seen.add(key)
            lines.setdefault(sub, key_node.start_mark.line + 1)
            _walk(value_node, sub, lines, duplicates)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            sub = (*path, i)
            lines.setdefault(sub, item.start_mark.line + 1)
            _walk(item, sub, lines, duplicates)


def load_yaml_text(text: str, source: str = "<string>") -> YamlDocument:
    """Parse YAML text safely, recording the line of every field.

    Parameters
    ----------
    text : str
        YAML source.
    source : str
        Name used in error messages.

    Returns
    -------
    YamlDocument

    Raises
    ------
    YamlReadError
        If the text is not valid YAML (with the line and column of the error).
    """
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        line, column = (mark.line + 1, mark.column + 1) if mark is not None else (None, None)
        raise YamlReadError(source, line, column, f"not valid YAML: {problem}") from None
    finally:
        loader.dispose()
    lines: dict[Path_, int] = {}
    duplicates: list[tuple[Path_, int]] = []
    if node is not None:
        lines[()] = node.start_mark.line + 1
        _walk(node, (), lines, duplicates)
    return YamlDocument(data, lines, duplicates, text, source)


def load_yaml(path: str | Path) -> YamlDocument:
    """Read a YAML file safely, recording the line of every field.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    YamlDocument

    Raises
    ------
    YamlReadError
        If the file is not UTF-8 text or not valid YAML (with the line and column).
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlReadError(str(path), *utf8_error_place(data, exc)) from None
    return load_yaml_text(text, str(path))
