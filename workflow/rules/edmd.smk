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
        run=lambda wc: edmd_run(wc.case),
    threads: 1
    script:
        "../scripts/simulate_edmd.py"
