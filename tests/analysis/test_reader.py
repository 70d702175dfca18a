"""Reader tests: round trip through write_frame, real LAMMPS dumps, and damaged files."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.reading.reader import DumpFormatError, count_frames, read_frames, scan_dump
from granseg.frames import Frame, write_frame


def _frames(n_frames=4, n=30, vel=True, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n_frames):
        ids = rng.permutation(np.arange(1, n + 1)) * 3  # unsorted, not contiguous
        types = rng.integers(1, 4, n)  # types change between frames
        radius = np.where(types == 1, 1.0, 0.7)
        pos = rng.uniform([-5, -5, 0], [5, 5, 20], (n, 3))
        v = rng.normal(size=(n, 3)) if vel else None
        out.append(
            Frame(
                step=100 * k,
                box=np.array([[-5.0, 5.0], [-5.0, 5.0], [0.0, 40.0]]),
                ids=ids,
                types=types,
                radius=radius,
                pos=pos,
                vel=v,
            )
        )
    return out


def _write(path, frames, boundary="pp pp ff"):
    with open(path, "w") as fh:
        for f in frames:
            write_frame(fh, f, boundary=boundary)
    return path


def test_round_trip_sorted_by_id_with_velocities_and_scales(tmp_path):
    frames = _frames()
    path = _write(tmp_path / "f.dump", frames)
    assert count_frames(path) == len(frames)
    for scale_l, scale_v in ((1.0, 1.0), (2.0, np.sqrt(2.0))):
        got = list(read_frames(path, length_scale=scale_l, velocity_scale=scale_v))
        assert len(got) == len(frames)
        for f, g in zip(frames, got, strict=True):
            order = np.argsort(f.ids)
            assert g.step == f.step
            np.testing.assert_array_equal(g.ids, f.ids[order])
            np.testing.assert_array_equal(g.types, f.types[order])
            # write_frame keeps 10 significant digits: relative round-off 5e-10 of each value
            np.testing.assert_allclose(g.pos, scale_l * f.pos[order], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(g.radius, scale_l * f.radius[order], rtol=1e-9)
            np.testing.assert_allclose(g.vel, scale_v * f.vel[order], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(g.box, scale_l * f.box, rtol=1e-12)
            assert g.pos.dtype == np.float64 and g.vel.dtype == np.float64


def test_slicing_and_no_velocities(tmp_path):
    frames = _frames(n_frames=7, vel=False)
    path = _write(tmp_path / "mc.dump", frames)
    got = list(read_frames(path, start=1, stop=6, step=2))
    assert [g.step for g in got] == [f.step for f in frames[1:6:2]]
    assert all(g.vel is None for g in got)
    assert list(read_frames(path, start=7)) == []


def test_shrink_wrapped_bounds_keep_absolute_positions(tmp_path):
    # MDAnalysis translates positions to the box origin; a shrink-wrapped zlo changes per frame
    frames = _frames(n_frames=3)
    for k, f in enumerate(frames):
        f.box = np.array([[-5.0, 5.0], [-5.0, 5.0], [f.pos[:, 2].min() - k, 30.0 + k]])
    path = _write(tmp_path / "s.dump", frames, boundary="pp pp fs")
    idx = scan_dump(path)
    assert idx.boundary == ["pp pp fs"] * 3
    for f, g in zip(frames, read_frames(path), strict=True):
        order = np.argsort(f.ids)
        np.testing.assert_allclose(g.pos[:, 2], f.pos[order, 2], rtol=1e-9)
        np.testing.assert_allclose(g.box, f.box, rtol=1e-9)


def _lmp() -> str | None:
    exe = Path(sys.executable).parent / "lmp"
    return str(exe) if exe.exists() else shutil.which("lmp")


LAMMPS_INPUT = """units lj
atom_style sphere
boundary p p {zflag}
region box block 0 5 0 5 0 5
create_box 2 box
create_atoms 1 random 40 123 NULL overlap 1.0 maxtry 100
set type 1 diameter 1.0
set group all type/fraction 2 0.5 7
set type 2 diameter 0.7
velocity all create 1.0 4
pair_style granular
pair_coeff * * hooke 1000.0 0.7 tangential linear_history 800 0.0 0.5 damping coeff_restitution
comm_modify vel yes
fix 1 all nve/sphere
timestep 0.001
dump d all custom 5 {dump} id type radius x y z vx vy vz
run 10
"""


def _naive_parse(path):
    """Obvious reference parser: every frame's atom table, sorted by id, and its box."""
    lines = Path(path).read_text().splitlines()
    n = int(lines[3])
    out = []
    for s in range(0, len(lines), n + 9):
        box = np.array([[float(v) for v in lines[s + 5 + d].split()] for d in range(3)])
        table = np.array([[float(v) for v in ln.split()] for ln in lines[s + 9 : s + 9 + n]])
        out.append((box, table[np.argsort(table[:, 0])]))
    return out


@pytest.mark.skipif(_lmp() is None, reason="LAMMPS `lmp` not installed")
@pytest.mark.parametrize("zflag", ["f", "s"])
def test_real_lammps_dump_unsorted_and_shrink_wrapped(tmp_path, zflag):
    dump = tmp_path / "run.dump"
    (tmp_path / "in.run").write_text(LAMMPS_INPUT.format(zflag=zflag, dump=dump.name))
    subprocess.run(
        [_lmp(), "-in", "in.run", "-log", "none", "-screen", "none"],
        cwd=tmp_path,
        check=True,
        timeout=60,
    )
    raw = dump.read_text().splitlines()
    assert raw[4].split()[-1] == ("ff" if zflag == "f" else "ss")
    ids_in_file = [int(ln.split()[0]) for ln in raw[9:49]]
    assert ids_in_file != sorted(ids_in_file)  # LAMMPS writes atoms unsorted
    ref = _naive_parse(dump)
    got = list(read_frames(dump, length_scale=2.0, velocity_scale=np.sqrt(2.0)))
    assert len(got) == len(ref) == 3
    for (box, t), g in zip(ref, got, strict=True):
        np.testing.assert_array_equal(g.ids, t[:, 0])
        np.testing.assert_array_equal(g.types, t[:, 1])
        # diameter units -> R1 units: z_bar = 2 z/d, v_bar = sqrt(2) v/sqrt(g d) (docs/theory.md §0)
        np.testing.assert_allclose(g.radius, 2 * t[:, 2], rtol=1e-12)
        np.testing.assert_allclose(g.pos, 2 * t[:, 3:6], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g.vel, np.sqrt(2) * t[:, 6:9], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g.box, 2 * box, rtol=1e-12)
        assert set(np.unique(g.radius)) == {1.0, 0.7}


def _damaged(tmp_path, how):
    path = _write(tmp_path / f"{how}.dump", _frames(n_frames=3, n=10))
    lines = path.read_text().splitlines(keepends=True)
    per = 10 + 9
    if how == "truncated_frame":
        lines = lines[: 2 * per + 12]  # frame 2 has 3 of 10 atom lines
    elif how == "truncated_line":
        lines[-1] = lines[-1][:7]  # killed in the middle of a write
    elif how == "bad_number":
        fields = lines[per + 9 + 4].split()
        fields[4] = "1.2.3"
        lines[per + 9 + 4] = " ".join(fields) + "\n"  # frame 1, atom line 5 = file line 33
    elif how == "short_line":
        lines[per + 9 + 6] = "7 1 1.0\n"  # frame 1, atom line 7 = file line 35
    elif how == "atom_count":
        lines[per + 3] = "11\n"
    elif how == "no_radius":
        for s in range(0, len(lines), per):
            lines[s + 8] = lines[s + 8].replace(" radius", "")
    path.write_text("".join(lines))
    return path


@pytest.mark.parametrize(
    "how, frame, line, words",
    [
        ("truncated_frame", 2, 51, "truncated"),
        ("truncated_line", 2, 57, "middle of a line"),
        ("bad_number", 1, 33, "malformed atom line"),
        ("short_line", 1, 35, "malformed atom line"),
        ("atom_count", 1, 23, "number of atoms changes"),
        ("no_radius", 0, 9, "required columns"),
    ],
)
def test_damaged_dump_names_file_frame_line_and_remedy(tmp_path, how, frame, line, words):
    path = _damaged(tmp_path, how)
    with pytest.raises(DumpFormatError) as err:
        list(read_frames(path))
    msg = str(err.value)
    assert str(path) in msg and words in msg and "rerun" in msg
    assert err.value.frame == frame and err.value.line == line
    assert f"frame {frame}, line {line}" in msg


def test_non_finite_values_and_empty_file(tmp_path):
    frames = _frames(n_frames=2, n=5)
    frames[1].pos[2, 2] = np.nan
    path = _write(tmp_path / "nan.dump", frames)
    with pytest.raises(DumpFormatError, match="non-finite"):
        list(read_frames(path))
    empty = tmp_path / "empty.dump"
    empty.write_text("")
    with pytest.raises(DumpFormatError, match="empty"):
        count_frames(empty)


# --- the parse cache: frames parsed once, reused while the dump's bytes are unchanged ----------


def _same_frames(a, b, exact=True):
    assert len(a) == len(b)
    for f, g in zip(a, b, strict=True):
        assert f.step == g.step
        for name in ("ids", "types", "radius", "pos", "vel", "box"):
            x, y = getattr(f, name), getattr(g, name)
            if x is None or y is None:
                assert x is None and y is None
            elif exact:
                np.testing.assert_array_equal(x, y)
                assert x.dtype == y.dtype
            else:
                np.testing.assert_allclose(x, y, rtol=1e-14, atol=0)


@pytest.mark.parametrize("vel", [True, False])
def test_parse_cache_gives_the_parsed_frames_without_mdanalysis(tmp_path, monkeypatch, vel):
    import MDAnalysis

    from analysis.reading.reader import cache_is_current, write_frame_cache

    path = _write(tmp_path / "f.dump", _frames(n_frames=6, vel=vel))
    parsed = list(read_frames(path, length_scale=2.0, velocity_scale=np.sqrt(2.0)))
    assert not cache_is_current(path)
    write_frame_cache(path, parsed, length_scale=2.0, velocity_scale=np.sqrt(2.0))
    assert cache_is_current(path)

    def no_parse(*args, **kwargs):
        raise AssertionError("the dump was parsed although its cache is current")

    monkeypatch.setattr(MDAnalysis, "Universe", no_parse)
    _same_frames(list(read_frames(path, length_scale=2.0, velocity_scale=np.sqrt(2.0))), parsed)
    sliced = list(read_frames(path, 2.0, np.sqrt(2.0), start=1, stop=6, step=2))
    _same_frames(sliced, parsed[1:6:2])
    monkeypatch.undo()
    # other units: rescaled from the cache, equal to a parse in those units to round-off
    cache = tmp_path / "f.dump.parsed.npz"
    cache.rename(tmp_path / "keep.npz")
    unscaled = list(read_frames(path))
    (tmp_path / "keep.npz").rename(cache)
    _same_frames(list(read_frames(path)), unscaled, exact=False)


def test_parse_cache_is_ignored_when_the_dump_changed_or_the_cache_is_damaged(tmp_path):
    from analysis.reading.reader import cache_is_current, write_frame_cache

    frames = _frames(n_frames=5)
    path = _write(tmp_path / "f.dump", frames[:4])
    write_frame_cache(path, list(read_frames(path)))
    with open(path, "a") as fh:  # the run went on: one more frame
        write_frame(fh, frames[4])
    assert not cache_is_current(path)
    assert [f.step for f in read_frames(path)] == [0, 100, 200, 300, 400]
    (tmp_path / "f.dump.parsed.npz").write_bytes(b"not an npz archive")
    with pytest.warns(UserWarning, match="unreadable parse cache ignored"):
        assert len(list(read_frames(path))) == 5
    (tmp_path / "f.dump.parsed.npz").unlink()
    with pytest.raises(ValueError, match="4 frames given for a dump of 5"):
        write_frame_cache(path, list(read_frames(path))[:4])


@pytest.mark.parametrize("vel", [True, False])
def test_write_frame_writes_the_bytes_of_numpy_savetxt(vel):
    import io

    frame = _frames(n_frames=1, n=57, vel=vel, seed=3)[0]
    frame.pos[0] = [1e-12, -3.5e7, 0.0]  # exponent and sign formats
    got = io.StringIO()
    write_frame(got, frame, boundary="pp pp fm")
    cols = [frame.ids[:, None], frame.types[:, None], frame.radius[:, None], frame.pos]
    cols += [frame.vel] if vel else []
    ref = io.StringIO()
    ref.write(f"ITEM: TIMESTEP\n{frame.step}\nITEM: NUMBER OF ATOMS\n{len(frame.ids)}\n")
    ref.write("ITEM: BOX BOUNDS pp pp fm\n")
    ref.write("".join(f"{lo:.10g} {hi:.10g}\n" for lo, hi in frame.box))
    ref.write("ITEM: ATOMS id type radius x y z" + (" vx vy vz" if vel else "") + "\n")
    data = np.column_stack([np.asarray(c, dtype=float) for c in cols])
    np.savetxt(ref, data, fmt=["%d", "%d"] + ["%.10g"] * (data.shape[1] - 2))
    assert got.getvalue() == ref.getvalue()


def test_load_frames_parses_once_and_leaves_the_cache(tmp_path, monkeypatch):
    import MDAnalysis

    from analysis.reading.reader import cache_is_current, load_frames

    path = _write(tmp_path / "f.dump", _frames(n_frames=4))
    first = load_frames(path, 2.0, np.sqrt(2.0))
    _same_frames(first, list(read_frames(path, 2.0, np.sqrt(2.0))))
    assert cache_is_current(path)

    def no_parse(*args, **kwargs):
        raise AssertionError("parsed again although the cache is current")

    monkeypatch.setattr(MDAnalysis, "Universe", no_parse)
    _same_frames(load_frames(path, 2.0, np.sqrt(2.0)), first)
