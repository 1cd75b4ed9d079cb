# lunarnav: reproduction of NASA/TM-2006-214354 (Welch & Connolly 2006) as a Snakemake study.
# Run: snakemake --cores 2      Report: snakemake --report results/report.html
from snakemake.utils import min_version

min_version("9.0")


# duplicate keys and runaway nesting of the configuration files refused in one line, before
# Snakemake reads config/config.yaml (lunarnav.study.yaml_loader)
include: "workflow/rules/yaml_guard.smk"


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


# common.smk validates the config against workflow/schemas/config.schema.yaml (one-line
# errors before any job runs) and resolves the scenarios.
include: "workflow/rules/common.smk"
include: "workflow/rules/tracks.smk"
include: "workflow/rules/noise.smk"
include: "workflow/rules/propagate.smk"
include: "workflow/rules/cube.smk"
include: "workflow/rules/lincov.smk"
include: "workflow/rules/budget.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/archive.smk"
include: "workflow/rules/sweeps.smk"
include: "workflow/rules/allan.smk"
include: "workflow/rules/sky.smk"
include: "workflow/rules/aiding.smk"
include: "workflow/rules/published.smk"
include: "workflow/rules/sites.smk"


rule all:
    default_target: True
    input:
        all_outputs(),
        SWEEP_OUTPUTS,
        sky_outputs(),
        AIDING_OUTPUTS,
        PUBLISHED_OUTPUTS,
        SITES_OUTPUTS,
