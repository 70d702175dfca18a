"""The dump reader refuses repeated atom ids, steps that do not increase and non-positive radii,
naming the file and the frame (analysis.reading.reader)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.reading.reader import DumpFormatError, read_frames
from granseg.frames import Frame, write_frame


def _frame(step, ids=(1, 2, 3), radius=(1.0, 1.0, 1.0)):
    return Frame(
        step=step,
        box=np.array([[0.0, 10.0], [0.0, 10.0], [0.0, 10.0]]),
        ids=np.array(ids),
        types=np.ones(3, dtype=int),
        radius=np.array(radius),
        pos=np.array([[1.0, 1.0, 1.0], [4.0, 4.0, 4.0], [7.0, 7.0, 7.0]]),
    )


@pytest.mark.parametrize(
    ("frames", "where", "problem"),
    [
        (
            [_frame(1), _frame(2, ids=(1, 2, 2))],
            "frame 1, line 13",
            "atom id 2 appears more than once",
        ),
        ([_frame(5), _frame(3)], "frame 1, line 14", "the time step 3 does not increase"),
        ([_frame(5), _frame(5)], "frame 1, line 14", "the time step 5 does not increase"),
        (
            [_frame(1), _frame(2, radius=(1.0, -1.0, 1.0))],
            "frame 1, line 13",
            "non-positive radius -1",
        ),
        ([_frame(1, radius=(0.0, 1.0, 1.0))], "frame 0, line 1", "non-positive radius 0"),
    ],
    ids=["duplicate-id", "step-backwards", "step-repeated", "negative-radius", "zero-radius"],
)
def test_damage_is_refused_with_file_and_frame(tmp_path, frames, where, problem):
    path = tmp_path / "frames.dump"
    with open(path, "w") as fh:
        for f in frames:
            write_frame(fh, f)
    with pytest.raises(DumpFormatError) as info:
        list(read_frames(path))
    assert str(info.value).startswith(f"{path}, {where}: {problem}")


def test_increasing_steps_and_unique_ids_read(tmp_path):
    path = tmp_path / "frames.dump"
    with open(path, "w") as fh:
        for step in (1, 2, 10):
            write_frame(fh, _frame(step, ids=(3, 1, 2)))
    frames = list(read_frames(path))
    assert [f.step for f in frames] == [1, 2, 10]
    assert all(list(f.ids) == [1, 2, 3] for f in frames)  # sorted by id
