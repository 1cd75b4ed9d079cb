"""The code a workflow job runs: the library modules its script imports, as one digest.

A job must rerun when the code it runs changes, and only then. Snakemake tracks a rule's
script itself (its ``code`` rerun trigger) but not the modules the script imports. This
module computes, for one script of ``workflow/scripts``, the transitive closure of the
``lunarnav`` modules it imports (the package's import graph, built statically by
``grimp``; the script's own imports by an ``ast`` walk, including the local helper scripts it
imports, such as ``_helpers``), and one SHA-256 digest of their source. Each rule passes
that digest as a param (``code=code_digest("propagate.py")``), so editing
``lunarnav/report/plots/style.py`` changes the digest of the figure jobs only, and the dry run's
reason is the short "Params have changed since last execution" instead of a list of files.

What counts as imported: every ``import lunarnav...`` / ``from lunarnav... import ...`` in
the script or in a module it reaches (also inside functions: grimp sees those), plus the
``__init__.py`` of every package on the way (they run on import). Imports made by name at
run time (``importlib.import_module``, the package's PEP 562 front door) are not followed;
the library's own modules never use them.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
from pathlib import Path

__all__ = ["code_digest", "script_modules"]

PACKAGE = "lunarnav"
#: Hex digits of the digest kept (96 bits).
DIGEST_HEX = 24


@functools.lru_cache(maxsize=1)
def _graph():
    import grimp

    # cache_dir=None: no .grimp_cache folder in the workflow's working directory
    return grimp.build_graph(PACKAGE, cache_dir=None)


def _package_dir():
    spec = importlib.util.find_spec(PACKAGE)
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def _direct_imports(path, modules):
    """The ``lunarnav`` modules and the sibling scripts that the file at ``path`` imports."""
    found, local = set(), set()
    for node in ast.walk(ast.parse(Path(path).read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            # `from lunarnav.core import imu` imports the module lunarnav.core.imu
            names = [f"{node.module}.{a.name}" for a in node.names]
            names = [n if n in modules else node.module for n in names]
        else:
            continue
        for name in names:
            if name == PACKAGE or name.startswith(PACKAGE + "."):
                while name not in modules:  # `import lunarnav.core.imu.x`-like: nearest module
                    name = name.rpartition(".")[0]
                found.add(name)
            elif (Path(path).parent / f"{name}.py").is_file():
                local.add(Path(path).parent / f"{name}.py")
    return found, local


def script_modules(script):
    """The library modules a workflow script runs, and the local scripts it imports.

    Parameters
    ----------
    script : path
        A script of ``workflow/scripts``.

    Returns
    -------
    modules : list of str
        Sorted dotted names: the transitive closure of the ``lunarnav`` modules imported by
        the script and the local scripts it imports, with their parent packages.
    scripts : list of pathlib.Path
        The script and the local scripts it imports (e.g. ``_helpers.py``), sorted.
    """
    graph = _graph()
    modules = graph.modules
    todo, scripts, direct = [Path(script).resolve()], set(), set()
    while todo:
        path = todo.pop()
        if path in scripts:
            continue
        scripts.add(path)
        found, local = _direct_imports(path, modules)
        direct |= found
        todo += [p.resolve() for p in local]
    closure = set(direct)
    for name in direct:
        closure |= graph.find_upstream_modules(name)
    for name in list(closure):  # the packages on the way run their __init__.py
        parts = name.split(".")
        closure |= {".".join(parts[:i]) for i in range(1, len(parts))}
    return sorted(closure), sorted(scripts)


def _module_file(name, root):
    rel = Path(*name.split(".")[1:])
    package = root / rel / "__init__.py"
    return package if package.is_file() else root / rel.with_suffix(".py")


@functools.cache
def code_digest(script):
    """One SHA-256 digest of the library code a workflow script runs.

    Parameters
    ----------
    script : path
        A script of ``workflow/scripts``.

    Returns
    -------
    str
        ``"sha256:<24 hex digits>"`` (the first 96 bits: enough to tell two versions of the
        code apart, short enough that the dry run's "Params have changed" line, which shows
        the old and the new digest, stays under 200 characters) over the sorted (module name,
        source bytes) pairs of
        :func:`script_modules` and the bytes of the local scripts it imports other than
        itself (Snakemake tracks the script's own code). It changes exactly when one of
        those files changes, and does not depend on where the checkout is.
    """
    script = Path(script).resolve()
    modules, scripts = script_modules(script)
    root = _package_dir()
    h = hashlib.sha256()
    for name in modules:
        h.update(f"{name}\0".encode())
        h.update(_module_file(name, root).read_bytes())
        h.update(b"\0")
    for path in scripts:
        if path != script:
            h.update(f"{path.name}\0".encode())
            h.update(path.read_bytes())
            h.update(b"\0")
    return f"sha256:{h.hexdigest()[:DIGEST_HEX]}"
