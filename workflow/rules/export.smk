# ParaView meshes (VTK): each sample's shape, each scenario's undeformed shape with its
# activity maps, and every gamma step with the displacement from the undeformed shape.


rule export_shape:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        mesh="results/{sample}/mesh/shape.vtk",
    log:
        "results/logs/{sample}/export_shape.log",
    benchmark:
        "results/benchmarks/{sample}/export_shape.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    params:
        level=config["export"]["level"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/export_mesh.py"


rule export_undeformed:
    input:
        shape="results/{sample}/{scenario}/activity.shp3",
    output:
        mesh="results/{sample}/{scenario}/mesh/undeformed.vtk",
    log:
        "results/logs/{sample}/export_undeformed_{scenario}.log",
    benchmark:
        "results/benchmarks/{sample}/export_undeformed_{scenario}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    params:
        level=config["export"]["level"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/export_mesh.py"


rule export_step:
    input:
        shape="results/{sample}/{scenario}/{step}/shape.shp3",
        reference="results/{sample}/{scenario}/activity.shp3",
    output:
        mesh="results/{sample}/{scenario}/mesh/{step}.vtk",
    log:
        "results/logs/{sample}/export_{scenario}_{step}.log",
    benchmark:
        "results/benchmarks/{sample}/export_{scenario}_{step}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    params:
        level=config["export"]["level"],
        mirror=lambda wildcards: scenario_params(wildcards.scenario)["mirror"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/export_mesh.py"
