"""Start-up checks of the workflow configuration that the JSON schema cannot express.

Called by ``workflow/rules/common.smk`` after the schema has filled in the defaults and before
any job is planned, so a bad value stops the workflow with its field named instead of failing
inside a job. The limits are the libraries' own: each engine's start-up checks (the
``checks`` of its :class:`granseg.engine.EngineSpec`, e.g. the checks its ``run_*`` makes
first) and :mod:`theory._inputs`. What differs between engines is read from the registry
(:data:`granseg.engine.ENGINES`), never from engine names.
Pure Python, importable without Snakemake (the tests fuzz it).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import math
import re
from collections.abc import Mapping
from typing import Any

import jsonschema
import numpy as np

from analysis.report.figure_kinds import SOURCES, figure_kind
from granseg.engine import ENGINES, case_fields, engine_checks, engine_spec, engines_of_kind

__all__ = [
    "ConfigError",
    "check_schema",
    "expand_sweeps",
    "fill_defaults",
    "check_config",
    "check_finite",
    "run_settings",
    "regime_points",
    "implied_figures",
]


class ConfigError(ValueError):
    """A configuration value that cannot run; the message starts with ``config: <field>``."""


def check_finite(obj: Any, path: str = "") -> None:
    """Raise :class:`ConfigError` naming the first NaN or ±inf number anywhere in ``obj``."""
    if isinstance(obj, Mapping):
        for key, value in obj.items():
            check_finite(value, f"{path}.{key}" if path else str(key))
    elif isinstance(obj, list | tuple):
        for i, value in enumerate(obj):
            check_finite(value, f"{path}[{i}]")
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise ConfigError(
            f"config: {path} = {obj} is not a finite number; every number in the "
            "configuration must be finite"
        )


def check_schema(config: Mapping, schema: Mapping) -> None:
    """Raise :class:`ConfigError` naming the field of the most relevant schema violation."""
    check_finite(config)
    validator = jsonschema.Draft202012Validator(schema)
    error = jsonschema.exceptions.best_match(validator.iter_errors(config))
    if error is not None:
        field = ".".join(str(p) for p in error.absolute_path) or "(top level)"
        raise ConfigError(f"config: {field}: {error.message}")


#: Case fields each engine uses (:func:`granseg.engine.case_fields`); a swept key that is not
#: one of these but a key of the engine block goes to the case's ``settings:``.
CASE_FIELDS: dict[str, tuple[str, ...]] = {name: case_fields(name) for name in ENGINES}
#: Short names of swept fields in generated case names (other fields keep their own name).
NAME_TOKENS = {
    "radius_ratio": "R",
    "density_ratio": "rho",
    "temperature": "T",
    "beta_deg": "beta",
    "restitution": "e",
}
#: Case fields a sweep never sets per point.
UNSWEPT = ("engine", "seed", "settings", "label", "sweep")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Most profile bins (``profiles.z_max / profiles.bin_width``) the binning may allocate.
MAX_PROFILE_BINS = 100_000
#: Most memory the frames of one case may need when kept in memory [bytes].
MAX_FRAMES_BYTES = 8 * 2**30
#: float64 values kept per particle and frame: position (3), velocity (3), type and radius (2).
FLOATS_PER_PARTICLE = 3 + 3 + 2


def _token(value: Any) -> str:
    """One value as it appears in a generated case name (``0.4``, ``25``, ``1e-05``)."""
    if isinstance(value, bool) or value is None:
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}".replace("e+", "e")
    return str(value)


def point_seed(sweep_seed: int, point_name: str) -> int:
    """Seed of one sweep point: SHA-256 of the sweep's seed and the point's name part.

    Deterministic, independent of the order and number of the other points (a point added to
    the grid leaves the seeds, and so the runs, of the others unchanged), and in
    [1, 899 999 999], which every engine accepts (LAMMPS adds up to 5 to it).

    Examples
    --------
    >>> point_seed(7, "R0.4") == point_seed(7, "R0.4") != point_seed(8, "R0.4")
    True
    """
    digest = hashlib.sha256(f"{int(sweep_seed)}|{point_name}".encode()).hexdigest()
    return 1 + int(digest[:15], 16) % 899_999_999


def _case_validator(schema: Mapping) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator({"$ref": "#/$defs/case", "$defs": schema["$defs"]})


def _sweep_target(where: str, engine: str, key: str, schema: Mapping) -> str:
    """``"case"`` or ``"settings"``: where a swept key goes; refuse a key no case accepts."""
    block = schema["properties"][engine]["properties"]
    if key in UNSWEPT:
        raise ConfigError(
            f"config: {where}.grid.{key}: {key} is not swept; "
            + (
                f"each point's seed derives from {where}.seed"
                if key == "seed"
                else f"set it once under {where}.base"
            )
        )
    if key in CASE_FIELDS[engine]:
        return "case"
    if key in block:
        return "settings"
    case_keys = schema["$defs"]["case"]["properties"]
    why = (
        f"the {engine} engine does not use the case field {key}"
        if key in case_keys
        else f"unknown field {key!r}"
    )
    raise ConfigError(
        f"config: {where}.grid.{key}: {why}; a sweep of engine {engine} sets a case field "
        f"({', '.join(CASE_FIELDS[engine])}) or a key of the `{engine}:` block "
        f"({', '.join(block)})"
    )


def _sweep_point(
    where: str, sweep: Mapping, point: dict[str, Any], targets: dict[str, str], schema: Mapping
) -> tuple[str, dict[str, Any]]:
    """(name part, generated case) of one grid point, validated against the case schema."""
    token = "_".join(f"{NAME_TOKENS.get(k, k)}{_token(v)}" for k, v in point.items())
    case = copy.deepcopy(dict(sweep["base"]))
    settings = dict(case.get("settings") or {})
    block = schema["properties"][case["engine"]]["properties"]
    for key, value in point.items():
        if targets[key] == "case":
            case[key] = value
            continue
        error = jsonschema.exceptions.best_match(
            jsonschema.Draft202012Validator(block[key]).iter_errors(value)
        )
        if error is not None:
            raise ConfigError(
                f"config: {where}.grid.{key}: {error.message} (schema of the "
                f"`{case['engine']}:` block; point {token})"
            )
        settings[key] = value
    if settings:
        case["settings"] = settings
    case["seed"] = point_seed(sweep["seed"], token)
    case["sweep"] = {"name": where.split(".", 1)[1], "point": point, "sweep_seed": sweep["seed"]}
    error = jsonschema.exceptions.best_match(_case_validator(schema).iter_errors(case))
    if error is not None:
        path = [str(p) for p in error.absolute_path]
        field = (
            f"{where}.grid.{path[0]}"
            if path and path[0] in point
            else f"{where}.base" + "".join(f".{p}" for p in path)
        )
        raise ConfigError(f"config: {field}: {error.message} (point {token})")
    return token, case


def _sweep_cases(where: str, sweep: Mapping, schema: Mapping) -> dict[str, dict[str, Any]]:
    """The generated cases of one sweep, named ``<sweep>_<field token><value>_...``."""
    base = sweep["base"]
    for key in ("seed", "sweep", "label"):
        if key in base:
            raise ConfigError(
                f"config: {where}.base.{key}: "
                + (
                    f"the points' seeds derive from {where}.seed"
                    if key == "seed"
                    else "set per point by the expansion"
                    if key == "sweep"
                    else "every point gets its own label from its values"
                )
            )
    grid = sweep["grid"]
    targets = {key: _sweep_target(where, base["engine"], key, schema) for key in grid}
    out: dict[str, dict[str, Any]] = {}
    for values in itertools.product(*grid.values()):
        token, case = _sweep_point(
            where, sweep, dict(zip(grid, values, strict=True)), targets, schema
        )
        name = f"{where.split('.', 1)[1]}_{token}"
        if not _NAME.match(name):
            raise ConfigError(
                f"config: {where}.grid: the point name {name!r} is not a valid case name "
                "(letters, digits, _ . -); use values without other characters"
            )
        if name in out:
            raise ConfigError(
                f"config: {where}.grid: two points are both named {name!r}; give distinct "
                "values (names keep 6 significant digits)"
            )
        out[name] = case
    return out


def expand_sweeps(config: dict, schema: Mapping) -> None:
    """Add the cases of every ``sweeps:`` entry to ``cases:``, in place (before the defaults).

    A sweep ``{name: {base: {...}, grid: {field: [values...], ...}, seed: s}}`` generates one case
    per point of the Cartesian product of its grid (fields in the order given): the ``base``
    case with the point's values, a case field (``radius_ratio``, ``temperature``, ``beta_deg``,
    ...) set on the case and a key of the engine block (``restitution``, ``mu``, ...) under its
    ``settings:``. A point is named ``<name>_<token><value>_...`` (tokens: :data:`NAME_TOKENS`),
    seeded by :func:`point_seed` and records ``sweep: {name, point, sweep_seed}``. Every later
    check applies to the generated cases as to hand-written ones. A sweep's name in the
    ``cases`` list of a figure, of ``widom:`` or of ``dynamics:`` stands for its cases.

    Raises
    ------
    ConfigError
        Naming the field: an unknown or unsweepable grid field, a value out of its bounds, a
        point name clashing with a case or another sweep's point, a sweep named like a case.
    """
    sweeps = config.get("sweeps") or {}
    cases = config["cases"]
    for name, case in cases.items():
        if "sweep" in case:
            raise ConfigError(
                f"config: cases.{name}.sweep is set by the expansion of `sweeps:`; remove it"
            )
    generated: dict[str, dict[str, Any]] = {}
    members: dict[str, list[str]] = {}
    for sname, sweep in sweeps.items():
        where = f"sweeps.{sname}"
        if sname in cases:
            raise ConfigError(
                f"config: {where}: a case is also named {sname!r}; a sweep's name stands for its "
                "cases in figure lists, so it must differ from every case name"
            )
        points = _sweep_cases(where, sweep, schema)
        for name in points:
            if name in cases or name in generated:
                other = (
                    f"cases.{name}"
                    if name in cases
                    else f"a point of sweeps.{generated[name]['sweep']['name']}"
                )
                raise ConfigError(
                    f"config: {where}: its point {name!r} clashes with {other}; rename the sweep "
                    "or the case"
                )
        generated.update(points)
        members[sname] = list(points)
    cases.update(generated)

    def expand(names: list) -> list:
        return [m for n in names for m in members.get(n, [n])] if members else names

    for fig in (config.get("figures") or {}).values():
        fig["cases"] = expand(fig.get("cases", []))
    for block in ("widom", "dynamics"):
        if isinstance(config.get(block), dict) and "cases" in config[block]:
            config[block]["cases"] = expand(config[block]["cases"])


def _with_defaults(validator_class):
    """A validator class that also writes each property's ``default`` into the instance."""
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for key, sub in properties.items():
                if isinstance(sub, dict) and "default" in sub:
                    instance.setdefault(key, copy.deepcopy(sub["default"]))
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


_DefaultFiller = _with_defaults(jsonschema.Draft202012Validator)


def fill_defaults(config: dict, schema: Mapping) -> None:
    """Fill in every ``default`` of the schema, in place (after :func:`check_schema` passed)."""
    _DefaultFiller(schema).validate(config)


def engine_settings(config: Mapping, name: str) -> dict[str, Any]:
    """The engine block of case ``name`` with its ``settings:`` overrides."""
    case = config["cases"][name]
    block, over = config[case["engine"]], case["settings"]
    merged = {**block, **over}
    if "convergence" in over:  # a budget override replaces single keys, not the whole budget
        merged["convergence"] = {**block.get("convergence", {}), **over["convergence"]}
    return merged


def particle_restitution(config: Mapping, name: str) -> float | list:
    """Particle-particle restitution of case ``name`` (scalar or 2x2), 1.0 for elastic engines.

    Read from the engine block's :attr:`granseg.engine.EngineSpec.restitution_key` with the
    case's ``settings:`` overrides; the inelastic (GHD) theory variants take it.
    """
    spec = engine_spec(config["cases"][name]["engine"], field=f"cases.{name}.engine")
    if spec.restitution_key is None:
        return 1.0
    return engine_settings(config, name)[spec.restitution_key]


def run_settings(config: Mapping, name: str) -> dict[str, Any]:
    """The settings one case's simulation gets (the workflow's ``engine_run``).

    The engine block with the case's ``settings:`` overrides, the case's species, seed and
    the case fields of its engine (:attr:`granseg.engine.EngineSpec.case_fields`; a field the
    case leaves unset keeps the block's value) and the engine's keys of ``profiles:``
    (:attr:`granseg.engine.EngineSpec.profile_keys`).
    """
    case = config["cases"][name]
    spec = engine_spec(case["engine"], field=f"cases.{name}.engine")
    block = engine_settings(config, name)
    out = {
        **block,
        "radius_ratio": case["radius_ratio"],
        "density_ratio": case["density_ratio"],
        "seed": case["seed"],
    }
    for key in spec.case_fields:
        out[key] = case[key] if case[key] is not None else block.get(key)
    for key in spec.profile_keys:
        out[key] = config["profiles"][key]
    return out


def _check_budget(conv: Mapping[str, Any], field_of, first: str = "max_time") -> None:
    """Refuse a ``convergence`` budget whose max_time is below its min_time or its chunk.

    ``field_of(key)`` is the config field a key came from; ``first`` the key named first (the
    one the case itself sets, when a case overrides a single key).
    """
    lo, hi = float(conv["min_time"]), float(conv["max_time"])
    if hi < lo:
        f_lo, f_hi = field_of("min_time"), field_of("max_time")
        why = "the run would stop at its time budget before the time it must reach"
        if first == "min_time":
            raise ConfigError(
                f"config: {f_lo} = {lo:g} is above {f_hi} = {hi:g}: {why}; lower {f_lo} to at "
                f"most {hi:g} or set a max_time of at least {lo:g} beside it"
            )
        raise ConfigError(
            f"config: {f_hi} = {hi:g} is below {f_lo} = {lo:g}: {why}; raise {f_hi} to at "
            f"least {lo:g} or lower {f_lo}"
        )
    chunk = float(conv["chunk"])
    if hi < chunk:
        raise ConfigError(
            f"config: {field_of('max_time')} = {hi:g} is below {field_of('chunk')} = {chunk:g}: "
            f"the budget must hold at least one chunk; raise {field_of('max_time')} or lower "
            f"{field_of('chunk')}"
        )


def _check_engine_budgets(config: Mapping) -> None:
    """Each engine block's ``convergence`` budget (cases that override it: :func:`_check_case`)."""
    for engine in ENGINES:
        conv = (config.get(engine) or {}).get("convergence")
        if conv:
            _check_budget(conv, lambda key, e=engine: f"{e}.convergence.{key}")


def _check_profile_bins(config: Mapping) -> None:
    """The binning allocates ``z_max / bin_width`` bins per profile: refuse an absurd number."""
    width, z_max = config["profiles"]["bin_width"], config["profiles"]["z_max"]
    n_bins = math.ceil(z_max / width)
    if n_bins > MAX_PROFILE_BINS:
        raise ConfigError(
            f"config: profiles.bin_width = {width:g} R1 gives {n_bins} bins up to "
            f"profiles.z_max = {z_max:g} R1, more than the {MAX_PROFILE_BINS} the binning "
            f"allows; raise profiles.bin_width (to at least {z_max / MAX_PROFILE_BINS:g} R1) or "
            "lower profiles.z_max"
        )


def _check_frames_memory(config: Mapping, name: str, run: Mapping[str, Any]) -> None:
    """The frames of case ``name`` up to its ``convergence.max_time`` must fit in memory.

    Frames: max_time / the engine's frame interval (:attr:`EngineSpec.frame_interval_key`),
    plus the first; each holds :data:`FLOATS_PER_PARTICLE` float64 per particle.
    """
    case = config["cases"][name]
    engine = case["engine"]
    key = engine_spec(engine).frame_interval_key
    if key is None or "convergence" not in run:
        return
    over = case["settings"]

    def field(k: str, conv: bool = False) -> str:
        local = (over.get("convergence") or {}) if conv else over
        prefix = "convergence." if conv else ""
        return f"cases.{name}.settings.{prefix}{k}" if k in local else f"{engine}.{prefix}{k}"

    interval, max_time = float(run[key]), float(run["convergence"]["max_time"])
    frames = math.floor(max_time / interval + 1e-9) + 1
    particles = int(run["n1"]) + int(run["n2"])
    need = frames * particles * FLOATS_PER_PARTICLE * 8
    if need > MAX_FRAMES_BYTES:
        raise ConfigError(
            f"config: cases.{name}: its frames would need {need / 2**30:.1f} GiB in memory "
            f"({frames} frames = {field('max_time', True)} {max_time:g} / {field(key)} "
            f"{interval:g}, x {particles} particles x {FLOATS_PER_PARTICLE} float64), more than "
            f"the {MAX_FRAMES_BYTES / 2**30:g} GiB limit; raise {field(key)}, lower "
            f"{field('max_time', True)} or the number of particles"
        )


def _library_check(where: str, check, settings: dict) -> None:
    try:
        check(**settings)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"config: {where}: {err}") from None


def regime_points(config: Mapping) -> dict[str, dict[str, Any]]:
    """Every point of every ``regime_maps:`` entry: name -> point record with its run settings.

    A map ``{name: {mixtures, beta_deg, bases, boundaries, duration, seed, settings, rule}}``
    has one point per mixture x base x boundary x angle, named
    ``<map>_R<R>_rho<rho>_<layout><spacing>[j<jitter>]_<free|lid<h>>_beta<beta>`` and seeded
    by :func:`point_seed` of the map's seed and the name. Its settings are the ``edmd:`` block,
    the map's ``settings:`` and the point's angle, base and boundary (the engine's
    :meth:`hardspheres.edmd.EDMDEngine.open` settings).

    Raises
    ------
    ConfigError
        A point's settings that the EDMD refuses (naming the map and the point).
    """
    out: dict[str, dict[str, Any]] = {}
    for mname, m in (config.get("regime_maps") or {}).items():
        for mix in m["mixtures"]:
            for base in m["bases"]:
                for lid in m["boundaries"]:
                    for beta in m["beta_deg"]:
                        jit = base.get("base_jitter", 0.0)
                        part = (
                            f"R{_token(float(mix['radius_ratio']))}"
                            f"_rho{_token(float(mix['density_ratio']))}"
                            f"_{base['base_layout']}{_token(float(base['base_spacing']))}"
                            + (f"j{_token(float(jit))}" if jit else "")
                            + ("_free" if lid is None else f"_lid{_token(float(lid))}")
                            + f"_beta{_token(float(beta))}"
                        )
                        name = f"{mname}_{part}"
                        settings = {
                            **{k: v for k, v in config["edmd"].items() if k != "convergence"},
                            **m["settings"],
                            **base,
                            "lid_height": lid,
                            "beta_deg": float(beta),
                            "radius_ratio": float(mix["radius_ratio"]),
                            "density_ratio": float(mix["density_ratio"]),
                            "seed": point_seed(m["seed"], part),
                        }
                        out[name] = {
                            "name": name,
                            "map": mname,
                            "beta_deg": float(beta),
                            **{k: base[k] for k in base},
                            "base_jitter": float(jit),
                            "lid_height": lid,
                            "radius_ratio": float(mix["radius_ratio"]),
                            "density_ratio": float(mix["density_ratio"]),
                            "kick_angle": settings.get("kick_angle"),
                            "duration": float(m["duration"]),
                            "rule": dict(m["rule"]),
                            "settings": settings,
                        }
    return out


def _check_regime_maps(config: Mapping) -> None:
    """Each regime-map point's settings pass the EDMD's own checks; the duration fits the kick."""
    for name, point in regime_points(config).items():
        where = f"regime_maps.{point['map']} (point {name})"
        s = point["settings"]
        kick = s.get("kick_time", 0.0) if s.get("kick_angle") is not None else 0.0
        if point["duration"] <= kick + 20 * s["frame_interval"]:
            raise ConfigError(
                f"config: {where}: duration {point['duration']} leaves fewer than 20 frame "
                f"intervals after the kick ({kick}); raise regime_maps.{point['map']}.duration"
            )
        for check in engine_checks("edmd"):
            _library_check(where, check, s)


def _check_case(config: Mapping, schema: Mapping, name: str) -> None:
    from theory._inputs import require_inclination

    case = config["cases"][name]
    engine = case["engine"]
    spec = engine_spec(engine, field=f"cases.{name}.engine")
    block = schema["properties"][engine]
    unknown = sorted(set(case["settings"]) - set(block["properties"]))
    if unknown:
        raise ConfigError(
            f"config: cases.{name}.settings has {', '.join(unknown)}, which the `{engine}:` "
            f"block does not know; its keys are {', '.join(block['properties'])}"
        )
    try:
        jsonschema.validate(engine_settings(config, name), block)
    except jsonschema.ValidationError as err:
        field = ".".join(str(p) for p in err.absolute_path)
        raise ConfigError(
            f"config: cases.{name}.settings.{field}: {err.message} "
            f"(schema of the `{engine}:` block)"
        ) from None
    over = case["settings"].get("convergence") or {}
    if over:  # the block's own budget passed _check_engine_budgets
        _check_budget(
            engine_settings(config, name)["convergence"],
            lambda key: (
                f"cases.{name}.settings.convergence.{key}"
                if key in over
                else f"{engine}.convergence.{key}"
            ),
            first="min_time" if "max_time" not in over and "min_time" in over else "max_time",
        )
    if spec.kind == "chute":
        if case["beta_deg"] is None:
            raise ConfigError(
                f"config: cases.{name} uses the chute engine {engine} but sets no beta_deg "
                "(the chute inclination in degrees)"
            )
        _library_check(
            f"cases.{name}.beta_deg",
            lambda b: require_inclination("chute", b),
            {"b": case["beta_deg"]},
        )
    elif case["theory_temperature"] != "measured":
        raise ConfigError(
            f"config: cases.{name}.theory_temperature applies to chute engines only "
            f"({', '.join(engines_of_kind('chute'))}); a {engine} case is an isothermal box at "
            "`temperature`"
        )
    case_schema = schema["$defs"]["case"]["properties"]
    used = CASE_FIELDS[engine]
    for key in sorted({k for fields in CASE_FIELDS.values() for k in fields} - set(used)):
        if key in case and case[key] != case_schema[key].get("default"):
            where = (
                f"set {engine}.{key} or cases.{name}.settings.{key}"
                if key in block["properties"]
                else f"its case fields are {', '.join(used)}"
            )
            raise ConfigError(
                f"config: cases.{name}.{key} is not used by the {engine} engine; {where}"
            )
    run = run_settings(config, name)
    for species in ("n1", "n2"):
        if run[species] < 1:
            origin = (
                f"cases.{name}.{species}" if case[species] is not None else (f"{engine}.{species}")
            )
            raise ConfigError(
                f"config: cases.{name}: {species} = {run[species]} (from {origin}); the theory "
                "compares two species, so each needs at least one particle"
            )
    where = f"cases.{name} (the `{engine}:` block with the case's values)"
    for check in engine_checks(engine):
        _library_check(where, check, run)
    _check_frames_memory(config, name, run)

    theory = config["theory"]
    z0 = case["z0"] if case["z0"] is not None else theory["z0"]
    z0_field = f"cases.{name}.z0" if case["z0"] is not None else "theory.z0"
    z_max = config["profiles"]["z_max"]
    # an engine whose settings set a lid_height has a lid, which bounds the binned bed
    top = run.get("lid_height")
    if not 0.0 < z0 or z0 + theory["z0_window"] > z_max or (top is not None and z0 >= top):
        raise ConfigError(
            f"config: {z0_field} = {z0} R1 (case {name}) lies outside the binned bed: it must "
            f"be above the floor (> 0) with z0 + theory.z0_window = {z0 + theory['z0_window']:g} "
            f"R1 at most profiles.z_max = {z_max} R1"
            + (f" and below the lid ({top} R1)" if top is not None else "")
        )
    height = (
        case["agreement_height"]
        if case["agreement_height"] is not None
        else theory["agreement_height"]
    )
    if height >= z_max:
        field = (
            f"cases.{name}.agreement_height"
            if case["agreement_height"] is not None
            else "theory.agreement_height"
        )
        raise ConfigError(
            f"config: {field} = {height} R1 (case {name}) is not below profiles.z_max = "
            f"{z_max} R1: nothing would be compared"
        )


def implied_figures(config: Mapping) -> dict[str, tuple[dict[str, Any], str]]:
    """The figures other blocks imply: name -> (figure entry, the block that implies it).

    Drawn by the same rule as the entries of ``figures:`` and shaped like them (``kind``,
    ``cases``, ``paper_figure``, ``title``): one ``chute_theory`` figure per ``chute_theory:``
    entry (named like it), one ``widom`` figure ``widom`` of the ``widom:`` cases, one
    ``dynamics`` figure ``dynamics_<engine>`` per engine of the ``dynamics:`` cases and one
    ``convergence`` panel ``convergence_<case>`` per chute case.
    """
    out: dict[str, tuple[dict[str, Any], str]] = {}
    for name, entry in (config.get("chute_theory") or {}).items():
        fig = {"kind": "chute_theory", "cases": [name], "paper_figure": entry["paper_figure"]}
        out[name] = ({**fig, "title": None}, "`chute_theory:`")
    widom = (config.get("widom") or {}).get("cases") or []
    if widom:
        fig = {"kind": "widom", "cases": list(widom), "paper_figure": None, "title": None}
        out["widom"] = (fig, "`widom:`")
    dynamics = (config.get("dynamics") or {}).get("cases") or []
    cases = config["cases"]
    for engine in sorted({cases[n]["engine"] for n in dynamics if n in cases}):
        fig = {
            "kind": "dynamics",
            "cases": [n for n in dynamics if n in cases and cases[n]["engine"] == engine],
            "paper_figure": None,
            "title": f"Segregation dynamics, {engine.upper()} chutes: gap from the mixed start",
        }
        out[f"dynamics_{engine}"] = (fig, "`dynamics:`")
    for name, case in cases.items():
        if engine_spec(case["engine"]).kind == "chute":
            fig = {"kind": "convergence", "cases": [name], "paper_figure": None, "title": None}
            out[f"convergence_{name}"] = (fig, f"`cases:` (the convergence panel of {name})")
    return out


def _check_figure(config: Mapping, name: str) -> None:
    fig = config["figures"][name]
    cases = config["cases"]
    try:
        spec0 = figure_kind(fig["kind"], field=f"config: figures.{name}.kind")
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if spec0.source != "cases":
        block, what = SOURCES[spec0.source]
        entries = config.get(block) or {}
        for m in fig["cases"]:
            if m not in entries:
                raise ConfigError(
                    f"config: figures.{name}.cases names '{m}', which is not under "
                    f"`{block}:` (a {fig['kind']} figure draws {what}); known: "
                    f"{', '.join(entries) or 'none'}"
                )
        if spec0.single_case and len(fig["cases"]) != 1:
            raise ConfigError(
                f"config: figures.{name}.cases lists {len(fig['cases'])} entries; a "
                f"{fig['kind']} figure draws exactly one"
            )
        return
    for case in fig["cases"]:
        if case not in cases:
            raise ConfigError(
                f"config: figures.{name}.cases names '{case}', which is not under `cases:`; "
                f"known cases: {', '.join(cases)}"
            )
    try:
        spec = figure_kind(fig["kind"], field=f"config: figures.{name}.kind")
    except ValueError as err:
        raise ConfigError(str(err)) from None
    kind = fig["kind"]
    if spec.single_case and len(fig["cases"]) != 1:
        raise ConfigError(
            f"config: figures.{name}.cases lists {len(fig['cases'])} cases; a {kind} figure "
            "draws exactly one"
        )
    if len(fig["cases"]) < spec.min_cases:
        raise ConfigError(
            f"config: figures.{name}.cases lists {len(fig['cases'])} case(s); a {kind} figure "
            f"needs at least {spec.min_cases}"
        )
    if spec.engine_kinds:
        for case in fig["cases"]:
            engine = cases[case]["engine"]
            if engine_spec(engine).kind not in spec.engine_kinds:
                raise ConfigError(
                    f"config: figures.{name} is a {kind} figure of case '{case}', whose engine "
                    f"{engine} has no {kind} profile; a {kind} figure needs a case of "
                    f"engine {' or '.join(engines_of_kind(*spec.engine_kinds))}"
                )


def _check_chute_theory(config: Mapping, name: str) -> None:
    from theory._inputs import NU_EOS_MAX, require_inclination

    fig = config["chute_theory"][name]
    where = f"chute_theory.{name}"
    _library_check(
        f"{where}.beta_deg", lambda b: require_inclination("chute", b), {"b": fig["beta_deg"]}
    )
    if not fig["z_min"] < fig["z_max"]:
        raise ConfigError(
            f"config: {where}.z_min = {fig['z_min']} R1 is not below {where}.z_max = "
            f"{fig['z_max']} R1"
        )
    if not 0.0 < fig["nu0"] < NU_EOS_MAX:
        raise ConfigError(
            f"config: {where}.nu0 = {fig['nu0']} is outside (0, {NU_EOS_MAX}), the fluid range "
            "of the equation of state"
        )
    z = np.linspace(min(fig["z_min"], fig["z0"]), max(fig["z_max"], fig["z0"]), 2001)
    coef = np.asarray(fig["temperature_coefficients"], dtype=float)
    t_min = float(np.polynomial.polynomial.polyval(z, coef).min())
    if not t_min > 0.0:
        raise ConfigError(
            f"config: {where}.temperature_coefficients = {coef.tolist()} give T = {t_min:.3g} "
            f"<= 0 on [{z[0]:g}, {z[-1]:g}] R1; the temperature must stay positive"
        )


def _check_closures(config: Mapping) -> None:
    """The closures the configuration names, against their table (:data:`theory.closures.CLOSURES`:
    ``dynamics.closure`` and the theory-only chute figures solve with the kernels' closures)."""
    from theory import closures

    named = {"dynamics.closure": config.get("dynamics", {}).get("closure")}
    for name, fig in config["chute_theory"].items():
        named[f"chute_theory.{name}.closure"] = fig.get("closure")
    for where, closure in named.items():
        if closure is not None:
            _library_check(where, lambda c: closures.get(c, kernel=True), {"c": closure})


def check_config(config: Mapping, schema: Mapping) -> None:
    """Every check beyond the schema, in order; raise :class:`ConfigError` at the first failure.

    Parameters
    ----------
    config : mapping
        The configuration after schema validation with defaults filled in.
    schema : mapping
        The configuration schema (its engine blocks check the per-case ``settings``).
    """
    check_finite(config)
    for name, (_, origin) in implied_figures(config).items():
        if name in config["figures"]:
            raise ConfigError(
                f"config: {name} named under both `figures:` and {origin}; figure names must be "
                "unique"
            )
    for name in config["figures"]:
        _check_figure(config, name)
    # resources before any job: bins the binning allocates, budgets, then each case's frames
    _check_profile_bins(config)
    _check_engine_budgets(config)
    for name, case in config["cases"].items():
        try:
            _check_case(config, schema, name)
        except ConfigError as err:
            if "sweep" not in case:
                raise
            point = ", ".join(f"{k} = {v}" for k, v in case["sweep"]["point"].items())
            raise ConfigError(
                f"{err} (case generated by sweeps.{case['sweep']['name']} at {point})"
            ) from None
    for name in config["chute_theory"]:
        _check_chute_theory(config, name)
    _check_closures(config)
    _check_regime_maps(config)
