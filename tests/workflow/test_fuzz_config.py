"""Property-based fuzzing of the start-up configuration checks (workflow/config_checks.py).

Any value anywhere in config/test.yaml (numbers, NaN, ±inf, strings, lists, null, nested dicts)
either passes every check or is refused with a :class:`ConfigError` whose message starts with
``config:`` and names a field; no case may take longer than ``LIMIT_S`` (a SIGALRM stops it) or
escape as another exception.
"""

from __future__ import annotations

import importlib.util
import os
import re
import signal
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

_here = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("bad_inputs", _here / "test_bad_inputs.py")
bad_inputs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bad_inputs)

LIMIT_S = 10
#: examples per run; GRANSEG_FUZZ_EXAMPLES=2000 for a long fuzzing run
EXAMPLES = int(os.environ.get("GRANSEG_FUZZ_EXAMPLES", "60"))


def _leaves(obj, path=()):
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _leaves(value, (*path, key))
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            yield from _leaves(value, (*path, i))
    yield path


PATHS = [p for p in _leaves(bad_inputs.BASE) if p]
SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.sampled_from([0, 1, -1, 0.0, 1e-300, 1e300, 0.64, 0.5, 90.0, 2.0]),
    st.text(max_size=8),
    st.none(),
    st.booleans(),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=5,
)
FIELD = re.compile(r"^config: (\(top level\)|extends|[A-Za-z0-9_]+([.\[][^ ]*)?)[ :]")


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang(f"a configuration check ran longer than {LIMIT_S} s")


def _set(cfg, path, value):
    node = cfg
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(edits=st.lists(st.tuples(st.sampled_from(PATHS), VALUES), min_size=1, max_size=3))
def test_every_config_is_accepted_or_refused_with_a_field(edits):
    cfg = bad_inputs.base_config()
    for path, value in edits:
        try:
            _set(cfg, path, value)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier edit replaced the parent
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(LIMIT_S)
    try:
        bad_inputs.validate(cfg)
        event("accepted")
    except bad_inputs.checks.ConfigError as err:
        event("refused")
        assert FIELD.match(str(err)), str(err)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
