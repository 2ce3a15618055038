"""Command-line config values typed by the schema.

Snakemake reads a nested ``--config 'protocol={repeats: 10}'`` with YAML's base loader, so
every scalar inside arrives as a string (``"10"``, ``"true"``, ``"null"``). :func:`typed`
converts such strings to the type the schema asks for at their key, before validation:
``"10"`` -> 10 for an integer, ``"1e-4"`` -> 0.0001 for a number, ``"true"`` -> True for a
boolean, ``"null"`` -> None where null is allowed. A string is kept where the schema
accepts a string there, and where it does not parse as the wanted type (validation then
names the key, e.g. ``config protocol.repeats: 'ten' is not of type 'integer'``).
"""

from __future__ import annotations

import contextlib
import re

_INT = re.compile(r"[-+]?[0-9]+")
_BOOL = {"true": True, "false": False}
_NULL = ("null", "~", "")


def _resolve(node: dict, root: dict) -> dict:
    """``node`` with a local ``$ref`` ("#/$defs/...") followed."""
    while isinstance(node, dict) and "$ref" in node:
        target = root
        for part in node["$ref"].removeprefix("#/").split("/"):
            target = target[part]
        node = target
    return node if isinstance(node, dict) else {}


def _branches(node: dict, root: dict) -> list[dict]:
    """``node`` and, recursively, its ``anyOf``/``oneOf`` alternatives, refs resolved."""
    node = _resolve(node, root)
    out = [node]
    for key in ("anyOf", "oneOf"):
        for alt in node.get(key, ()):
            out.extend(_branches(alt, root))
    return out


def _types(node: dict) -> set[str]:
    t = node.get("type", ())
    return {t} if isinstance(t, str) else set(t)


def _parse(text: str, branches: list[dict]):
    """``text`` as the first non-string type the branches allow, else ``text`` unchanged."""
    if any("string" in _types(b) or text in b.get("enum", ()) or b.get("const") == text for b in branches):
        return text
    candidates = []
    if _INT.fullmatch(text):
        candidates.append(int(text))
    with contextlib.suppress(ValueError):
        candidates.append(float(text))
    if text.lower() in _BOOL:
        candidates.append(_BOOL[text.lower()])
    if text.lower() in _NULL:
        candidates.append(None)
    for value in candidates:
        if any(_accepts(b, value) for b in branches):
            return value
    return text


def _accepts(node: dict, value) -> bool:
    """Whether ``value``'s JSON type (not its bounds) fits ``node``'s type, enum or const."""
    if "enum" in node:
        return any(value == v and type(value) is type(v) for v in node["enum"])
    if "const" in node:
        return value == node["const"] and type(value) is type(node["const"])
    kind = {bool: "boolean", int: "integer", float: "number", type(None): "null"}[type(value)]
    types = _types(node)
    return kind in types or (kind == "integer" and "number" in types)


def typed(value, schema: dict, root: dict | None = None):
    """A copy of ``value`` with its strings converted where ``schema`` wants another type.

    ``schema`` is a JSON schema (the subset the workflow's uses: ``type``, ``enum``,
    ``const``, ``$ref`` to ``#/$defs``, ``anyOf``/``oneOf``, ``properties``,
    ``additionalProperties``, ``items``); ``root`` resolves refs (default ``schema``).
    """
    root = schema if root is None else root
    branches = _branches(schema, root)
    if isinstance(value, str):
        return _parse(value, branches)
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            sub = [s for b in branches if (s := _property_schema(b, key)) is not None]
            out[key] = typed(item, {"anyOf": sub}, root) if sub else item
        return out
    if isinstance(value, list):
        items = [b["items"] for b in branches if isinstance(b.get("items"), dict)]
        return [typed(item, {"anyOf": items}, root) for item in value] if items else list(value)
    return value


def _property_schema(node: dict, key: str):
    if key in node.get("properties", {}):
        return node["properties"][key]
    extra = node.get("additionalProperties")
    return extra if isinstance(extra, dict) else None


def typed_config(config: dict, schema=None) -> dict:
    """:func:`typed` of a whole workflow config against the schema file (default: the workflow's)."""
    from .plan import SCHEMA, load_schema

    return typed(config, load_schema(SCHEMA if schema is None else schema))
