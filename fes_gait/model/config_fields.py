"""YAML mappings that remember their line, and field access whose errors name the file, the
field and its line (`muscles.load_muscle_model` reads its config through these).

Split from `muscles` because checking a hand-edited config file is its own concern, apart from
what the muscle parameters mean.
"""

import math

import numpy as np
import yaml


class LineLoader(yaml.SafeLoader):
    """SafeLoader whose mappings remember their line in the file (for error messages)."""


class _LineDict(dict):
    line = None


def _construct_mapping(loader, node):
    mapping = _LineDict(loader.construct_mapping(node, deep=True))
    mapping.line = node.start_mark.line + 1
    return mapping


LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


class ConfigFields:
    """Field access with errors that name the file, the field and its line."""

    def __init__(self, path):
        self.path = str(path)

    def fail(self, where, message, node=None):
        line = f":{node.line}" if getattr(node, "line", None) else ""
        raise ValueError(f"{self.path}{line}: {where}: {message}")

    def get(self, node, key, where):
        if not isinstance(node, dict) or key not in node:
            self.fail(where, f"missing field {key!r}", node)
        return node[key]

    def number(self, node, key, where, *, positive=False, minimum=None, maximum=None):
        value = self.get(node, key, where)
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            self.fail(f"{where}.{key}", f"expected a finite number, got {value!r}", node)
        if positive and value <= 0:
            self.fail(f"{where}.{key}", f"must be > 0, got {value!r}", node)
        if minimum is not None and value < minimum:
            self.fail(f"{where}.{key}", f"must be >= {minimum}, got {value!r}", node)
        if maximum is not None and value >= maximum:
            self.fail(f"{where}.{key}", f"must be < {maximum}, got {value!r}", node)
        return float(value)

    def vector(self, node, key, where):
        value = self.get(node, key, where)
        if (
            not isinstance(value, list)
            or len(value) != 3
            or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in value
            )
        ):
            self.fail(
                f"{where}.{key}", f"expected a list of 3 finite numbers, got {value!r}", node
            )
        return np.array(value, dtype=float)
