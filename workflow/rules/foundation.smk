# Foundation stages: the synthetic embryo, its measurements and a ParaView mesh.


rule synthetic_embryo:
    output:
        shape="results/synthetic/embryo.shp3",
        sidecar="results/synthetic/embryo.shp3.json",
        nuclei="results/synthetic/nuclei.csv",
    log:
        "results/logs/synthetic_embryo.log",
    benchmark:
        "results/benchmarks/synthetic_embryo.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        lmax=config["synthetic"]["lmax"],
        n_nuclei=config["synthetic"]["n_nuclei"],
        seed=config["synthetic"]["seed"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/synthetic_embryo.py"


rule measure_shape:
    input:
        shape="results/{sample}/embryo.shp3",
    output:
        table="results/{sample}/measurements.csv",
    log:
        "results/logs/measure_{sample}.log",
    benchmark:
        "results/benchmarks/measure_{sample}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        version=PACKAGE_VERSION,
    script:
        "../scripts/measure_shape.py"


rule export_mesh:
    input:
        shape="results/{sample}/embryo.shp3",
    output:
        mesh="results/{sample}/embryo.vtk",
    log:
        "results/logs/export_{sample}.log",
    benchmark:
        "results/benchmarks/export_{sample}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        level=config["export"]["level"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/export_mesh.py"
