"""values.schema.json, built from the field list values_schema.toml.

    /usr/bin/python3 -m pipeline.values.schema           # rewrite values.schema.json
    /usr/bin/python3 -m pipeline.values.schema --check   # exit 1 if the file differs

values_schema.toml says, for every key of values.json, its kind, meaning and
unit; this module turns each entry into JSON Schema.  The kinds: ``n``
number, ``i`` integer, ``s`` string, ``b`` boolean, ``o`` any object, ``m``
a measured value ``{"mean": number, "err": number or {"absent": reason}}``,
``m?`` measured or ``{"absent": reason}`` (``measured.absent``), ``n≥0`` a
number ≥ 0 (``n≥0?``: or absent), ``enum:a,b``, ``@name`` the ``$defs``
block ``name`` (``@name?``: or absent), ``{}`` an object whose keys are the
entries of its table, ``X[]`` an array of X (``n?[]``: items may be null),
``*X`` an object keyed by any name with values X, described after ``::``.
An object's keys are closed and all required unless written ``?name``.  A
value admits null only where its description ends with ``(null: why)``.
"""
from __future__ import annotations

import json
import re
import sys
import tomllib
from pathlib import Path

SCHEMA_FILE = Path(__file__).with_name("values.schema.json")
FIELDS_FILE = Path(__file__).with_name("values_schema.toml")

LEN = "length unit (smallest grain radius)"
ABBREVIATIONS = {"[1/L²]": f"[1/{LEN}²]", "[1/L]": f"[1/{LEN}]", "[L]": f"[{LEN}]",
                 "(null: NP)": "(null: no prediction for this calibration (the block's notes say why))",
                 "(null: NA)": "(null: A was not calibrated on system A)"}
TYPES = {"n": "number", "i": "integer", "s": "string", "b": "boolean", "o": "object"}
REFS = {"m": "measured", "m?": "measured_or_absent"}
NULL = re.compile(r"^(.*?) ?\(null: (.*)\)$")
SPLICE = re.compile(r"^<(\w+) (\w+)>$")     # "<template side>": a template's fields


def ref(name: str) -> dict:
    return {"$ref": f"#/$defs/{name}"}


def or_absent(schema: dict, desc: str) -> dict:
    """`schema`, or ``{"absent": reason}``."""
    return {"oneOf": [schema, ref("absent")], "description": desc}


def nullable(schema: dict, why: str | None) -> dict:
    """`schema`, or null; the reason goes into the description."""
    if why is None:
        return schema
    desc = schema.pop("description", "")
    if isinstance(schema.get("type"), str):
        out = dict(schema, type=[schema["type"], "null"])
    elif "enum" in schema:
        out = dict(schema, enum=schema["enum"] + [None])
    else:
        out = {"anyOf": [schema, {"type": "null"}]}
    out["description"] = f"{desc} (null: {why})" if desc else f"null: {why}"
    return out


def described(desc: str) -> tuple[str, str | None]:
    """(description with the units spelt out, reason for null or None)."""
    for short, full in ABBREVIATIONS.items():
        desc = desc.replace(short, full)
    match = NULL.match(desc)
    return (match[1], match[2]) if match else (desc, None)


def obj(desc: str, children: dict) -> dict:
    """A closed object; `children` {name: (schema, optional)}, "^..." names patterns."""
    schema = {"type": "object", "description": desc,
              "properties": {k: v for k, (v, _) in children.items() if not k.startswith("^")},
              "required": [k for k, (_, optional) in children.items()
                           if not optional and not k.startswith("^")],
              "additionalProperties": False}
    patterns = {k: v for k, (v, _) in children.items() if k.startswith("^")}
    if patterns:
        schema["patternProperties"] = patterns
    return schema


def node(kind: str, desc: str, children: dict) -> dict:
    """The schema of one entry ``kind description`` (children: of a table)."""
    if kind.startswith("*"):
        outer, _, inner = desc.partition(" :: ")
        return {"type": "object", "description": described(outer)[0],
                "additionalProperties": node(kind[1:], inner, children)}
    desc, why = described(desc)
    if kind == "{}":
        schema = obj(desc, children)
    elif kind.endswith("[]"):
        item = {"type": TYPES[kind[0]]} if kind[:-2] else {}
        if kind.endswith("?[]"):
            item, why = nullable(item, why), None
        schema = {"type": "array", "description": desc, **({"items": item} if item else {})}
    elif kind.startswith("@") and kind.endswith("?"):
        schema = or_absent(ref(kind[1:-1]), desc)
    elif kind.startswith("@") or kind in REFS:
        schema = {**ref(REFS.get(kind) or kind[1:]), "description": desc}
    elif kind.startswith("enum:"):
        schema = {"enum": kind[5:].split(","), "description": desc}
    elif kind == "n≥0":
        schema = {"type": "number", "description": desc, "minimum": 0}
    elif kind == "n≥0?":
        schema = or_absent({"type": "number", "minimum": 0}, desc)
    else:
        schema = {"type": TYPES[kind], "description": desc}
    if not schema["description"]:
        del schema["description"]
    return nullable(schema, why)


def expand(template: dict, side: str, where: str) -> dict:
    """The entries of a template for one side: {side} and {where} replaced."""
    return {k.replace("{side}", side): v.replace("{where}", where) for k, v in template.items()}


def fields(table: dict, templates: dict | None = None) -> dict:
    """{name: (schema, optional)} of the entries of one table of values_schema.toml:
    a string is an entry, a table an object (its "_" the object's own entry),
    "<T side>" the entries of template T."""
    out = {}
    for name, entry in table.items():
        splice = SPLICE.match(name)
        if splice:
            out.update(fields(expand(templates[splice[1]], splice[2], entry), templates))
        elif name != "_":
            line, children = ((entry, {}) if isinstance(entry, str)
                              else (entry["_"], fields(entry, templates)))
            kind, _, desc = line.partition(" ")
            out[name.lstrip("?")] = (node(kind, desc, children), name.startswith("?"))
    return out


def build() -> dict:
    data = tomllib.loads(FIELDS_FILE.read_text())
    templates = data["templates"]
    defs = {k: v for k, (v, _) in fields(data["defs"], templates).items()}
    defs["measured_or_absent"] = {"description": "a measured value, or absent with the reason",
                                  "oneOf": [ref("measured"), ref("absent")]}
    top = obj("values.json (schema built by pipeline/values/schema.py)",
              fields(data["values"], templates))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://granular-shear.invalid/values.schema.json",
            "title": "values.json: every number of the figures and the write-up",
            "$defs": defs, **top}


def text() -> str:
    return json.dumps(build(), indent=1, ensure_ascii=False) + "\n"


def validate(values: dict) -> None:
    """jsonschema.ValidationError if `values` does not follow values.schema.json."""
    import jsonschema
    jsonschema.validate(values, json.loads(SCHEMA_FILE.read_text()),
                        cls=jsonschema.Draft202012Validator)


def violation(error) -> str:
    """One line for a jsonschema.ValidationError: where, and what is wrong."""
    message = " ".join(error.message.split())
    return f"{error.json_path}: {message[:200]}{' ...' if len(message) > 200 else ''}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv not in ([], ["--check"]):
        print("usage: python3 -m pipeline.values.schema [--check]", file=sys.stderr)
        return 2
    if argv == ["--check"]:
        if SCHEMA_FILE.read_text() != text():
            print(f"{SCHEMA_FILE} is not what pipeline/values/schema.py builds from "
                  f"{FIELDS_FILE.name}: run python3 -m pipeline.values.schema", file=sys.stderr)
            return 1
        return 0
    SCHEMA_FILE.write_text(text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
