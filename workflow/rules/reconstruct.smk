# Reconstruction: the synthetic embryo (if a sample asks for it), points/mesh -> aligned
# SH shape, its measures and figures.


rule synthetic_embryo:
    output:
        shape="results/{sample}/input/truth.shp3",
        sidecar="results/{sample}/input/truth.shp3.json",
        nuclei="results/{sample}/input/nuclei.csv",
    log:
        "results/logs/{sample}/synthetic_embryo.log",
    benchmark:
        "results/benchmarks/{sample}/synthetic_embryo.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        synthetic=config["synthetic"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/synthetic_embryo.py"


rule reconstruct_shape:
    input:
        unpack(reconstruct_input),
    output:
        shape="results/{sample}/shape.shp3",
        sidecar="results/{sample}/shape.shp3.json",
    log:
        "results/logs/{sample}/reconstruct_shape.log",
    benchmark:
        "results/benchmarks/{sample}/reconstruct_shape.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: config["threads"]["reconstruct"]
    resources:
        mem_mb=3000,
        runtime=30,
    params:
        reconstruct=config["reconstruct"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/reconstruct.py"


rule measure_shape:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        table=report(
            "results/{sample}/measurements.csv",
            caption="../report/measurements.rst",
            category="Shapes",
            labels={"sample": "{sample}", "table": "measurements"},
        ),
    log:
        "results/logs/{sample}/measure_shape.log",
    benchmark:
        "results/benchmarks/{sample}/measure_shape.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        version=PACKAGE_VERSION,
    script:
        "../scripts/measure.py"


rule measure_truth:
    input:
        shape="results/{sample}/input/truth.shp3",
    output:
        table=report(
            "results/{sample}/input/truth_measurements.csv",
            caption="../report/truth.rst",
            category="Shapes",
            labels={"sample": "{sample}", "table": "synthetic truth"},
        ),
    log:
        "results/logs/{sample}/measure_truth.log",
    benchmark:
        "results/benchmarks/{sample}/measure_truth.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        version=PACKAGE_VERSION,
    script:
        "../scripts/measure.py"


rule plot_shape:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        map=report(
            "results/{sample}/figures/map_{field}.png",
            caption="../report/map.rst",
            category="Shapes",
            labels={"sample": "{sample}", "figure": "angular map", "field": "{field}"},
        ),
        view=report(
            "results/{sample}/figures/view3d_{field}.png",
            caption="../report/view3d.rst",
            category="Shapes",
            labels={"sample": "{sample}", "figure": "3D view", "field": "{field}"},
        ),
    log:
        "results/logs/{sample}/plot_shape_{field}.log",
    benchmark:
        "results/benchmarks/{sample}/plot_shape_{field}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        fields=lambda wildcards: [wildcards.field],
        level=config["plot"]["level"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/plot_shape.py"
