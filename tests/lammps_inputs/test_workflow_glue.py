"""One tiny DEM case through DEMEngine and the chunk check of lammps_inputs.workflow.

A 400-grain chute with stages of a few sqrt(d/g) (~2e4 steps, a few seconds): inserted counts,
frames, the engine record, a LAMMPS error, the base beads' size, and the chunk cross-check in
both directions (passes on the real run, fails on a perturbed table). Resume after a kill and
changed settings are tested in test_engine.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.observables.profiles import bin_profiles
from analysis.reading.reader import read_frames
from lammps_inputs.chunks import read_chunk_file
from lammps_inputs.engine import DEMEngine
from lammps_inputs.run import LammpsError
from lammps_inputs.workflow import ChunkCheckError, check_chunk_profiles

RHO = 0.5
#: The dem: block of the config with short stages (lj units d, sqrt(d/g)), plus a case.
RUN = {
    "seed": 5,
    "n1": 200,
    "n2": 200,
    "radius_ratio": 1.0,
    "density_ratio": RHO,
    "beta_deg": 24.0,
    "model": "hooke",
    "k_n": 1.0e4,
    "e": 0.7,
    "mu": 0.5,
    "kt_ratio": 0.8,
    "v_ref": None,
    "lx": 14.0,
    "ly": 10.0,
    "kick_angle": 30.0,
    "t_settle": 1.0,
    "t_kick": 1.0,
    "t_flow": 2.0,
    "t_production": 3.0,
    "dump_interval": 0.1,
    "sample_interval": 0.02,  # five samples per chunk block: the check is statistical
    "restart_interval": 1.0,
    "steps_per_contact": 50.0,
    "mpi_ranks": 1,
    "omp_threads": 1,
}


def run_case(d: Path, **over):
    """The engine advanced to the end of ``t_production``; its record written to d."""
    settings = {**RUN, **over, "bin_width": 0.5}
    eng = DEMEngine.open(settings, d / "run", log_path=d / "logs" / "lammps.log")
    eng.advance(eng.end_kick * eng.dt + settings["t_flow"] + settings["t_production"])
    meta = eng.finalize()
    (d / "simulation.json").write_text(json.dumps(meta, default=str))
    return eng, meta


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("dem")
    eng, meta = run_case(d)
    return d, eng, meta


def test_record_counts_and_frames(tiny):
    d, eng, meta = tiny
    on_disk = json.loads((d / "simulation.json").read_text())
    det = on_disk["details"]
    assert det["inserted"] == {"n1": 200, "n2": 200, "base": meta["details"]["inserted"]["base"]}
    assert on_disk["parameters"]["beta_deg"] == 24.0 and on_disk["seed"] == 5
    assert "20" in on_disk["versions"]["lammps"]  # a release year
    # dt = shortest contact time / 50 (docs/theory.md §8: dt <= t_c/50); the table shows it
    assert min(p["steps_per_contact"] for p in det["contact_table"]) == pytest.approx(50.0)
    # base plane of a pile base with d = 1 beads cut at 1 d: 1 d = 2 R1; bead centres below
    # it and at least one radius (1 R1 = d/2) above the flat floor
    assert on_disk["z_origin"] * on_disk["length_scale"] == pytest.approx(2.0)
    assert det["z_origin_R1"] == pytest.approx(2.0)
    assert 0.5 - 1e-6 <= det["base_top_centre"] <= on_disk["z_origin"] + 1e-9
    # the LAMMPS log is the file passed in (the input appends to it)
    log = (d / "logs" / "lammps.log").read_text()
    assert "CHUTE_DONE" in log and "inserted: 200 type 1 (expected 200)" in log

    # frames every block from the release at t = 0 to the end of the production
    frames = list(read_frames(eng.frames_path, length_scale=2.0, velocity_scale=math.sqrt(2)))
    steps = det["steps"]
    assert [f.step for f in frames] == list(range(0, steps["reached"] + 1, steps["dump_every"]))
    assert on_disk["frame_times"] == pytest.approx([f.step * det["dt"] for f in frames])
    t_end = on_disk["time"] - on_disk["analysis_start"]
    assert 5.0 <= t_end < 5.0 + RUN["dump_interval"] + 1e-9  # t_flow + t_production
    for f in frames:
        assert set(np.unique(f.types)) <= {1, 2, 3}
        assert np.count_nonzero(f.types == 1) == 200 and np.count_nonzero(f.types == 2) == 200
    # lengths in R1: the large radius is 1
    assert set(np.round(frames[0].radius[frames[0].types == 1], 9)) == {1.0}
    assert eng.outputs == {"chunks_1": eng.chunk_paths[0], "chunks_2": eng.chunk_paths[1]}


def test_chunk_check_passes_and_catches_a_disagreement(tiny, tmp_path):
    d, eng, rec = tiny
    # a fixed discard (this tiny run is too short for the gate): the frames of the flow
    end_flow = eng.end_kick + eng.step_for(RUN["t_flow"])
    discard = end_flow // eng.block
    z_origin = rec["z_origin"] * rec["length_scale"]
    table = bin_profiles(
        eng.frames_path,
        tmp_path / "p.csv",
        tmp_path / "p.json",
        bin_width=0.5,
        z_max=40.0,
        masses={1: 1.0, 2: RHO},
        n_blocks=5,
        length_scale=2.0,
        velocity_scale=math.sqrt(2),
        discard_frames=discard,
        z_origin=z_origin,
    )
    # number conservation of the dump profiles: sum n_i A dz = N_i (A = 28 x 20 R1^2), less
    # the spheres caught in holes of the base, below the base plane z_origin (not binned)
    used = list(read_frames(eng.frames_path, length_scale=2.0, start=discard))
    for i in (1, 2):
        below = np.mean([np.count_nonzero((f.types == i) & (f.pos[:, 2] < z_origin)) for f in used])
        assert below < 10  # a few of 200 at most
        binned = table[f"n{i}"].sum() * 28.0 * 20.0 * 0.5
        assert binned + below == pytest.approx(200, rel=1e-9)  # 10-digit CSV round trip
    pmeta = json.loads((tmp_path / "p.json").read_text())
    assert pmeta["first_step_used"] == end_flow
    chunks = list(eng.chunk_paths)
    check = check_chunk_profiles(
        chunks,
        tmp_path / "p.csv",
        pmeta,
        rec,
        tmp_path / "check.csv",
        case="tiny",
        masses=(1.0, RHO),
        n_blocks=5,
    )
    assert list(check["column"]) == ["n1", "n2", "ux", "T"]
    assert check["passed"].all() and (check["bins"] >= 5).all()
    # same window: chunk blocks whose five samples all follow the first frame used (the
    # chunk file holds every block from the release, settle and kick included)
    blocks = read_chunk_file(chunks[0]).steps
    lag = 4 * rec["details"]["steps"]["chunk_every"]
    assert blocks[0] < end_flow
    assert check["chunk_blocks_used"].iloc[0] == np.count_nonzero(
        blocks >= pmeta["first_step_used"] + lag
    )
    assert pd.read_csv(tmp_path / "check.csv")["passed"].all()
    # a window that ends before the run: chunk blocks after its last frame are not compared
    early = {**pmeta, "last_step_used": int(blocks[-6])}
    short = check_chunk_profiles(
        chunks, tmp_path / "p.csv", early, rec, case="tiny", masses=(1.0, RHO), n_blocks=5
    )
    assert short["chunk_blocks_used"].iloc[0] == check["chunk_blocks_used"].iloc[0] - 5
    # a record without the chunk layout is refused, naming the fields
    with pytest.raises(ValueError, match="details.steps"):
        check_chunk_profiles(
            chunks,
            tmp_path / "p.csv",
            pmeta,
            {"details": {}},
            case="tiny",
            masses=(1.0, RHO),
            n_blocks=5,
        )

    # bins that do not coincide (profiles binned from a base plane a quarter bin higher)
    # cannot be compared bin by bin: refused, not interpolated
    shifted = {**pmeta, "z_origin": pmeta["z_origin"] + 0.125}
    with pytest.raises(ChunkCheckError, match="do not coincide"):
        check_chunk_profiles(
            chunks, tmp_path / "p.csv", shifted, rec, case="tiny", masses=(1.0, RHO), n_blocks=5
        )

    # a profile table 30 % too dense in species 1 must fail, naming the case and the column
    bad = pd.read_csv(tmp_path / "p.csv")
    bad["n1"] *= 1.3
    bad.to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(ChunkCheckError, match=r"case tiny: .*n1: \|z\|"):
        check_chunk_profiles(
            chunks,
            tmp_path / "bad.csv",
            pmeta,
            rec,
            case="tiny",
            masses=(1.0, RHO),
            n_blocks=5,
        )


def test_lammps_error_surfaces_its_message(tmp_path):
    # a directory where LAMMPS must write its first restart file
    (tmp_path / "run" / "restart.a").mkdir(parents=True)
    with pytest.raises(LammpsError, match="Cannot open restart file restart.a") as err:
        run_case(tmp_path, t_settle=2.0)
    assert err.value.log_path == str(tmp_path / "logs" / "lammps.log")
    assert not (tmp_path / "simulation.json").exists()


def test_base_diameter_reaches_the_input(tmp_path):
    # dem.base_diameter: beads of d/2 instead of the equal-size default d; the base plane (the
    # cut of the settled pile at one bead diameter) drops from 2 R1 to 1 R1
    eng, rec = run_case(tmp_path, base_diameter=0.5, t_flow=0.5, t_production=0.5)
    assert rec["parameters"]["base_diameter"] == 0.5
    assert rec["z_origin"] * rec["length_scale"] == pytest.approx(1.0)
    frames = list(read_frames(eng.frames_path, length_scale=2.0, velocity_scale=math.sqrt(2)))
    base = frames[-1].radius[frames[-1].types == 3]
    assert base.size > 0 and set(np.round(base, 9)) == {0.5}  # radius d/4 = 0.5 R1
    assert "base_diameter" in (tmp_path / "run" / "in.chute").read_text()
