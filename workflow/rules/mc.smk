# Monte Carlo sedimentation of a binary hard-sphere mixture (theory.md §6).


rule simulate_mc:
    output:
        frames=f"{OUT}/{{case}}/mc/frames.dump",
        meta=f"{OUT}/{{case}}/mc/simulation.json",
    log:
        "logs/simulate_mc/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/simulate_mc/{{case}}.tsv"
    params:
        run=lambda wc: mc_run(wc.case),
    threads: 1
    script:
        "../scripts/simulate_mc.py"
