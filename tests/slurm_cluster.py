"""A real single-node SLURM for tests, started without systemd.

Usage::

    with single_node_slurm(tmp_path / "slurm") as cluster:
        subprocess.run([...], env=cluster.env, timeout=600)
        cluster.jobs(workdir=...)  # what slurmctld knows about the jobs

The context manager starts ``munged``, ``slurmctld`` and ``slurmd`` in the foreground as
child processes (so their PIDs are known exactly), waits until ``sinfo`` shows the node
idle and stops every process it started on exit: remaining jobs are cancelled, then the
daemons get SIGTERM and, after a timeout, SIGKILL.

It installs nothing: ``tests/install_slurm.sh`` (``make slurm-deps``) does that. It needs
root, because ``slurmd`` must be able to start job steps as the submitting user.

Config, state, spool and logs live under ``workdir``; only the munge socket lives in a
short directory under /tmp, because munged demands that every ancestor of its socket be
world-executable (pytest's /tmp/pytest-of-root is 0700) and socket paths are capped at
108 bytes. Ports are chosen free at start, so a system SLURM or a second harness on the
same machine does not collide.

No pytest dependency: the test suite wraps this in a fixture (tests/conftest.py).
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

PARTITION = "debug"
REQUIRED_BINARIES = (
    "munged",
    "munge",
    "slurmctld",
    "slurmd",
    "slurmstepd",
    "sinfo",
    "squeue",
    "sbatch",
    "srun",
    "scontrol",
    "scancel",
)
# Client commands wrapped in workdir/bin (first on PATH of cluster.env) so that they find
# this cluster's slurm.conf even when a caller strips SLURM_* from the environment: the
# slurm-jobstep plugin (0.6.x) does exactly that before its nested `srun`, which then
# fails with "Could not establish a configuration source".
CLIENT_COMMANDS = (
    "srun",
    "sbatch",
    "salloc",
    "squeue",
    "sinfo",
    "scontrol",
    "scancel",
    "sacct",
    "sacctmgr",
    "sshare",
)
STARTUP_TIMEOUT = 60.0  # seconds until the node must be idle
STOP_TIMEOUT = 10.0  # seconds between SIGTERM and SIGKILL
CLIENT_TIMEOUT = 20.0  # seconds for one sinfo/squeue/scontrol call
# Environment marker given to the daemons only; slurmstepd inherits it from slurmd, which
# lets the teardown find step daemons that outlive a killed slurmd.
_MARKER = "TAPCOLUMN_SLURM_HARNESS"


class SlurmHarnessError(RuntimeError):
    """The harness could not provide a working SLURM."""


class SlurmMissingError(SlurmHarnessError):
    """SLURM or munge binaries are not installed."""


class SlurmStartupError(SlurmHarnessError):
    """A daemon died or the node did not become idle in time."""


@dataclass
class SlurmCluster:
    """A running single-node cluster; valid inside ``single_node_slurm``."""

    workdir: Path
    conf: Path
    node: str
    partition: str
    cpus: int
    real_memory_mb: int
    env: dict[str, str]
    logs: dict[str, Path]
    processes: dict[str, subprocess.Popen] = field(default_factory=dict)

    @property
    def pids(self) -> dict[str, int]:
        return {name: proc.pid for name, proc in self.processes.items()}

    def run(self, *args: str, timeout: float = CLIENT_TIMEOUT, check: bool = True) -> str:
        """Run a SLURM client command (sinfo, squeue, ...) against this cluster."""
        try:
            res = subprocess.run(
                list(args),
                env=self.env,
                capture_output=True,
                text=True,
                timeout=timeout,
                stdin=subprocess.DEVNULL,
            )
        except subprocess.TimeoutExpired as exc:
            raise SlurmHarnessError(
                f"{' '.join(args)} did not answer within {timeout:.0f} s\n{self.log_tails()}"
            ) from exc
        if check and res.returncode != 0:
            raise SlurmHarnessError(
                f"{' '.join(args)} failed ({res.returncode}): {res.stderr.strip()}"
            )
        return res.stdout

    def jobs(self, workdir: Path | None = None) -> list[dict[str, str]]:
        """Jobs slurmctld still remembers (MinJobAge=3600 s after they end), as dicts of
        ``scontrol show job`` fields (JobId, JobName, JobState, Comment, WorkDir, ...).
        With ``workdir``, only jobs submitted from that directory."""
        out = self.run("scontrol", "show", "job", "--oneliner", check=False)
        records = []
        for line in out.splitlines():
            if "JobId=" not in line:
                continue
            # values may contain spaces only in a few fields we do not use; split on
            # " Key=" boundaries
            rec = dict(re.findall(r"(\w[\w:/]*)=(\S*)", line))
            records.append(rec)
        if workdir is not None:
            want = str(Path(workdir).resolve())
            records = [r for r in records if r.get("WorkDir") == want]
        return records

    def log_tails(self, lines: int = 15) -> str:
        parts = []
        for name, path in self.logs.items():
            try:
                text = path.read_text(errors="replace").splitlines()[-lines:]
            except OSError:
                text = ["<no log>"]
            parts.append(f"--- {name} ({path}) ---\n" + "\n".join(text))
        return "\n".join(parts)


def _check_binaries() -> None:
    missing = [b for b in REQUIRED_BINARIES if shutil.which(b) is None]
    if missing:
        raise SlurmMissingError(
            "SLURM harness needs " + ", ".join(missing) + " on PATH; install them with "
            "`make slurm-deps` (runs tests/install_slurm.sh: apt slurm-wlm munge)"
        )
    if os.geteuid() != 0:
        raise SlurmHarnessError("SLURM harness must run as root (slurmd launches job steps)")


def _free_ports(n: int) -> list[int]:
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _node_hardware() -> dict[str, int]:
    """Topology as slurmd sees it (falls back to os.cpu_count) and available memory."""
    hw = {"CPUs": os.cpu_count() or 1}
    try:
        out = subprocess.run(
            ["slurmd", "-C"], capture_output=True, text=True, timeout=CLIENT_TIMEOUT
        ).stdout
        for key in ("CPUs", "Boards", "SocketsPerBoard", "CoresPerSocket", "ThreadsPerCore"):
            m = re.search(rf"\b{key}=(\d+)", out)
            if m:
                hw[key] = int(m.group(1))
    except (OSError, subprocess.TimeoutExpired):
        pass
    avail_kb = None
    with contextlib.suppress(OSError):
        m = re.search(r"MemAvailable:\s+(\d+)", Path("/proc/meminfo").read_text())
        if m:
            avail_kb = int(m.group(1))
    avail_mb = (avail_kb // 1024) if avail_kb else 2048
    # a bit below free memory, so slurmd never reports less than configured
    hw["RealMemory"] = max(256, int(avail_mb * 0.9) - 256)
    return hw


def _write_config(workdir: Path, node: str, hw: dict[str, int], sockdir: Path) -> Path:
    for sub in ("state", "spool", "log", "run"):
        (workdir / sub).mkdir(parents=True, exist_ok=True)
    ctld_port, slurmd_port = _free_ports(2)
    topo = " ".join(
        f"{k}={hw[k]}"
        for k in ("CPUs", "Boards", "SocketsPerBoard", "CoresPerSocket", "ThreadsPerCore")
        if k in hw
    )
    def_mem = max(100, min(1000, hw["RealMemory"] // hw["CPUs"]))
    conf = workdir / "slurm.conf"
    conf.write_text(
        f"""# written by tests/slurm_cluster.py: throwaway single-node cluster
ClusterName=tapcolumn-test
SlurmctldHost={node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={sockdir}/munge.socket.2
StateSaveLocation={workdir}/state
SlurmdSpoolDir={workdir}/spool
SlurmctldPidFile={workdir}/run/slurmctld.pid
SlurmdPidFile={workdir}/run/slurmd.pid
SlurmctldLogFile={workdir}/log/slurmctld.log
SlurmdLogFile={workdir}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU={def_mem}
ReturnToService=2
SlurmdParameters=config_overrides
MinJobAge=3600
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName={node} NodeAddr=127.0.0.1 {topo} RealMemory={hw["RealMemory"]} State=UNKNOWN
PartitionName={PARTITION} Nodes={node} Default=YES MaxTime=INFINITE State=UP
"""
    )
    return conf


def _write_client_wrappers(workdir: Path, conf: Path) -> Path:
    bindir = workdir / "bin"
    bindir.mkdir(exist_ok=True)
    for cmd in CLIENT_COMMANDS:
        real = shutil.which(cmd)
        if real is None:
            continue
        wrapper = bindir / cmd
        wrapper.write_text(
            "#!/bin/sh\n# written by tests/slurm_cluster.py; see CLIENT_COMMANDS there\n"
            f'SLURM_CONF="{conf}" exec "{real}" "$@"\n'
        )
        wrapper.chmod(0o755)
    return bindir


def _wait_idle(cluster: SlurmCluster, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    state = "<no answer>"
    while time.monotonic() < deadline:
        dead = {n: p.returncode for n, p in cluster.processes.items() if p.poll() is not None}
        if dead:
            raise SlurmStartupError(
                f"SLURM daemon(s) exited during startup: {dead}\n{cluster.log_tails()}"
            )
        left = max(1.0, min(CLIENT_TIMEOUT, deadline - time.monotonic()))
        with contextlib.suppress(subprocess.TimeoutExpired):
            res = subprocess.run(
                ["sinfo", "--noheader", "--Node", "--nodes", cluster.node, "--format", "%T"],
                env=cluster.env,
                capture_output=True,
                text=True,
                timeout=left,
                stdin=subprocess.DEVNULL,
            )
            state = (res.stdout.strip() or res.stderr.strip() or state).splitlines()[0]
            if res.returncode == 0 and state == "idle":
                return
        time.sleep(0.5)
    node_info = ""
    with contextlib.suppress(SlurmHarnessError):
        node_info = cluster.run("scontrol", "show", "node", cluster.node, timeout=5)
    raise SlurmStartupError(
        f"node {cluster.node} not idle after {timeout:.0f} s (last state: {state})\n"
        f"{node_info}\n{cluster.log_tails()}"
    )


def _start(cmd: Sequence[str], env: dict[str, str], out: Path) -> subprocess.Popen:
    with open(out, "ab") as fh:
        return subprocess.Popen(
            list(cmd),
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # no terminal signals; own process group
        )


def _stop(proc: subprocess.Popen, timeout: float = STOP_TIMEOUT) -> None:
    if proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        proc.wait(timeout=timeout)


def _marked_pids(token: str) -> list[int]:
    """PIDs of live processes whose environment carries this harness's marker."""
    needle = f"{_MARKER}={token}".encode()
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if needle in (entry / "environ").read_bytes().split(b"\0"):
                pids.append(int(entry.name))
        except OSError:
            continue
    return pids


def _sweep(token: str, timeout: float = STOP_TIMEOUT) -> list[int]:
    """Kill leftovers (e.g. slurmstepd) forked from our daemons; returns what was found."""
    found = _marked_pids(token)
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid in _marked_pids(token):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, sig)
        deadline = time.monotonic() + timeout
        while _marked_pids(token) and time.monotonic() < deadline:
            time.sleep(0.2)
        if not _marked_pids(token):
            break
    return found


def _cancel_all_jobs(cluster: SlurmCluster, timeout: float = 20.0) -> None:
    procs = cluster.processes
    if not {"slurmctld", "slurmd"} <= procs.keys() or any(
        p.poll() is not None for p in procs.values()
    ):
        return
    with contextlib.suppress(SlurmHarnessError):
        cluster.run("scancel", "--full", "--user", "root", timeout=10, check=False)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            out = cluster.run("squeue", "--noheader", "--format", "%i", timeout=10, check=False)
            if not out.strip():
                return
            time.sleep(0.5)


@contextlib.contextmanager
def single_node_slurm(
    workdir: Path, startup_timeout: float = STARTUP_TIMEOUT
) -> Iterator[SlurmCluster]:
    """Start munged + slurmctld + slurmd for one node in partition ``debug``; yield a
    ``SlurmCluster``; stop them all on exit. Sets ``SLURM_CONF`` in ``os.environ`` for the
    duration (restored on exit) and in ``cluster.env``, and puts wrappers of the client
    commands first on PATH (see CLIENT_COMMANDS)."""
    _check_binaries()
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    node = socket.gethostname().split(".")[0]
    token = secrets.token_hex(8)
    hw = _node_hardware()
    sockdir = Path(tempfile.mkdtemp(prefix="tc-munge-", dir="/tmp"))
    try:
        sockdir.chmod(0o755)
        conf = _write_config(workdir, node, hw, sockdir)
    except BaseException:
        shutil.rmtree(sockdir, ignore_errors=True)
        raise

    munge_dir = workdir / "munge"
    munge_dir.mkdir(mode=0o700, exist_ok=True)
    key = munge_dir / "munge.key"
    if not key.exists():
        key.write_bytes(secrets.token_bytes(1024))
    key.chmod(0o400)

    # clients (sbatch, squeue, snakemake's jobs) only need SLURM_CONF; drop SLURM_* vars
    # inherited from an outer allocation, which would confuse the executor plugin
    env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    env["SLURM_CONF"] = str(conf)
    env["PATH"] = f"{_write_client_wrappers(workdir, conf)}{os.pathsep}{env.get('PATH', '')}"
    daemon_env = dict(env, **{_MARKER: token})
    log = workdir / "log"
    cluster = SlurmCluster(
        workdir=workdir,
        conf=conf,
        node=node,
        partition=PARTITION,
        cpus=hw["CPUs"],
        real_memory_mb=hw["RealMemory"],
        env=env,
        logs={
            "munged": log / "munged.out",
            "slurmctld": log / "slurmctld.log",
            "slurmd": log / "slurmd.log",
            "slurmctld stdout": log / "slurmctld.out",
            "slurmd stdout": log / "slurmd.out",
        },
    )
    saved = {k: os.environ.get(k) for k in ("SLURM_CONF", "PATH")}
    try:
        cluster.processes["munged"] = _start(
            [
                "munged",
                "--foreground",
                "--force",
                f"--socket={sockdir}/munge.socket.2",
                f"--key-file={key}",
                f"--pid-file={munge_dir}/munged.pid",
                f"--seed-file={munge_dir}/munged.seed",
                f"--log-file={log}/munged.log",
                "--num-threads=2",
            ],
            daemon_env,
            cluster.logs["munged"],
        )
        _wait_munge(cluster, sockdir / "munge.socket.2", timeout=min(20.0, startup_timeout))
        cluster.processes["slurmctld"] = _start(
            ["slurmctld", "-D", "-c", "-f", str(conf)],
            daemon_env,
            cluster.logs["slurmctld stdout"],
        )
        cluster.processes["slurmd"] = _start(
            ["slurmd", "-D", "-N", node, "-f", str(conf)],
            daemon_env,
            cluster.logs["slurmd stdout"],
        )
        _wait_idle(cluster, startup_timeout)
        os.environ.update(SLURM_CONF=env["SLURM_CONF"], PATH=env["PATH"])
        yield cluster
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        _cancel_all_jobs(cluster)
        for name in ("slurmd", "slurmctld", "munged"):
            if name in cluster.processes:
                _stop(cluster.processes[name])
        _sweep(token)
        shutil.rmtree(sockdir, ignore_errors=True)


def _wait_munge(cluster: SlurmCluster, sock: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    proc = cluster.processes["munged"]
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SlurmStartupError(f"munged exited with {proc.returncode}\n{cluster.log_tails()}")
        if sock.exists():
            with contextlib.suppress(subprocess.TimeoutExpired):
                res = subprocess.run(
                    ["munge", "--no-input", f"--socket={sock}"],
                    capture_output=True,
                    timeout=5,
                    stdin=subprocess.DEVNULL,
                )
                if res.returncode == 0:
                    return
        time.sleep(0.2)
    raise SlurmStartupError(f"munged not answering after {timeout:.0f} s\n{cluster.log_tails()}")


def _with_interpreter_bin(path: str, cluster: SlurmCluster | None) -> str:
    """PATH with ``sys.executable``'s directory, behind ``cluster``'s wrappers if any."""
    parts = [p for p in path.split(os.pathsep) if p]
    bindir = str(Path(sys.executable).parent)
    if bindir in parts:
        return path
    wrappers = str(cluster.workdir / "bin") if cluster is not None else None
    at = parts.index(wrappers) + 1 if wrappers in parts else 0
    parts.insert(at, bindir)
    return os.pathsep.join(parts)


def run_snakemake(
    cluster: SlurmCluster | None,
    workdir: Path,
    args: Sequence[str],
    timeout: float = 600.0,
    path_first: Sequence[Path] = (),
) -> subprocess.CompletedProcess:
    """Run snakemake (this interpreter's) in ``workdir`` with ``args``; against
    ``cluster``'s environment if given, else the plain environment. Output is captured
    (stdout+stderr merged into ``.stdout``); a hang becomes a SlurmHarnessError.

    This interpreter's bin directory goes on PATH (after the cluster's client wrappers), so
    the console scripts installed with it (``tapcolumn``) resolve in snakemake's shell
    commands, locally and inside SLURM jobs, which inherit this environment (the plugin
    submits with ``sbatch --export=ALL``). ``path_first`` goes before all of it."""
    env = dict(cluster.env) if cluster is not None else dict(os.environ)
    env["PATH"] = _with_interpreter_bin(env.get("PATH", ""), cluster)
    # e.g. a test's engine wrapper: found before the real engine, in the jobs too
    env["PATH"] = os.pathsep.join([*(str(p) for p in path_first), env["PATH"]])
    cmd = [sys.executable, "-m", "snakemake", *args]
    # own session, so a timeout can kill snakemake together with its sbatch/srun children
    proc = subprocess.Popen(
        cmd,
        cwd=workdir,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=STOP_TIMEOUT)
        tails = cluster.log_tails() if cluster is not None else ""
        raise SlurmHarnessError(
            f"snakemake did not finish within {timeout:.0f} s: {' '.join(cmd)}\n"
            f"--- snakemake output (tail) ---\n{(out or '')[-4000:]}\n{tails}"
        ) from None
    return subprocess.CompletedProcess(cmd, proc.returncode, out, None)
