"""A TOML writer for the flat two-level configs the simulator reads.

The standard library reads TOML (tomllib) but does not write it; the configs
here only hold tables of numbers, strings, booleans and number lists, so a
few lines suffice.
"""
import math


def _format_scalar(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write non-finite number {value!r} to TOML")
        # repr is the shortest text that reads back to the same float; it is
        # valid TOML except for integral values, which need a '.0'.
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def format_value(value):
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_format_scalar(v) for v in value) + "]"
    return _format_scalar(value)


def dumps(config, header=""):
    """TOML text of {section: {key: value}}, sections and keys in sorted order."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for section in sorted(config):
        if lines:
            lines.append("")
        lines.append(f"[{section}]")
        for key in sorted(config[section]):
            lines.append(f"{key} = {format_value(config[section][key])}")
    return "\n".join(lines) + "\n"
