"""Load a profile TOML and check it against the profile schema.

A profile is pure data: which runs make up each run set, how large and how
long they are.  Everything is checked before any run starts so that a typo
in a profile is one clear line, not a crash half-way through a sweep.
"""
import pathlib
import tomllib

from . import simconfig

PROFILE_DIR = pathlib.Path(__file__).resolve().parents[1] / "profiles"
SET_NAMES = ("inertia", "friction", "systems", "critical")


class ProfileError(ValueError):
    """A profile that cannot be used; the message is one line."""


# --- value checks: each returns the (possibly converted) value or raises ------

def number(value, where):
    if not simconfig.is_number(value):
        raise ProfileError(f"{where} must be a number, got {value!r}")
    return float(value)


def positive(value, where):
    value = number(value, where)
    if value <= 0:
        raise ProfileError(f"{where} must be > 0, got {value!r}")
    return value


def fraction(value, where):
    value = number(value, where)
    if not 0 < value < 1:
        raise ProfileError(f"{where} must be in (0, 1), got {value!r}")
    return value


def non_negative(value, where):
    value = number(value, where)
    if value < 0:
        raise ProfileError(f"{where} must be >= 0, got {value!r}")
    return value


def count(value, where):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ProfileError(f"{where} must be a positive integer, got {value!r}")
    return value


def seed(value, where):
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ProfileError(f"{where} must be an integer >= 0, got {value!r}")
    return value


def text(value, where):
    if not isinstance(value, str):
        raise ProfileError(f"{where} must be a string, got {value!r}")
    return value


def list_of(check, min_length=1):
    def check_list(value, where):
        if not isinstance(value, list) or len(value) < min_length:
            raise ProfileError(f"{where} must be a list of at least {min_length} values")
        return [check(v, f"{where}[{i}]") for i, v in enumerate(value)]
    return check_list


def number_or_list(check):
    """A scalar for all runs of a series, or one value per run."""
    def check_either(value, where):
        if isinstance(value, list):
            return list_of(check)(value, where)
        return check(value, where)
    return check_either


def log_range(value, where):
    values = list_of(positive, 2)(value, where)
    if len(values) != 2 or not values[0] < values[1]:
        raise ProfileError(f"{where} must be [low, high] with 0 < low < high")
    return values


def aspect(value, where):
    values = list_of(positive, 3)(value, where)
    if len(values) != 3:
        raise ProfileError(f"{where} must be a list of 3 numbers")
    return values


def simulator_tables(value, where):
    """Nested {section: {key: value}} of simulator keys (README names)."""
    if not isinstance(value, dict):
        raise ProfileError(f"{where} must be a table of simulator sections")
    try:
        return simconfig.normalise_config(value)
    except simconfig.SimConfigError as error:
        raise ProfileError(f"{where}: {error}") from None


# --- table checks -------------------------------------------------------------

class Table:
    """Known keys, each with a check and a default (REQUIRED: must be given).

    `variants`, if given, is the Table every other sub-table must match: the
    sub-table's name is free (a dispersity, a system letter).
    """

    REQUIRED = object()

    def __init__(self, fields, variants=None, min_variants=0):
        self.fields = fields
        self.variants = variants
        self.min_variants = min_variants

    def __call__(self, value, where):
        if not isinstance(value, dict):
            raise ProfileError(f"{where} must be a table")
        result, variants = {}, {}
        for key, item in value.items():
            inner = f"{where}.{key}" if where else key
            if key in self.fields:
                result[key] = self.fields[key][0](item, inner)
            elif self.variants is not None and isinstance(item, dict):
                variants[key] = self.variants(item, inner)
            else:
                known = ", ".join(sorted(self.fields))
                raise ProfileError(f"unknown key {inner} (known here: {known})")
        for key, (_, default) in self.fields.items():
            if key not in result:
                if default is Table.REQUIRED:
                    full = f"{where}.{key}" if where else key
                    raise ProfileError(f"missing key {full}")
                if default is not None:
                    result[key] = default
        if self.variants is not None:
            if len(variants) < self.min_variants:
                raise ProfileError(f"{where} needs at least {self.min_variants} sub-table(s)")
            result["variants"] = variants
        return result


R = Table.REQUIRED

GRAIN_FIELDS = {
    "grains": (count, R),
    "radius_min": (positive, R),
    "radius_max": (positive, R),
    "seed": (seed, 1),
    "simulator": (simulator_tables, {}),
}

INERTIA_SET = Table({
    **GRAIN_FIELDS,
    "friction": (non_negative, R),
    "series": (Table({
        "inertia": (list_of(positive, 1), R),
        "strain": (number_or_list(positive), R),
        "density": (positive, 1.0),
        "pressure": (positive, 1.0),
        "dt_scale": (positive, None),
    }), R),
    "random": (Table({
        "count": (count, R),
        "rng_seed": (seed, R),
        "inertia_range": (log_range, R),
        "density_range": (log_range, R),
        "pressure_range": (log_range, R),
        "dt_scale_range": (log_range, R),
        "strain": (positive, R),
    }), R),
})

# the dispersity of a friction sweep and the grains of the systems
RADII_AND_INERTIA = {
    "radius_min": (positive, R),
    "radius_max": (positive, R),
    "inertia": (positive, R),
}
SWEEP_FIELDS = {
    "grains": (count, R),
    "strain": (positive, R),
    "seed": (seed, 1),
    "simulator": (simulator_tables, {}),
}

FRICTION_SET = Table({**SWEEP_FIELDS, "frictions": (list_of(non_negative), R)},
                     variants=Table(RADII_AND_INERTIA), min_variants=1)

SYSTEMS_SET = Table({**SWEEP_FIELDS, **RADII_AND_INERTIA,
                     "aspect": (aspect, R), "layers": (count, R)},
                    variants=Table({"friction": (non_negative, R),
                                    "friction_upper": (non_negative, R),
                                    "interface": (fraction, R)}), min_variants=1)

CRITICAL_SET = Table({
    **GRAIN_FIELDS,
    "frictions": (list_of(non_negative), R),
    "inertia": (list_of(positive, 2), R),
    "strain": (number_or_list(positive), R),
})

FIT_TABLE = Table({
    "fit_I_max": (positive, None),
    "fit_points": (count, None),
})

PROFILE = Table({
    "profile": (Table({"description": (text, "")}), {"description": ""}),
    "defaults": (simulator_tables, {}),
    "analysis": (Table({
        "critical": (FIT_TABLE, {}),
        "inertia_sweep": (FIT_TABLE, {}),
        "snapshot_inertia": (positive, None),
    }), {"critical": {}, "inertia_sweep": {}}),
    "sets": (Table({
        "inertia": (INERTIA_SET, R),
        "friction": (FRICTION_SET, R),
        "systems": (SYSTEMS_SET, R),
        "critical": (CRITICAL_SET, R),
    }), R),
})


def _check_lengths(data):
    """Per-run lists must have one entry per run."""
    for set_name in ("inertia", "critical"):
        table = data["sets"][set_name]
        series = table["series"] if set_name == "inertia" else table
        strain = series["strain"]
        if isinstance(strain, list) and len(strain) != len(series["inertia"]):
            where = "sets.inertia.series" if set_name == "inertia" else "sets.critical"
            raise ProfileError(
                f"{where}.strain has {len(strain)} values for "
                f"{len(series['inertia'])} inertia values")


def resolve_path(name_or_path):
    """A bare name means pipeline/profiles/<name>.toml; anything else is a path."""
    text_form = str(name_or_path)
    if text_form.endswith(".toml") or "/" in text_form:
        path = pathlib.Path(text_form)
        if not path.is_file():
            raise ProfileError(f"profile file {text_form} does not exist")
        return path
    path = PROFILE_DIR / f"{text_form}.toml"
    if not path.is_file():
        available = ", ".join(sorted(p.stem for p in PROFILE_DIR.glob("*.toml")))
        raise ProfileError(f"unknown profile '{text_form}' (available: {available})")
    return path


class Profile:
    """A checked profile: `name` (names the results folder) and its `data`."""

    def __init__(self, name, path, data):
        self.name = name
        self.path = path
        self.data = data

    @property
    def sets(self):
        return self.data["sets"]

    @property
    def defaults(self):
        return self.data["defaults"]

    @property
    def analysis(self):
        return self.data["analysis"]


def load_profile(name_or_path):
    path = resolve_path(name_or_path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ProfileError(f"profile {path}: malformed TOML: {error}") from None
    try:
        data = PROFILE(raw, "")
        _check_lengths(data)
    except ProfileError as error:
        raise ProfileError(f"profile {path}: {error}") from None
    return Profile(path.stem, path, data)
