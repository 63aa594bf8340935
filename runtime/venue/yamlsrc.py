"""YAML text -> plain data plus the 1-based line of every key and list item.

One parse with PyYAML's safe loader (libyaml's when available): the document is composed into a node tree (which carries
marks), the tree's lines are collected iteratively (no recursion, aliases visited once) and the
same tree is constructed into plain Python data exactly as ``yaml.safe_load`` would. Every failure
becomes a :class:`~runtime.errors.Problem`; nothing else escapes.

Speed (a 50 000-tape campus is ~650 000 nodes; the caller pauses the garbage collector, see
:mod:`runtime.gcpause`, which was most of the time): a plain document -- no anchors or aliases, no merge keys, no key given twice, only str/int/float/bool/null
scalars, maps and lists -- is constructed and its lines collected in one walk of the tree, which
frees each node once walked. Anything else is parsed again and built by PyYAML's own constructor,
so the data, the lines and the errors are PyYAML's in every case.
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

_STR, _MAP, _SEQ = "tag:yaml.org,2002:str", "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"
_PLAIN_SCALARS = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:yaml.org,2002:bool",
                  "tag:yaml.org,2002:null")


class _NotPlain(Exception):
    """The document needs PyYAML's general constructor."""


def _problem(file: str, line: int | None, message: str, code: str) -> Problem:
    return Problem("error", file, line, "(file)", message, code)


def parse_yaml(data: bytes, file: str, *, fast: bool = True) -> tuple[Any, dict[KeyPath, int], list[Problem]]:
    """Parse ``data`` (the file's bytes); ``fast=False`` always takes the general path (the
    reference the fast one is tested against).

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
    if fast:
        try:
            holder = [_compose(text)]
            try:
                doc, lines = _plain_document(holder)  # consumes the tree
            except _NotPlain:
                pass
            else:
                return doc, lines, []
        except Exception:  # noqa: BLE001 -- the general path below reports every failure, as PyYAML words it
            pass
        holder = None  # type: ignore[assignment]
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


def _compose(text: str) -> tuple[Any, Any]:
    """(the loader, disposed; the root node or None); raises what PyYAML raises."""
    loader = _LOADER(text)
    try:
        return loader, loader.get_single_node()
    finally:
        loader.dispose()


def _plain_document(holder: list) -> tuple[Any, dict[KeyPath, int]]:
    """The data and lines of a plain document (see the module doc), exactly what
    ``construct_document`` and :func:`_line_map` give; raises :class:`_NotPlain` otherwise.

    ``holder`` is ``[(loader, root)]``; it is emptied and each node's children are dropped once
    walked, so the tree is freed while the data is built (the tree is unusable afterwards).
    """
    loader, root = holder.pop()
    if root is None:
        return None, {}
    constructors = {tag: loader.yaml_constructors[tag] for tag in _PLAIN_SCALARS}
    ScalarNode, MappingNode, SequenceNode = yaml.ScalarNode, yaml.MappingNode, yaml.SequenceNode
    seen: set[int] = set()

    def value_of(node: Any) -> Any:
        """A scalar's value, or an empty container to fill (checked: the node was not met before)."""
        if id(node) in seen:
            raise _NotPlain("an alias")
        seen.add(id(node))
        tag = node.tag
        if type(node) is ScalarNode:
            if tag == _STR:
                return node.value
            build = constructors.get(tag)
            if build is None:
                raise _NotPlain(tag)
            return build(loader, node)
        if type(node) is MappingNode and tag == _MAP:
            return {}
        if type(node) is SequenceNode and tag == _SEQ:
            return []
        raise _NotPlain(tag)

    lines: dict[KeyPath, int] = {}
    doc = value_of(root)
    # the same walk as _line_map (last child first), so the lines come in the same order too
    stack: list[tuple[KeyPath, Any, Any]] = [((), root, doc)]
    del root
    while stack:
        path, node, obj = stack.pop()
        lines.setdefault(path, node.start_mark.line + 1)
        if obj is None:
            continue  # a list's scalar item: its line only
        items, node.value = node.value, None  # the node's children are ours now
        if len(path) + 1 >= MAX_DEPTH:
            raise _NotPlain("deep")
        if type(obj) is dict:
            names: set[str] = set()
            for key, value in items:
                if type(key) is not ScalarNode or key.value in names:
                    raise _NotPlain("a complex or repeated key")  # merge keys have tag merge: not plain
                names.add(key.value)
                k = value_of(key)
                sub = (*path, key.value)
                lines.setdefault(sub, key.start_mark.line + 1)
                child = obj[k] = value_of(value)
                if type(child) is dict or type(child) is list:
                    stack.append((sub, value, child))
            if len(obj) != len(items):  # two keys equal once built (1 and 1.0, true and True)
                raise _NotPlain("keys equal once built")
        elif type(obj) is list:
            for i, item in enumerate(items):
                child = value_of(item)
                obj.append(child)
                stack.append(((*path, i), item, child if type(child) is dict or type(child) is list else None))
    return doc, lines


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
