# Event-driven MD of inelastic frictionless hard spheres down a rough chute (paper Sec. IV.B.1).


rule simulate_edmd:
    output:
        frames=f"{OUT}/{{case}}/edmd/frames.dump",
        meta=f"{OUT}/{{case}}/edmd/simulation.json",
    log:
        "logs/simulate_edmd/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/simulate_edmd/{{case}}.tsv"
    params:
        engine="edmd",
        run=lambda wc: engine_run(wc.case),
        # the engine's own directory (frames so far, checkpoint, convergence history): not an
        # output, so a killed or budget-limited run continues from it
        workdir=lambda wc: f"{OUT}/{wc.case}/edmd/run",
        gate=gate_settings(),
    threads: 1
    resources:
        runtime=sim_runtime,
    script:
        "../scripts/simulate.py"
