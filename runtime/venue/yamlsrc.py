"""YAML text -> plain data plus the 1-based line of every key and list item.

One parse with PyYAML's safe loader (libyaml's when available): the document is composed into a node tree (which carries
marks), the tree's lines are collected iteratively (no recursion, aliases visited once) and the
same tree is constructed into plain Python data exactly as ``yaml.safe_load`` would. Every failure
becomes a :class:`~runtime.errors.Problem`; nothing else escapes.
"""

from __future__ import annotations

from typing import Any

import yaml

from runtime.errors import Problem

__all__ = ["MAX_BYTES", "KeyPath", "parse_yaml"]

MAX_BYTES = 5_000_000  # [bytes] larger venue files are refused
MAX_DEPTH = 40  # nesting levels whose lines are recorded (a venue needs 5)
#: libyaml's safe loader when PyYAML was built with it (same results and marks, ~10x faster)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

#: a key path: ("nodes", 3, "x")
KeyPath = tuple[Any, ...]


def _problem(file: str, line: int | None, message: str, code: str) -> Problem:
    return Problem("error", file, line, "(file)", message, code)


def parse_yaml(data: bytes, file: str) -> tuple[Any, dict[KeyPath, int], list[Problem]]:
    """Parse ``data`` (the file's bytes).

    Returns:
        (document, lines, problems): ``document`` is None when the text could not be parsed;
        ``lines`` maps key paths (tuples of keys and list indices) to 1-based lines.
    """
    if len(data) > MAX_BYTES:
        return None, {}, [_problem(file, None, f"the file is {len(data)} bytes, more than the "
                                   f"{MAX_BYTES} a venue may have; split it or remove unused data",
                                   "file-too-large")]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        return None, {}, [_problem(file, line, "the file is not UTF-8 text (is it a venue.yaml?); "
                                   "save it as UTF-8", "not-text")]
    try:
        loader = _LOADER(text)
    except yaml.reader.ReaderError as exc:
        line = text[: exc.position].count("\n") + 1
        return None, {}, [_problem(file, line, f"character {_char(exc.character)} is not allowed in a YAML "
                                   "file; remove it (is this file binary?)", "not-text")]
    try:
        root = loader.get_single_node()
        doc = loader.construct_document(root) if root is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = " ".join(str(x) for x in (exc.context, exc.problem) if x)
        if exc.context_mark is not None and exc.problem_mark is not None and exc.context_mark.line != mark.line:
            what += f" (in the part that starts at line {exc.context_mark.line + 1})"
        return None, {}, [_problem(file, line, f"bad YAML: {what}; fix the syntax at or just before "
                                   "this line", "yaml-syntax")]
    except yaml.reader.ReaderError as exc:
        line = text[: exc.position].count("\n") + 1
        return None, {}, [_problem(file, line, f"character {_char(exc.character)} is not allowed in a YAML "
                                   "file; remove it", "not-text")]
    except yaml.YAMLError as exc:
        return None, {}, [_problem(file, None, f"bad YAML: {exc}", "yaml-syntax")]
    except RecursionError:
        return None, {}, [_problem(file, None, "the YAML is nested too deeply; a venue needs only "
                                   "a few levels", "yaml-too-deep")]
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. an impossible !!timestamp
        return None, {}, [_problem(file, None, f"bad YAML value: {exc}", "yaml-syntax")]
    finally:
        loader.dispose()
    if root is None:
        return doc, {}, []
    lines, duplicates = _line_map(root, file)
    if duplicates:
        return None, {}, duplicates
    return doc, lines, []


def _char(character: object) -> str:
    code = character if isinstance(character, int) else ord(str(character)[:1] or "\0")
    return f"U+{code:04X}"


def _line_map(root: yaml.Node, file: str) -> tuple[dict[KeyPath, int], list[Problem]]:
    """Lines of every key path, and a problem for every key that a mapping repeats.

    YAML says a mapping's keys are unique, but PyYAML lets the last one win silently: a second
    ``pois:`` list would replace the first. Each repeated key is an error naming both lines.
    """
    lines: dict[KeyPath, int] = {}
    duplicates: list[Problem] = []
    seen: set[int] = set()
    stack: list[tuple[KeyPath, yaml.Node]] = [((), root)]
    while stack:
        path, node = stack.pop()
        lines.setdefault(path, node.start_mark.line + 1)
        if id(node) in seen or len(path) >= MAX_DEPTH:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first: dict[tuple[str, str], int] = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    line = key.start_mark.line + 1
                    ident = (key.tag, key.value)
                    if ident in first:
                        duplicates.append(_duplicate(file, path, key.value, first[ident], line))
                    elif key.tag != "tag:yaml.org,2002:merge":
                        first[ident] = line
                    sub = (*path, key.value)
                    lines.setdefault(sub, line)
                    stack.append((sub, value))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(((*path, i), item) for i, item in enumerate(node.value))
    duplicates.sort(key=lambda p: p.line or 0)
    return lines, duplicates


def _duplicate(file: str, path: KeyPath, key: str, first_line: int, line: int) -> Problem:
    where = ".".join(str(p) for p in (*path, key))
    shown = key if len(key) <= 60 else key[:60] + "..."
    return Problem("error", file, line, where, f"key {shown!r} is given twice in the same mapping, at line "
                   f"{first_line} and at line {line}; YAML keeps only one of them: merge the two or remove one",
                   "duplicate-key")
