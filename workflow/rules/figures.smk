# Figures of the report: simulation points with error bars under kinetic-theory lines, plus a table
# of the quantitative comparison behind each figure.


rule figure_number_density:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/number_density.rst",
            category="Figures",
            subcategory="{figure}",
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/comparison_table.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure=figures_of_kind("number_density"),
    log:
        "logs/figure_number_density/{figure}.log",
    params:
        figure=figure_params,
    script:
        "../scripts/figure_number_density.py"


rule figure_number_ratio:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/number_ratio.rst",
            category="Figures",
            subcategory="{figure}",
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/comparison_table.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure=figures_of_kind("number_ratio"),
    log:
        "logs/figure_number_ratio/{figure}.log",
    params:
        figure=figure_params,
    script:
        "../scripts/figure_number_ratio.py"


rule figure_volume_fraction:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/volume_fraction.rst",
            category="Figures",
            subcategory="{figure}",
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/comparison_table.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure=figures_of_kind("volume_fraction"),
    log:
        "logs/figure_volume_fraction/{figure}.log",
    params:
        figure=figure_params,
    script:
        "../scripts/figure_volume_fraction.py"


rule figure_temperature:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/temperature.rst",
            category="Figures",
            subcategory="{figure}",
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/comparison_table.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure=figures_of_kind("temperature"),
    log:
        "logs/figure_temperature/{figure}.log",
    params:
        figure=figure_params,
    script:
        "../scripts/figure_temperature.py"
