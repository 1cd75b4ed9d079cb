# Local workflow profile: Snakemake reads profiles/default/ beside the top-level Snakefile
# on every run (unless --workflow-profile none), so a plain `snakemake` is the study on
# this machine's two cores. Command-line options override these values.
cores: 2

# rerun-incomplete: after an interrupted run (SIGKILL, power cut) the jobs that were
# running are rerun instead of stopping with IncompleteFilesException; the stale lock
# and orphaned temporaries are removed when the workflow starts (lunarnav.study.recovery).
# Recovery is therefore the ordinary command: snakemake --cores 2
rerun-incomplete: true

# scheduler: greedy. Snakemake's default (ilp) solves an integer program (CBC, a subprocess)
# each time jobs are to be picked: on this study's ~150 small jobs that costs the main
# process about a quarter of its CPU time, for nothing two cores could use.
scheduler: greedy
