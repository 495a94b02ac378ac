"""The config TOML the simulator reads, written by tomli_w (python3-tomli-w).

Sections and keys are written in sorted order, so the same config always
gives the same text; ``header`` lines become comments on top.
"""
import tomli_w


def dumps(config, header=""):
    """TOML text of {section: {key: value}}, sections and keys sorted."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    ordered = {section: dict(sorted(config[section].items())) for section in sorted(config)}
    body = tomli_w.dumps(ordered)
    return "\n".join(lines) + ("\n\n" if lines else "") + body
