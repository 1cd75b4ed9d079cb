"""A single-node SLURM cluster on this host, from nothing, for tests/test_slurm.py.

Everything lives in one temporary directory: the munge key, ``slurm.conf``, the daemons'
state, spool, logs and PID files, and the munge socket (``AuthInfo=socket=...``), so the
system's own ``/etc/slurm`` and ``/etc/munge`` are neither read nor changed. The clients
(``sbatch``, ``squeue``, ``scancel``) find the cluster through ``SLURM_CONF``.

Needs root (slurmd launches the jobs as their user) and the Debian packages ``slurm-wlm`` and
``munge`` (``.ci/run`` installs them when it is root and apt-get works). The daemons are
stopped by their PIDs in :meth:`Cluster.stop`.

One file outside the temporary directory: ``/etc/slurm/slurm.conf`` becomes a symbolic
link to the test's ``slurm.conf`` while the cluster runs (and is removed afterwards),
because the job-step plugin (snakemake-executor-plugin-slurm-jobstep 0.6) removes every
``SLURM_*`` variable but a few job ids from the environment of the ``srun`` it runs inside
each job, ``SLURM_CONF`` included, so ``srun`` only finds the default path. If that path
already exists (a real cluster's configuration), the cluster is not built
(:func:`system_config_in_the_way`).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

#: Executables the cluster needs.
DAEMONS = ("munged", "slurmctld", "slurmd")
CLIENTS = ("sbatch", "squeue", "scancel", "sinfo")


def missing_tools():
    """Names of the daemons and clients not found on PATH (plus /usr/sbin)."""
    path = os.environ.get("PATH", "") + os.pathsep + "/usr/sbin" + os.pathsep + "/sbin"
    return [n for n in (*DAEMONS, *CLIENTS) if shutil.which(n, path=path) is None]


#: Where srun looks when SLURM_CONF is not set.
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")


def _daemons_using(folder):
    """PIDs of processes whose command line names ``folder`` (a test cluster's daemons)."""
    pids = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if str(folder).encode() in (proc / "cmdline").read_bytes():
                pids.append(int(proc.name))
        except OSError:
            continue
    return pids


def remove_stale_test_link():
    """Remove :data:`SYSTEM_CONF` if it is a link left by an earlier test cluster whose daemons are gone.

    A test killed before its teardown (a cancelled CI run) leaves the symbolic link to its
    ``slurm.conf`` in a ``lunarnav-slurm-*`` folder of the system's temporary directory; with
    no daemon of that folder running it configures
    nothing. A real configuration, or a test cluster that still runs, is left alone.
    """
    if not SYSTEM_CONF.is_symlink():
        return False
    target = Path(os.readlink(SYSTEM_CONF))
    if not target.parent.name.startswith("lunarnav-slurm-") or _daemons_using(target.parent):
        return False
    SYSTEM_CONF.unlink()
    shutil.rmtree(target.parent, ignore_errors=True)
    return True


def system_config_in_the_way():
    """True if a SLURM configuration of this machine exists at :data:`SYSTEM_CONF`
    (a stale link of an earlier test cluster is removed first)."""
    remove_stale_test_link()
    return SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink()


def _which(name):
    return shutil.which(
        name, path=os.environ.get("PATH", "") + os.pathsep + "/usr/sbin" + os.pathsep + "/sbin"
    )


def node_line():
    """This host's node description as slurmd measures it (``slurmd -C``), without UpTime."""
    out = subprocess.run([_which("slurmd"), "-C"], capture_output=True, text=True, check=True).stdout
    line = next(ln for ln in out.splitlines() if ln.startswith("NodeName="))
    return line.strip()


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """slurmctld + slurmd (+ munged) on this host, configured under ``root``.

    Parameters
    ----------
    root : pathlib.Path
        An empty directory (mode 0700) for every file of the cluster.
    """

    def __init__(self, root):
        self.root = Path(root)
        self.pids = {}
        self.env = dict(os.environ, SLURM_CONF=str(self.root / "slurm.conf"))

    # ------------------------------------------------------------------ setup
    def write_config(self):
        r = self.root
        for d in ("munge", "state", "spool", "log"):
            (r / d).mkdir(mode=0o700, exist_ok=True)
        key = r / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        node = node_line()
        host = node.split()[0].split("=", 1)[1]
        # the node's memory as slurmd sees it, minus 5 % so that RealMemory never exceeds it
        fields = dict(f.split("=", 1) for f in node.split())
        fields["RealMemory"] = str(int(int(fields["RealMemory"]) * 0.95))
        node = " ".join(f"{k}={v}" for k, v in fields.items())
        ports = _free_port(), _free_port()
        (r / "slurm.conf").write_text(
            f"""# lunarnav test cluster (tests/slurm_cluster.py); everything under {r}
ClusterName=lunarnav-test
SlurmctldHost={host}
SlurmctldPort={ports[0]}
SlurmdPort={ports[1]}
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket={r}/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
SlurmctldLogFile={r}/log/slurmctld.log
SlurmdLogFile={r}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
{node} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""
        )

    def _start(self, name, args, pidfile):
        log = open(self.root / "log" / f"{name}.out", "w")
        proc = subprocess.Popen(
            [_which(name), *args], stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True
        )
        self.pids[name] = proc.pid
        self._procs = getattr(self, "_procs", {})
        self._procs[name] = proc
        return proc

    def start(self, timeout=60.0):
        """Write the configuration and start the daemons; wait until the node is idle."""
        r = self.root
        self.write_config()
        if system_config_in_the_way():
            raise RuntimeError(f"{SYSTEM_CONF} exists: not replacing this machine's SLURM configuration")
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SYSTEM_CONF.symlink_to(r / "slurm.conf")
        self._linked = True
        self._start(
            "munged",
            [
                "--foreground",
                "--force",
                f"--key-file={r}/munge/munge.key",
                f"--socket={r}/munge/munge.socket",
                f"--pid-file={r}/munge/munged.pid",
                f"--log-file={r}/log/munged.log",
                f"--seed-file={r}/munge/munge.seed",
            ],
            None,
        )
        self._wait(lambda: (r / "munge" / "munge.socket").exists(), 10.0, "munged socket")
        self._start("slurmctld", ["-D", "-i", "-f", str(r / "slurm.conf")], None)
        self._start("slurmd", ["-D", "-f", str(r / "slurm.conf")], None)
        self._wait(self._node_idle, timeout, "node idle in sinfo")

    def _node_idle(self):
        for name, proc in getattr(self, "_procs", {}).items():
            if proc.poll() is not None:
                raise RuntimeError(f"{name} exited with {proc.returncode}; see {self.root / 'log'}")
        out = subprocess.run(
            [_which("sinfo"), "-h", "-o", "%t"], capture_output=True, text=True, env=self.env
        )
        return out.returncode == 0 and out.stdout.strip().startswith("idle")

    @staticmethod
    def _wait(cond, timeout, what):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if cond():
                return
            time.sleep(0.25)
        raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}")

    # ------------------------------------------------------------------ use
    def squeue_ids(self):
        """SLURM job ids currently pending or running."""
        out = subprocess.run(
            [_which("squeue"), "-h", "-o", "%i"], capture_output=True, text=True, env=self.env, check=True
        ).stdout
        return {ln.strip() for ln in out.splitlines() if ln.strip()}

    def jobs(self):
        """(job id, comment or name, state) of the jobs pending or running.

        The Snakemake plugin names every job of a run alike and puts ``rule_<name>_...`` in
        the job's comment.
        """
        out = subprocess.run(
            [_which("squeue"), "-h", "-o", "%i|%k|%j|%T"],
            capture_output=True,
            text=True,
            env=self.env,
            check=True,
        ).stdout
        rows = []
        for ln in out.splitlines():
            if ln.strip():
                job_id, comment, name, state = ln.strip().split("|")
                rows.append((job_id, f"{comment} {name}", state))
        return rows

    def submitted_ids(self):
        """Every job id slurmctld accepted since it started (its log's ``_slurm_rpc_submit_batch_job``)."""
        text = (self.root / "log" / "slurmctld.log").read_text(errors="replace")
        ids = set()
        for line in text.splitlines():
            if "_slurm_rpc_submit_batch_job" in line and "JobId=" in line:
                ids.add(line.split("JobId=", 1)[1].split()[0])
        return ids

    # ------------------------------------------------------------------ teardown
    def stop(self):
        """Cancel every job of the test cluster, stop the daemons by PID, wait for them."""
        if "slurmctld" in self.pids:
            subprocess.run(
                [_which("scancel"), "--full", "--quiet", "-u", "root"], env=self.env, capture_output=True
            )
        for name in ("slurmd", "slurmctld", "munged"):
            proc = getattr(self, "_procs", {}).get(name)
            if proc is None or proc.poll() is not None:
                continue
            os.kill(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
        if getattr(self, "_linked", False) and SYSTEM_CONF.is_symlink():
            SYSTEM_CONF.unlink()
            self._linked = False
