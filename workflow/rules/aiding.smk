# 9. Radiometric aiding: per case and track, the navigation architectures
#    (IMU only, radio only, IMU + radio) -> results/aiding/{case}/{track}.nc; per case a
#    summary table and a figure; one plain-language REPORT over all cases.
from lunarnav.study import aiding_config as lacfg

# resolved and checked with the whole study (lunarnav.study.check.check_study)
AIDING_CASES = STUDY.aiding


AIDING_REGEX = "|".join(re.escape(c) for c in AIDING_CASES) or "(?!x)x"
# The targets of rule all: summary table, Markdown and figure of every case, and the REPORT.
AIDING_OUTPUTS = lacfg.output_files(AIDING_CASES)


# One case and track: all architectures (covariance analyses and radio fixes) and the
# Monte Carlo where the case asks for one (on histories replayed from the scenario cube).
rule aiding:
    input:
        cube=lambda w: lacfg.cube_inputs(AIDING_CASES[w.case], w.track),
    output:
        "results/aiding/{case}/{track}.nc",
    log:
        "results/logs/aiding/{case}/{track}.log",
    benchmark:
        "results/benchmarks/aiding/{case}/{track}.tsv"
    wildcard_constraints:
        case=AIDING_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    threads: 2
    resources:
        runtime=job_resource("aiding", "runtime"),
        mem_mb=job_resource("aiding", "mem_mb"),
        cpus_per_task=job_resource("aiding", "cpus_per_task"),
    params:
        code=code_digest("aiding.py"),
        case=lambda w: AIDING_CASES[w.case],
    script:
        "../scripts/aiding.py"


# One case and Monte Carlo track: the simulated measurements of every aided Monte Carlo history
# as they entered the filter (the same seeded streams as rule aiding; a rule of its own, so
# neither job reruns for the other) -> results/aiding/{case}/{track}-observables.nc.
rule observables:
    output:
        "results/aiding/{case}/{track}-observables.nc",
    log:
        "results/logs/observables/{case}/{track}.log",
    benchmark:
        "results/benchmarks/observables/{case}/{track}.tsv"
    wildcard_constraints:
        case=AIDING_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("observables", "runtime"),
        mem_mb=job_resource("observables", "mem_mb"),
        cpus_per_task=job_resource("observables", "cpus_per_task"),
    params:
        code=code_digest("observables.py"),
        case=lambda w: AIDING_CASES[w.case],
    script:
        "../scripts/observables.py"


rule aiding_summary:
    input:
        products=lambda w: lacfg.product_files(AIDING_CASES[w.case]),
        # the case's sensitivity table, if it has one: the scorecard names the single change
        # that breaks its sensor set (docs/aiding.md, mission presets)
        sensitivity=lambda w: lacfg.sensitivity_files({w.case: AIDING_CASES[w.case]}),
    output:
        csv=report(
            "results/aiding/{case}/summary.csv",
            caption="../report/aiding_table.rst",
            category="Aiding",
            subcategory="{case}",
            labels={"case": "{case}", "table": "summary (csv)"},
        ),
        md="results/aiding/{case}/summary.md",
        png=report(
            "results/aiding/{case}/horizontal_3sigma.png",
            caption="../report/aiding_figure.rst",
            category="Aiding",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "horizontal 3-sigma"},
        ),
        scorecard=report(
            "results/aiding/{case}/scorecard.png",
            caption="../report/aiding_scorecard.rst",
            category="Aiding",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "scorecard"},
        ),
        scorecard_csv=report(
            "results/aiding/{case}/scorecard.csv",
            caption="../report/aiding_scorecard_table.rst",
            category="Aiding",
            subcategory="{case}",
            labels={"case": "{case}", "table": "scorecard (csv)"},
        ),
        scorecard_md="results/aiding/{case}/scorecard.md",
    log:
        "results/logs/aiding_summary/{case}.log",
    benchmark:
        "results/benchmarks/aiding_summary/{case}.tsv"
    wildcard_constraints:
        case=AIDING_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("aiding_summary", "runtime"),
        mem_mb=job_resource("aiding_summary", "mem_mb"),
        cpus_per_task=job_resource("aiding_summary", "cpus_per_task"),
    params:
        code=code_digest("aiding_summary.py"),
        case=lambda w: AIDING_CASES[w.case],
    script:
        "../scripts/aiding_summary.py"


# One case with a `sensitivity` key: the covariance analysis of one architecture with each
# assumption changed in turn -> sensitivity.csv/.md (which assumption moves the number).
rule aiding_sensitivity:
    output:
        csv=report(
            "results/aiding/{case}/sensitivity.csv",
            caption="../report/aiding_sensitivity.rst",
            category="Aiding",
            subcategory="{case}",
            labels={"case": "{case}", "table": "sensitivity (csv)"},
        ),
        md="results/aiding/{case}/sensitivity.md",
    log:
        "results/logs/aiding_sensitivity/{case}.log",
    benchmark:
        "results/benchmarks/aiding_sensitivity/{case}.tsv"
    wildcard_constraints:
        case=AIDING_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("aiding_sensitivity", "runtime"),
        mem_mb=job_resource("aiding_sensitivity", "mem_mb"),
        cpus_per_task=job_resource("aiding_sensitivity", "cpus_per_task"),
    params:
        code=code_digest("aiding_sensitivity.py"),
        sensitivity=lambda w: AIDING_CASES[w.case]["sensitivity"],
        variants=lambda w: STUDY.sensitivity[w.case],
    script:
        "../scripts/aiding_sensitivity.py"


rule aiding_report:
    input:
        tables=[f"results/aiding/{c}/summary.csv" for c in AIDING_CASES],
        sensitivity=lacfg.sensitivity_files(AIDING_CASES),
        faults=lacfg.fault_files(AIDING_CASES),
        # the terrain scenarios beside their smooth twins (rule sky_availability), if any
        terrain=["results/sky/terrain-pairs.csv"] if TERRAIN_PAIRS else [],
    output:
        report(
            "results/aiding/REPORT.md",
            caption="../report/aiding_report.rst",
            category="Aiding",
            labels={"report": "what radiometric data buys where"},
        ),
    log:
        "results/logs/aiding_report/aiding_report.log",
    benchmark:
        "results/benchmarks/aiding_report/aiding_report.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("aiding_report", "runtime"),
        mem_mb=job_resource("aiding_report", "mem_mb"),
        cpus_per_task=job_resource("aiding_report", "cpus_per_task"),
    params:
        code=code_digest("aiding_report.py"),
        cases=AIDING_CASES,
        epochs={a: SCENARIOS[a].epoch for a, _ in TERRAIN_PAIRS},
    script:
        "../scripts/aiding_report.py"
