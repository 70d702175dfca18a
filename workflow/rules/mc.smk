# Monte Carlo sedimentation of a binary hard-sphere mixture (docs/theory.md §6).


rule simulate_mc:
    output:
        frames=f"{OUT}/{{case}}/mc/frames.dump",
        meta=f"{OUT}/{{case}}/mc/simulation.json",
    log:
        "logs/simulate_mc/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/simulate_mc/{{case}}.tsv"
    params:
        engine="mc",
        run=lambda wc: engine_run(wc.case),
        # the engine's own directory (frames so far, checkpoint, convergence history): not an
        # output, so a killed or budget-limited run continues from it
        workdir=lambda wc: f"{OUT}/{wc.case}/mc/run",
        gate=gate_settings(),
    threads: 1
    resources:
        runtime=sim_runtime,
    script:
        "../scripts/simulate.py"
