"""YAML in, for every YAML file terra reads (cases, measured data, overrides).

``yaml.safe_load`` executes no tags, but on its own it lets a few hundred bytes of aliases
stand for billions of nodes (an alias bomb: every message or cell that repeats such a value
grows without bound), and keeps the last of a key written twice without a word. Here the
nodes that aliases stand for are counted while the file is composed, before anything is
built, and a key written twice in one mapping is refused. Anchors, aliases and merge keys
(``<<: *base``) otherwise work as YAML defines them.

>>> load_yaml("- &base {a: 1, b: 2}\\n- {<<: *base, b: 3}\\n")
[{'a': 1, 'b': 2}, {'a': 1, 'b': 3}]
>>> load_yaml("range: 0:1:0.25\\nn: 12\\nx: -1.5\\n")  # no base 60, as in YAML 1.2
{'range': '0:1:0.25', 'n': 12, 'x': -1.5}
>>> load_yaml("- a: 1\\n  a: 2\\n")
Traceback (most recent call last):
...
terra.io.errors.TableError: row 1: a: written twice (lines 1 and 2); allowed: each key once in a mapping (YAML keeps only one of the two)
"""

import re

import yaml

from .errors import TableError, echo

#: Nodes that aliases (``*name``) may stand for in one file, in all ...
ALIAS_NODES = 10_000
#: ... or this many per node written, where that is more (merge keys in a long file).
ALIAS_NODES_PER_NODE = 10
_MERGE = "tag:yaml.org,2002:merge"


def alias_limit(written):
    """Nodes that aliases may stand for in a file of ``written`` nodes as written."""
    return max(ALIAS_NODES, ALIAS_NODES_PER_NODE * written)


class _Loader(yaml.SafeLoader):
    """SafeLoader that counts what aliases stand for and notes keys written twice."""

    def __init__(self, stream):
        super().__init__(stream)
        self.sizes = {}           # id(node) → nodes it stands for, aliases expanded
        self.written = 0
        self.through_aliases = 0
        self.duplicates = []      # (key, first mark, second mark)

    def compose_node(self, parent, index):
        alias = self.check_event(yaml.AliasEvent)
        mark = self.peek_event().start_mark
        node = super().compose_node(parent, index)
        if alias:
            # a node still being composed (an alias inside its own anchor) counts once:
            # its Python value is shared, never copied
            self.through_aliases += self.sizes.get(id(node), 1)
            if self.through_aliases > alias_limit(self.written):
                raise TableError(
                    f"aliases standing for at most {ALIAS_NODES:,} nodes in all, or "
                    f"{ALIAS_NODES_PER_NODE} per node written (write the values out)",
                    problem=f"its aliases (*name) stand for more than "
                            f"{alias_limit(self.written):,} nodes by line {mark.line + 1}")
            return node
        self.written += 1
        children = (node.value if isinstance(node, yaml.SequenceNode) else
                    [n for pair in node.value for n in pair]
                    if isinstance(node, yaml.MappingNode) else ())
        self.sizes[id(node)] = 1 + sum(self.sizes.get(id(c), 1) for c in children)
        return node

    def compose_mapping_node(self, anchor):
        node = super().compose_mapping_node(anchor)
        seen = {}
        for key, _ in node.value:
            if isinstance(key, yaml.ScalarNode) and key.tag != _MERGE:
                if key.value in seen:
                    self.duplicates.append((key.value, seen[key.value], key.start_mark))
                seen.setdefault(key.value, key.start_mark)
        return node


# YAML 1.1 reads 1:30 as 90 and 0:1:0.25 as 60.25 (base 60, dropped by YAML 1.2): no
# input of terra is written so, and a range LOW:HIGH:STEP must stay text
_BASE_60 = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")
_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in _BASE_60]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(
    r"^(?:[-+]?0b[0-1_]+|[-+]?0[0-7_]+|[-+]?(?:0|[1-9][0-9_]*)|[-+]?0x[0-9a-fA-F_]+)$"),
    list("-+0123456789"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", re.compile(
    r"^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+][0-9]+)?|\.[0-9][0-9_]*(?:[eE][-+][0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"), list("-+0123456789."))


def load_yaml(text, rows_key=None):
    """The data of a YAML text, as ``yaml.safe_load`` gives them, or a TableError.

    Refuses (:class:`~terra.io.errors.TableError`) aliases that stand for more nodes than
    :func:`alias_limit` allows, and a key written twice in one mapping, naming the key, its
    lines and the row: the item of the top-level list, or of the list under ``rows_key``
    of a top-level mapping, that holds it (rows counted from 1). Syntax errors are
    ``yaml.YAMLError`` as from ``yaml.safe_load``.
    """
    loader = _Loader(text)
    try:
        root = loader.get_single_node()
        if loader.duplicates:
            key, first, second = loader.duplicates[0]
            raise TableError("each key once in a mapping (YAML keeps only one of the two)",
                             column=echo(key), row=_row_of(root, second.index, rows_key),
                             problem=f"written twice (lines {first.line + 1} and "
                                     f"{second.line + 1})")
        return None if root is None else loader.construct_document(root)
    finally:
        loader.dispose()


def _row_of(root, index, rows_key):
    """Row number (from 1) of the item of the rows list that holds character ``index``."""
    rows = root
    if isinstance(root, yaml.MappingNode):
        rows = next((v for k, v in root.value
                     if isinstance(k, yaml.ScalarNode) and k.value == rows_key), None)
    if not isinstance(rows, yaml.SequenceNode):
        return None
    for number, item in enumerate(rows.value, start=1):
        if item.start_mark.index <= index < item.end_mark.index:
            return number
    return None
