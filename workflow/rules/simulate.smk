# Mechanics: one scenario (activity events + gamma steps) per sample, its step table and
# figures. One simulate rule per scenario (simulate_<scenario>), because the step folders
# it writes (stepNN_gammaG) follow from the scenario's gamma steps.

for _scenario in SCENARIOS:

    rule:
        name:
            f"simulate_{_scenario}"
        input:
            shape="results/{sample}/shape.shp3",
        output:
            summary=f"results/{{sample}}/{_scenario}/summary.json",
            config=f"results/{{sample}}/{_scenario}/simulation.yaml",
            activity=f"results/{{sample}}/{_scenario}/activity.shp3",
            activity_sidecar=f"results/{{sample}}/{_scenario}/activity.shp3.json",
            # what the solver used: mirror-projected reference and the grid arrays
            reference=f"results/{{sample}}/{_scenario}/reference.shp3",
            reference_sidecar=f"results/{{sample}}/{_scenario}/reference.shp3.json",
            solver_grid=f"results/{{sample}}/{_scenario}/solver_grid.npz",
            steps=expand(
                "results/{{sample}}/{scenario}/{step}/{name}",
                scenario=_scenario,
                step=step_names(_scenario),
                name=["shape.shp3", "shape.shp3.json", "summary.json"],
            ),
        log:
            f"results/logs/{{sample}}/simulate_{_scenario}.log",
        benchmark:
            f"results/benchmarks/{{sample}}/simulate_{_scenario}.tsv"
        # a failed or interrupted run leaves nothing behind: the job runs in a shadow
        # folder and only the declared outputs of a successful job reach results/
        shadow:
            "minimal"
        conda:
            "../envs/spharm-mech.yaml"
        threads: config["threads"]["simulate"]
        resources:
            mem_mb=4000,
            runtime=120,
        params:
            simulation=scenario_params(_scenario),
            version=PACKAGE_VERSION,
        script:
            "../scripts/simulate.py"


rule steps_table:
    input:
        summary="results/{sample}/{scenario}/summary.json",
    output:
        table=report(
            "results/{sample}/{scenario}/steps.csv",
            caption="../report/steps.rst",
            category="Mechanics",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "table": "gamma steps",
            },
        ),
    log:
        "results/logs/{sample}/steps_table_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/steps_table_{scenario}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        version=PACKAGE_VERSION,
    script:
        "../scripts/steps_table.py"


rule plot_scenario:
    input:
        activity="results/{sample}/{scenario}/activity.shp3",
        final=lambda wildcards: (
            f"results/{wildcards.sample}/{wildcards.scenario}/"
            f"{step_names(wildcards.scenario)[-1]}/shape.shp3"
        ),
    output:
        activity=report(
            "results/{sample}/{scenario}/figures/activity.png",
            caption="../report/activity.rst",
            category="Mechanics",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "figure": "activity",
            },
        ),
        displacement=report(
            "results/{sample}/{scenario}/figures/displacement.png",
            caption="../report/displacement.rst",
            category="Mechanics",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "figure": "displacement",
            },
        ),
    log:
        "results/logs/{sample}/plot_scenario_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/plot_scenario_{scenario}.tsv"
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
        "../scripts/plot_scenario.py"
