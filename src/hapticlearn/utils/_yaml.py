"""Reading YAML configs safely: plain data only, a budget on aliases, errors as one line naming file, line and column.

``yaml.safe_load`` already refuses ``!!python/...`` tags, but as a multi-line ``ConstructorError``, and it expands
aliases without limit: a 1 KB document of nested aliases (the "billion laughs") becomes 10^9 nodes the moment
anything walks it. :func:`load_yaml` refuses, before anything is constructed, documents with more than
:data:`MAX_YAML_ALIASES` aliases, more than :data:`MAX_YAML_NODES` nodes once aliases are expanded, or nesting
deeper than :data:`MAX_YAML_DEPTH`; every failure is a :class:`ConfigError`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

__all__ = ["MAX_YAML_ALIASES", "MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_NODES", "ConfigError", "load_yaml"]

#: Most aliases (``*name``) a document may use.
MAX_YAML_ALIASES = 100
#: Most nodes a document may hold with every alias expanded.
MAX_YAML_NODES = 100_000
#: Deepest nesting of mappings and lists.
MAX_YAML_DEPTH = 50
#: Largest config file read.
MAX_YAML_BYTES = 2**20


class ConfigError(ValueError):
    """A config file or value that cannot be used: the message names the file (and line, column or field)."""


def _where(source: str, mark: Any) -> str:
    return f"{source}:{mark.line + 1}:{mark.column + 1}" if mark is not None else source


class _BudgetLoader(yaml.SafeLoader):
    """A safe loader that counts aliases and depth while composing, and expanded size before constructing."""

    def __init__(self, stream: str, source: str) -> None:
        super().__init__(stream)
        self.source, self.n_aliases, self.depth = source, 0, 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self.n_aliases += 1
            if self.n_aliases > MAX_YAML_ALIASES:
                mark = self.peek_event().start_mark
                raise ConfigError(f"{_where(self.source, mark)}: more than {MAX_YAML_ALIASES} aliases (*name); "
                                  "write the values out")
        self.depth += 1
        try:
            if self.depth > MAX_YAML_DEPTH:
                mark = self.peek_event().start_mark
                raise ConfigError(f"{_where(self.source, mark)}: nested deeper than {MAX_YAML_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: dict[Any, Any] = {}
        for key, _ in node.value:
            if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                if (key.tag, key.value) in seen:
                    first = seen[(key.tag, key.value)].line + 1
                    raise ConfigError(f"{_where(self.source, key.start_mark)}: key {key.value!r} given twice "
                                      f"(first on line {first})")
                seen[(key.tag, key.value)] = key.start_mark
        return super().construct_mapping(node, deep=deep)

    def get_single_node(self) -> Any:
        node = super().get_single_node()
        if node is not None and self.n_aliases:
            self._check_expanded_size(node)
        return node

    def _check_expanded_size(self, root: Any) -> None:
        sizes: dict[int, int] = {}
        active: set[int] = set()

        def size(node: Any) -> int:
            if id(node) in sizes:
                return sizes[id(node)]
            if id(node) in active:
                raise ConfigError(f"{_where(self.source, node.start_mark)}: an alias refers to a node that contains it")
            active.add(id(node))
            if isinstance(node, yaml.MappingNode):
                total = 1 + sum(size(k) + size(v) for k, v in node.value)
            elif isinstance(node, yaml.SequenceNode):
                total = 1 + sum(size(v) for v in node.value)
            else:
                total = 1
            active.discard(id(node))
            sizes[id(node)] = total
            if total > MAX_YAML_NODES:
                raise ConfigError(f"{_where(self.source, node.start_mark)}: its aliases expand to more than "
                                  f"{MAX_YAML_NODES} values")
            return total

        size(root)


def _refuse_tag(loader: _BudgetLoader, node: Any) -> Any:
    raise ConfigError(f"{_where(loader.source, node.start_mark)}: tag {node.tag!r} is not allowed; a config holds "
                      "plain YAML only (mappings, lists, strings, numbers, booleans, null), and nothing was run")


_BudgetLoader.add_constructor(None, _refuse_tag)
for _tag in ("binary", "set", "omap", "pairs"):  # safe, but no config field is bytes, a set or pairs
    _BudgetLoader.add_constructor(f"tag:yaml.org,2002:{_tag}", _refuse_tag)


def load_yaml(source: str | os.PathLike, *, text: str | None = None) -> Any:
    """The plain data of the YAML file ``source`` (or of ``text``, with ``source`` naming it in messages).

    Raises :class:`ConfigError` (one line: file, line and column) for unreadable text, a syntax error, a tag, too
    many aliases, too deep a nesting or too large a file; :class:`FileNotFoundError` for a missing file.
    """
    name = str(source)
    if text is None:
        path = Path(source)
        if not path.is_file():
            raise FileNotFoundError(f"config file {path} not found")
        size = path.stat().st_size
        if size > MAX_YAML_BYTES:
            raise ConfigError(f"{name}: {size} bytes; a config may have at most {MAX_YAML_BYTES}")
        raw = path.read_bytes()
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ConfigError(f"{name}: not UTF-8 text (byte {err.start}: 0x{raw[err.start]:02x})") from None
    elif len(text) > MAX_YAML_BYTES:
        raise ConfigError(f"{name}: {len(text)} characters; a config may have at most {MAX_YAML_BYTES}")
    loader = None
    try:
        loader = _BudgetLoader(text, name)
        return loader.get_single_data()
    except ConfigError:
        raise
    except yaml.MarkedYAMLError as err:
        problem = " ".join(f"{err.context or ''} {err.problem or ''}".split()) or type(err).__name__
        raise ConfigError(f"{_where(name, err.problem_mark or err.context_mark)}: not valid YAML: {problem}") from None
    except yaml.reader.ReaderError as err:  # control characters and the like
        raise ConfigError(f"{name}: not valid YAML: character {chr(err.character)!r} at position {err.position} is "
                          "not allowed") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{name}: not valid YAML: {' '.join(str(err).split())}") from None
    except RecursionError:
        raise ConfigError(f"{name}: nested too deeply to read") from None
    finally:
        if loader is not None:
            loader.dispose()
