# Every case's profiles, theory curves and metadata as one tidy table (granseg.dataset):
# results/dataset/profiles.parquet and its column sidecar profiles.json.


def dataset_files():
    """Files of each case that granseg.dataset.build reads."""
    files = {}
    for name, case in CASES.items():
        engine = case["engine"]
        files[name] = {
            "profiles": f"{OUT}/{name}/profiles.csv",
            "profiles_meta": f"{OUT}/{name}/profiles.json",
            "theory": f"{OUT}/{name}/theory.csv",
            "theory_meta": f"{OUT}/{name}/theory.json",
            "simulation": f"{OUT}/{name}/{engine}/simulation.json",
            # the chute theory's ablation variants (solve_chute_case_theory)
            **(
                {"theory_variants": f"{OUT}/{name}/theory_variants.csv"}
                if engine_spec(engine).kind == "chute"
                else {}
            ),
        }
    return files


def dataset_targets():
    """The dataset and its sidecar (targets for rule all)."""
    return [f"{OUT}/dataset/profiles.parquet", f"{OUT}/dataset/profiles.json"]


rule dataset:
    input:
        [path for files in dataset_files().values() for path in files.values()],
    output:
        parquet=report(
            f"{OUT}/dataset/profiles.parquet",
            caption="../report/dataset.rst",
            category="Dataset",
        ),
        sidecar=report(
            f"{OUT}/dataset/profiles.json",
            caption="../report/dataset.rst",
            category="Dataset",
        ),
    log:
        "logs/dataset.log",
    params:
        cases=dataset_files(),
    script:
        "../scripts/dataset.py"
