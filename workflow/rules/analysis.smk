# Predictions vs observations (spharm_mech.stages.analysis, .compare): per sample and scenario, the
# predicted flow and a-p anisotropy of the last gamma step; synthetic tracks/cells for the
# synthetic sample (from a *different* run than the one they are compared with); the
# comparison with those and with the tracks/cells files of the samples table; and per
# sample a small symmetry study (paper Fig. 4).


rule predict:
    input:
        reference="results/{sample}/{scenario}/activity.shp3",
        deformed=lambda wildcards: final_step_shape(
            wildcards.sample, wildcards.scenario
        ),
    output:
        fields="results/{sample}/{scenario}/predict/fields.csv",
        indicators="results/{sample}/{scenario}/predict/indicators.json",
        flow=report(
            "results/{sample}/{scenario}/predict/flow.png",
            caption="../report/predict_flow.rst",
            category="Predictions",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "figure": "predicted flow",
            },
        ),
        anisotropy=report(
            "results/{sample}/{scenario}/predict/anisotropy.png",
            caption="../report/predict_anisotropy.rst",
            category="Predictions",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "figure": "predicted anisotropy",
            },
        ),
    log:
        "results/logs/{sample}/predict_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/predict_{scenario}.tsv"
    shadow:
        "minimal"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        analysis=config["analysis"],
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/predict.py"


rule synthetic_observations:
    input:
        reference="results/{sample}/{scenario}/activity.shp3",
        truth=lambda wildcards: synthetic_truth(wildcards.sample, wildcards.scenario),
    output:
        tracks="results/{sample}/{scenario}/observations/synthetic/tracks.csv",
        trackmate="results/{sample}/{scenario}/observations/synthetic/tracks_trackmate.csv",
        cells="results/{sample}/{scenario}/observations/synthetic/cells.csv",
        truth="results/{sample}/{scenario}/observations/synthetic/truth.json",
    log:
        "results/logs/{sample}/synthetic_observations_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/synthetic_observations_{scenario}.tsv"
    shadow:
        "minimal"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        observations=config["observations"],
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/synthetic_observations.py"


rule compare_tracks:
    input:
        unpack(lambda wildcards: observation_inputs(wildcards, "tracks")),
        reference="results/{sample}/{scenario}/activity.shp3",
        deformed=lambda wildcards: final_step_shape(
            wildcards.sample, wildcards.scenario
        ),
    output:
        metrics=report(
            "results/{sample}/{scenario}/compare/{source}/tracks/metrics.csv",
            caption="../report/compare_tracks_metrics.rst",
            category="Comparison",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "source": "{source}",
                "table": "flow metrics",
            },
        ),
        points="results/{sample}/{scenario}/compare/{source}/tracks/points.csv",
        report="results/{sample}/{scenario}/compare/{source}/tracks/report.json",
        regions=track_figure("regions"),
        flow=track_figure("flow"),
        speed_histograms=track_figure("speed_histograms"),
        rose=track_figure("rose"),
        observed_interpolated=track_figure("observed_interpolated"),
    log:
        "results/logs/{sample}/compare_tracks_{scenario}_{source}.log",
    benchmark:
        "results/benchmarks/{sample}/compare_tracks_{scenario}_{source}.tsv"
    shadow:
        "minimal"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        compare=config["compare"],
        dt=config["analysis"]["dt"],
        # the samples table's tracks_* columns: how to read the sample's own tracks file
        tracks=lambda wildcards: (
            wc.sample_track_options(SAMPLES[wildcards.sample])
            if wildcards.source == "observed"
            else {}
        ),
        # synthetic observations are made in the canonical frame: no registration
        canonical=lambda wildcards: wildcards.source == "synthetic",
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/compare_tracks.py"


rule compare_cells:
    input:
        unpack(lambda wildcards: observation_inputs(wildcards, "cells")),
        reference="results/{sample}/{scenario}/activity.shp3",
        deformed=lambda wildcards: final_step_shape(
            wildcards.sample, wildcards.scenario
        ),
    output:
        metrics=report(
            "results/{sample}/{scenario}/compare/{source}/cells/metrics.csv",
            caption="../report/compare_cells_metrics.rst",
            category="Comparison",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "source": "{source}",
                "table": "anisotropy metrics",
            },
        ),
        cells="results/{sample}/{scenario}/compare/{source}/cells/cells.csv",
        report="results/{sample}/{scenario}/compare/{source}/cells/report.json",
        anisotropy=report(
            "results/{sample}/{scenario}/compare/{source}/cells/anisotropy.png",
            caption="../report/compare_cells.rst",
            category="Comparison",
            subcategory="{scenario}",
            labels={
                "sample": "{sample}",
                "scenario": "{scenario}",
                "source": "{source}",
                "figure": "cell anisotropy",
            },
        ),
    log:
        "results/logs/{sample}/compare_cells_{scenario}_{source}.log",
    benchmark:
        "results/benchmarks/{sample}/compare_cells_{scenario}_{source}.tsv"
    shadow:
        "minimal"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        compare={k: config["compare"][k] for k in ("max_distance", "n_boot", "seed")},
        # synthetic observations are made in the canonical frame: no registration
        canonical=lambda wildcards: wildcards.source == "synthetic",
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/compare_cells.py"


rule symmetry_study:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        simulation="results/{sample}/symmetry/simulation.yaml",
        replicates="results/{sample}/symmetry/replicates.csv",
        summary=report(
            "results/{sample}/symmetry/summary.csv",
            caption="../report/symmetry_summary.rst",
            category="Symmetry study",
            labels={"sample": "{sample}", "table": "summary"},
        ),
        summary_json="results/{sample}/symmetry/summary.json",
        figure=report(
            "results/{sample}/symmetry/symmetry.png",
            caption="../report/symmetry.rst",
            category="Symmetry study",
            labels={"sample": "{sample}", "figure": "posterior flow"},
        ),
    log:
        "results/logs/{sample}/symmetry_study.log",
    benchmark:
        "results/benchmarks/{sample}/symmetry_study.tsv"
    shadow:
        "minimal"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=120,
    params:
        # the study's parameters (enabled and scenario choose whether and with what)
        symmetry={
            k: v
            for k, v in config["symmetry"].items()
            if k not in ("enabled", "scenario")
        },
        dt=config["analysis"]["dt"],
        scenario=symmetry_scenario(),
        # the scenario's mechanics, as its simulate job gets them (not its output: the
        # study starts as soon as the shape exists, alongside the simulations)
        simulation=scenario_params(symmetry_scenario()),
        version=PACKAGE_VERSION,
    script:
        "../scripts/symmetry_study.py"
