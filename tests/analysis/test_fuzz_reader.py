"""Property-based fuzzing of the dump reader (analysis.reading.reader.read_frames).

A valid three-frame dump is damaged at random (bytes replaced, inserted or deleted, lines
duplicated, dropped or swapped, the file cut anywhere). Reading it must either give frames that
satisfy the reader's promises (increasing steps, unique ids, positive finite radii) or raise
:class:`DumpFormatError` naming the file; no case may run longer than ``LIMIT_S`` (SIGALRM) or
escape as another exception.
"""

from __future__ import annotations

import io
import os
import signal

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from analysis.reading.reader import DumpFormatError, read_frames
from granseg.frames import Frame, write_frame

LIMIT_S = 10
EXAMPLES = int(os.environ.get("GRANSEG_FUZZ_EXAMPLES", "80"))


def _valid_dump() -> bytes:
    rng = np.random.default_rng(3)
    buf = io.StringIO()
    for step in (100, 200, 300):
        n = 5
        write_frame(
            buf,
            Frame(
                step=step,
                box=np.array([[0.0, 10.0], [0.0, 10.0], [0.0, 20.0]]),
                ids=np.arange(1, n + 1),
                types=np.array([1, 2, 1, 2, 1]),
                radius=np.array([1.0, 0.5, 1.0, 0.5, 1.0]),
                pos=rng.uniform(1.0, 9.0, (n, 3)),
                vel=rng.normal(size=(n, 3)),
            ),
        )
    return buf.getvalue().encode()


VALID = _valid_dump()
BYTES = st.binary(min_size=1, max_size=6) | st.sampled_from(
    [b"\n", b" ", b"-1", b"nan", b"inf", b"ITEM: TIMESTEP\n", b"0", b"e", b"\x00", b"\xff"]
)


@st.composite
def damaged(draw) -> bytes:
    data = bytearray(VALID)
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(
            st.sampled_from(
                ["replace", "insert", "delete", "cut", "dup_line", "drop_line", "swap_lines"]
            )
        )
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "replace":
            chunk = draw(BYTES)
            data[pos : pos + len(chunk)] = chunk
        elif kind == "insert":
            data[pos:pos] = draw(BYTES)
        elif kind == "delete":
            del data[pos : pos + draw(st.integers(1, 40))]
        elif kind == "cut":
            del data[pos:]
        else:
            lines = bytes(data).splitlines(keepends=True)
            if not lines:
                continue
            i = draw(st.integers(0, len(lines) - 1))
            if kind == "dup_line":
                lines.insert(i, lines[i])
            elif kind == "drop_line":
                del lines[i]
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            data = bytearray(b"".join(lines))
    return bytes(data)


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang(f"reading a damaged dump took longer than {LIMIT_S} s")


def test_the_undamaged_dump_reads():
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "frames.dump")
        with open(path, "wb") as fh:
            fh.write(VALID)
        assert [f.step for f in read_frames(path)] == [100, 200, 300]


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(data=damaged())
def test_a_damaged_dump_is_read_or_refused_naming_the_file(tmp_path, data):
    path = tmp_path / "frames.dump"
    path.write_bytes(data)
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(LIMIT_S)
    try:
        frames = list(read_frames(path, length_scale=2.0))
    except DumpFormatError as err:
        event("refused")
        assert str(err).startswith(str(path)), str(err)
        return
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    event(f"read, {len(frames)} frames")
    steps = [f.step for f in frames]
    assert steps == sorted(set(steps))
    for f in frames:
        assert np.unique(f.ids).size == f.ids.size
        assert np.all(f.radius > 0) and np.all(np.isfinite(f.radius))
        assert np.all(np.isfinite(f.pos))
