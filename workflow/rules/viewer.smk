# Interactive 3D viewer per sample and scenario: one self-contained HTML page (plotly.js
# inline, no server) with the undeformed shape and every gamma step, coloured by any gene
# or activity field, displacement or anisotropy, with flow arrows; linked from the report.


rule viewer:
    input:
        reference="results/{sample}/{scenario}/activity.shp3",
        steps=lambda wildcards: expand(
            "results/{sample}/{scenario}/{step}/shape.shp3",
            sample=wildcards.sample,
            scenario=wildcards.scenario,
            step=step_names(wildcards.scenario),
        ),
    output:
        html=report(
            "results/{sample}/{scenario}/viewer.html",
            caption="../report/viewer.rst",
            category="Mechanics",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "figure": "interactive 3D viewer",
            },
        ),
    log:
        "results/logs/{sample}/viewer_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/viewer_{scenario}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        level=config["plot"]["level"],
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/viewer.py"
