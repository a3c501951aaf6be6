# Parameter sweeps (config `sweep`; points from workflow/rules/sweep_common.smk): one job per
# point and sample, each simulating the point and writing one table row per gamma step; a
# gather rule makes results/<sample>/sweep/<name>/table.csv, its figures and its verdicts.


rule sweep_point:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        table="results/{sample}/sweep/{sweep}/points/{point}/table.csv",
        run=directory("results/{sample}/sweep/{sweep}/points/{point}/run"),
    log:
        "results/logs/{sample}/sweep_{sweep}_{point}.log",
    benchmark:
        "results/benchmarks/{sample}/sweep_{sweep}_{point}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: config["threads"]["simulate"]
    resources:
        mem_mb=4000,
        runtime=240,
    params:
        simulation=lambda wildcards: sweep_point(wildcards)["simulation"],
        labels=sweep_labels,
        dt=config["analysis"]["dt"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/sweep_point.py"


rule sweep_gather:
    input:
        tables=sweep_tables,
    output:
        table=report(
            "results/{sample}/sweep/{sweep}/table.csv",
            caption="../report/sweep_table.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sample": "{sample}", "sweep": "{sweep}", "table": "points"},
        ),
        heatmap=report(
            "results/{sample}/sweep/{sweep}/heatmap.png",
            caption="../report/sweep_heatmap.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={
                "sample": "{sample}",
                "sweep": "{sweep}",
                "figure": "furrow depth map",
            },
        ),
        depth=report(
            "results/{sample}/sweep/{sweep}/depth_vs_width.png",
            caption="../report/sweep_depth.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={
                "sample": "{sample}",
                "sweep": "{sweep}",
                "figure": "furrow depth vs active area",
            },
        ),
        verdict=report(
            "results/{sample}/sweep/{sweep}/verdict.txt",
            caption="../report/sweep_verdict.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sample": "{sample}", "sweep": "{sweep}", "table": "verdicts"},
        ),
    log:
        "results/logs/{sample}/sweep_gather_{sweep}.log",
    benchmark:
        "results/benchmarks/{sample}/sweep_gather_{sweep}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        axes=lambda wildcards: SWEEPS[wildcards.sweep]["axes"],
        plot=lambda wildcards: SWEEPS[wildcards.sweep]["spec"].get("plot") or {},
        version=PACKAGE_VERSION,
    script:
        "../scripts/sweep_gather.py"
