"""Shared plumbing of the workflow scripts: the checkout's package, logging, running outside Snakemake.

Every script in this folder is thin: it reads ``snakemake.input/params/output``, calls the
library (:mod:`lunarnav`) once, and writes. It starts with::

    import _helpers

    snakemake = _helpers.prepare(globals(), "tracks")     # the rule this script belongs to

Under Snakemake the ``snakemake`` object is injected and returned as is. Run directly, the
script builds the same object from the workflow itself (:func:`mock_snakemake`, after the
pattern of pypsa-eur's ``mock_snakemake``): the Snakefile is loaded, the rule's job is
instantiated for the wildcards given on the command line, and its input, output, params,
log and threads are taken from it. The params are therefore the rule's, defined once, in
the rule. From the repository root::

    python workflow/scripts/make_track.py scenario=paper track=circle
    python workflow/scripts/maxima.py scenario=paper --configfile my.yaml

A file written by a direct run records no Snakemake version (:func:`under_snakemake`).
"""

from __future__ import annotations

import argparse
import atexit
import errno
import logging
import os
import resource
import sys
import warnings
from pathlib import Path

#: Root of the checkout (or workflow copy) this script belongs to: the Snakefile's folder.
REPO = Path(__file__).resolve().parents[2]


def prepare(namespace, rule):
    """Start of every script: the checkout's package first, the job, its thread cap.

    Call as ``snakemake = _helpers.prepare(globals(), "rule")`` before importing numpy
    or lunarnav.

    Parameters
    ----------
    namespace : dict
        The script's ``globals()`` (holds ``snakemake`` under Snakemake).
    rule : str
        The rule the script belongs to (used when run directly).

    Returns
    -------
    snakemake.script.Snakemake
        The injected object, or :func:`mock_snakemake` of the command line.
    """
    no_huge_pages()
    ensure_package()
    job = namespace.get("snakemake")
    if job is not None:
        limit_threads(job.threads)
        return job
    # Run directly: the thread cap must be set before numba/BLAS load, but the threads
    # are known only from the rule; loading the Snakefile imports the library, so the cap
    # is the machine's until the job exists, then the rule's for what is imported later.
    args = parse_command_line(sys.argv[1:], rule)
    job = mock_snakemake(rule, configfiles=args.configfile, **args.wildcards)
    limit_threads(job.threads)
    return job


def parse_command_line(argv, rule):
    """``WILDCARD=VALUE ... [--configfile FILE ...]`` of a script run directly."""
    parser = argparse.ArgumentParser(
        prog=f"workflow/scripts/{Path(sys.argv[0]).name}",
        description=f"Run the job of rule '{rule}' outside Snakemake, with the rule's input, output, "
        "params, log and threads (the workflow in this checkout is loaded to build them).",
    )
    parser.add_argument(
        "wildcards", nargs="*", metavar="WILDCARD=VALUE", help="e.g. scenario=paper track=circle"
    )
    parser.add_argument(
        "--configfile",
        action="append",
        default=[],
        metavar="FILE",
        help="configuration file(s) merged over config/config.yaml, as snakemake --configfile",
    )
    args = parser.parse_args(argv)
    wildcards = {}
    for item in args.wildcards:
        key, sep, value = item.partition("=")
        if not sep or not key:
            parser.error(f"wildcards must be given as NAME=VALUE, got {item!r}")
        wildcards[key] = value
    args.wildcards = wildcards
    return args


def mock_snakemake(rule, configfiles=(), root=None, **wildcards):
    """The ``snakemake`` object of a rule's job, built from the workflow without running it.

    Parameters
    ----------
    rule : str
        Rule name.
    configfiles : sequence of str
        Extra configuration files (as ``snakemake --configfile``).
    root : path or None
        Folder of the Snakefile (default :data:`REPO`); it is the workflow's working
        directory, so relative paths of the rule are resolved against it.
    **wildcards : str
        The job's wildcards (all wildcards of the rule's output).

    Returns
    -------
    snakemake.script.Snakemake
        ``input``, ``output``, ``log`` (absolute paths), ``params``, ``wildcards``,
        ``threads``, ``resources``, ``config``, ``rule``; plus ``mocked = True``.

    Raises
    ------
    SystemExit
        One line naming the rule and the missing wildcards, if any are missing.
    """
    # Snakemake's API is imported only here: a job under Snakemake does not need it.
    from snakemake.api import SnakemakeApi
    from snakemake.dag import DAG
    from snakemake.jobs import Job
    from snakemake.script import Snakemake
    from snakemake.settings.types import ConfigSettings, DAGSettings, OutputSettings, ResourceSettings

    root = Path(root or REPO).resolve()
    cwd = Path.cwd()
    configfiles = [Path(f).resolve() for f in configfiles]
    for f in configfiles:
        if not f.is_file():
            raise SystemExit(f"--configfile: no such file {f}")
    try:
        with SnakemakeApi(OutputSettings(quiet=None)) as api:
            wapi = api.workflow(
                ResourceSettings(cores=os.cpu_count() or 1),
                ConfigSettings(configfiles=configfiles),
                snakefile=root / "Snakefile",
                workdir=root,
            )
            workflow = wapi._workflow  # the loaded Snakefile (rules, config, functions)
            workflow.dag_settings = DAGSettings(rerun_triggers=[])
            try:
                r = workflow.get_rule(rule)
            except Exception:
                raise SystemExit(f"no rule {rule!r} in {root / 'Snakefile'}") from None
            missing = sorted(set(r.wildcard_names) - set(wildcards))
            extra = sorted(set(wildcards) - set(r.wildcard_names))
            if missing or extra:
                raise SystemExit(
                    f"rule {rule}: wildcards {', '.join(sorted(r.wildcard_names))} are needed"
                    + (f"; missing {', '.join(missing)}" if missing else "")
                    + (f"; unknown {', '.join(extra)}" if extra else "")
                )
            try:
                job = Job(r, DAG(workflow, rules=[r]), dict(wildcards))
                params = job.params
            except Exception as exc:  # an input/params function failed for these wildcards
                lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
                detail = lines[1] if len(lines) > 1 and lines[0] == "Error:" else (lines[0] if lines else "")
                given = ", ".join(f"{k}={v}" for k, v in wildcards.items())
                raise SystemExit(
                    f"rule {rule}: no job for {given} ({type(exc).__name__}: {detail})"
                ) from None
            for files in (job.input, job.output, job.log):
                for i, f in enumerate(files):
                    files[i] = str(root / f)
            sm = Snakemake(
                job.input,
                job.output,
                params,
                job.wildcards,
                job.threads,
                job.resources,
                job.log,
                workflow.config,
                r.name,
                None,
                scriptdir=str(Path(__file__).parent),
            )
            _cleanup(workflow)
    finally:
        os.chdir(cwd)  # the API changes to the workdir
    sm.mocked = True
    return sm


def _cleanup(workflow):
    """Remove the temporary folders a loaded workflow holds (else a ResourceWarning at exit)."""
    for tmp in (
        getattr(workflow, "_snakemake_tmp_dir", None),
        getattr(getattr(workflow, "sourcecache", None), "runtime_cache", None),
    ):
        if tmp is not None and hasattr(tmp, "cleanup"):
            tmp.cleanup()


class _Named(list):
    """A list whose items are also attributes by name, as Snakemake's input, output and params."""

    def __init__(self, named):
        super().__init__(named.values())
        self._named = dict(named)

    def __getattr__(self, key):
        try:
            return self.__dict__["_named"][key]
        except KeyError:
            raise AttributeError(key) from None

    def keys(self):
        return self._named.keys()


class _TrackJob:
    """One track of a scenario's one job (config ``track_jobs: scenario``): the input, output,
    params and wildcards the per-track rule's job would have; the rest is the scenario's job's."""

    def __init__(self, job, entry):
        self.rule = job.rule
        self.config = job.config
        self.threads = job.threads
        self.log = job.log
        self.mocked = getattr(job, "mocked", False)
        self.input = _Named(entry["input"])
        self.output = _Named(entry["output"])
        self.params = _Named(entry["params"])
        self.wildcards = _Named({"scenario": entry["scenario"], "track": entry["track"]})


def track_jobs(job):
    """The per-track jobs of ``job``: each track of a scenario's one job (its params ``tracks``,
    ``workflow/rules/common.smk``: track_jobs), or ``[job]`` for a per-track rule's job."""
    if "tracks" not in job.params.keys():
        return [job]
    return [_TrackJob(job, entry) for entry in job.params.tracks]


def under_snakemake(job):
    """True if ``job`` was injected by Snakemake (record its version), False for a direct run."""
    return not getattr(job, "mocked", False)


def ensure_package():
    """Import ``lunarnav`` from this checkout's ``src/``, whatever else is on the path.

    The workflow's results must match the code of the checkout that made them, whatever
    version of the package is installed in the environment. Snakemake's script preamble
    *appends* its own ``sys.path`` (which holds ``src``) after site-packages, so ``src`` is
    moved to the front here (not merely added when absent), and a ``lunarnav`` already
    imported from elsewhere is evicted. Without a ``src/lunarnav`` (a copy of the
    workflow only) nothing changes.

    Raises
    ------
    SystemExit
        If ``lunarnav`` still imports from somewhere else (one line with both paths).
    """
    src = REPO / "src"
    if not (src / "lunarnav").is_dir():
        return
    key = str(src)
    sys.path[:] = [p for p in sys.path if _resolved(p) != key]
    sys.path.insert(0, key)
    module = sys.modules.get("lunarnav")
    if module is not None and not _inside(getattr(module, "__file__", None), src):
        for name in [n for n in sys.modules if n == "lunarnav" or n.startswith("lunarnav.")]:
            del sys.modules[name]
    import lunarnav  # noqa: PLC0415 - the check of this function

    if not _inside(lunarnav.__file__, src):
        raise SystemExit(f"lunarnav imports from {lunarnav.__file__}, not from this checkout's {src}")


def _resolved(path):
    try:
        return str(Path(path or ".").resolve())
    except OSError:
        return path


def _inside(file, folder):
    return file is not None and Path(file).resolve().is_relative_to(folder)


def _is_one_line_error(exc):
    """Errors whose message is the whole story: the job's log gets their lines, no traceback.

    The package's own (:class:`lunarnav.core.errors.LunarnavError`: a damaged file and how to
    rebuild it, the track, history and time of a numerical fault, a bad parameter) and a
    full disk.
    """
    from lunarnav.core.errors import LunarnavError  # after prepare(): the checkout's package

    if isinstance(exc, LunarnavError):
        return True
    return isinstance(exc, OSError) and exc.errno == errno.ENOSPC and "no space left" in str(exc)


def configure_logging(job):
    """Log to the rule's log file (and stderr); log uncaught exceptions and warnings there too."""
    handlers = [logging.StreamHandler(sys.stderr)]
    logs = list(getattr(job, "log", []) or [])
    if logs:
        Path(logs[0]).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(logs[0], mode="w"))
    logging.basicConfig(
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        handlers=handlers,
        force=True,
    )
    logging.captureWarnings(True)
    warnings.simplefilter("default")
    # a log file that cannot be written (a full disk) must not bury the job's one-line error under
    # logging's own traceback: the line still reaches stderr (Snakemake's output)
    logging.raiseExceptions = False

    def hook(exc_type, exc, tb):
        log = logging.getLogger("lunarnav.workflow")
        if _is_one_line_error(exc):
            log.error("%s", exc)  # a damaged input, a full disk, a numerical fault: no traceback
        else:
            log.error("uncaught exception", exc_info=(exc_type, exc, tb))

    sys.excepthook = hook
    log = logging.getLogger(f"lunarnav.workflow.{getattr(job, 'rule', 'script')}")
    atexit.register(log_peak_memory, log)  # runs before logging's own shutdown (registered first)
    return log


#: The line :func:`log_peak_memory` writes; tests/test_jobsize.py reads it back.
PEAK_MEMORY_LINE = "peak resident memory: %.1f MiB"


def peak_memory_bytes():
    """The process's peak resident set size [bytes]: ``VmHWM`` of ``/proc/self/status``.

    ``VmHWM`` is the high-water mark of this program's own address space (it starts afresh at
    ``exec``). ``getrusage``'s ``ru_maxrss`` is not: Linux carries it over ``fork`` and ``exec``,
    so under Snakemake it reports at least the size of the Snakemake process that started the
    job (measured: 248 MiB for every job of the tiny study, a 140-MiB report job included). It
    is the fallback where ``/proc`` is missing.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux


def log_peak_memory(log):
    """Log the job's peak resident memory (:func:`peak_memory_bytes`) as it exits.

    Snakemake's benchmark file samples the RSS every 0.5 s and so misses the peak of a job of a
    second or two; this is the exact high-water mark of the process, the figure a scheduler's
    memory request (:mod:`lunarnav.study.resources`) has to cover.
    """
    log.info(PEAK_MEMORY_LINE, peak_memory_bytes() / 2**20)


def no_huge_pages():
    """Keep numpy from advising transparent huge pages for its large arrays (this process).

    Every job is a fresh process, so every large array it makes is fresh memory. numpy
    advises huge pages for arrays of 4 MiB and more (``madvise(MADV_HUGEPAGE)``); where
    the kernel then compacts memory on the first touch (THP defrag ``madvise``, as on this
    project's machines), a fresh 155 MB array took 2.2 s of system time instead of 0.11 s,
    and a 500-history propagation job spent as long in the kernel as in the arithmetic.
    ``NUMPY_MADVISE_HUGEPAGE=0`` (numpy's own switch, read when numpy is imported) turns
    the advice off; if numpy is already imported its runtime switch is used. Only the
    speed changes, never a result.
    """
    os.environ["NUMPY_MADVISE_HUGEPAGE"] = "0"
    np = sys.modules.get("numpy")
    switch = getattr(getattr(getattr(np, "_core", None), "multiarray", None), "_set_madvise_hugepage", None)
    if switch is not None:
        switch(False)


def limit_threads(n):
    """Cap the numeric libraries at ``n`` threads (effective for libraries imported afterwards).

    ``NUMBA_NUM_THREADS`` is left alone once numba is imported (numba refuses a change then).
    """
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        if var == "NUMBA_NUM_THREADS" and "numba" in sys.modules:
            continue
        os.environ[var] = str(max(1, int(n)))


def run(main, job):
    """Run a script's ``main(job)``; a numerical fault of the engines ends the job with one line.

    :class:`lunarnav.core.errors.NonFiniteError` (NaN or Inf in a propagated state or
    covariance) is logged as one error line naming the track, history and time, and the job
    exits with status 1 before anything is written; every other exception propagates as usual.
    """
    from lunarnav.core.errors import NonFiniteError  # after prepare(): the checkout's package

    try:
        main(job)
    except NonFiniteError as err:
        logging.getLogger(f"lunarnav.workflow.{getattr(job, 'rule', 'script')}").error("%s", err)
        sys.exit(1)
