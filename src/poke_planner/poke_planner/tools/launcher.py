"""Start the stack's installed executables as separate processes and stop them cleanly.

ros2launch is not on PyPI, so `make demo` and the integration tests use this small launcher:
it runs `install/<pkg>/lib/<pkg>/<exe>` (exactly what `ros2 run` executes) with
`--ros-args` parameters, in a DDS domain reserved for the run (`reserve_domain_id`), logs each process to a file, and stops
everything with SIGINT, then SIGTERM, then SIGKILL.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from poke_interfaces_py.domains import release_domain_id, reserve_domain_id

SIM_BRIDGE, PLANNER, EXECUTOR, RECORDER = (
    'sim_bridge_node', 'planner_node', 'executor_node', 'recorder_node')
"""The stack's executables, which are also the names its processes are started under."""


def find_install_dir() -> Path:
    """The colcon install/ directory: $POKE_INSTALL_DIR, else the first AMENT_PREFIX_PATH's parent."""
    if 'POKE_INSTALL_DIR' in os.environ:
        return Path(os.environ['POKE_INSTALL_DIR'])
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (Path(prefix).parent / 'setup.bash').exists():
            return Path(prefix).parent
    return Path.cwd() / 'install'


def params_file(package: str, name: str) -> Path:
    """<name>.yaml of `package`: its installed share/<package>/config copy, else the one in
    the source tree (src/<package>/config, next to the install/ directory in use or under the
    current directory); FileNotFoundError naming where it looked."""
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(package)) / 'config')
    except (ImportError, LookupError, ValueError):
        pass
    candidates += [root / 'src' / package / 'config' for root in (find_install_dir().parent,
                                                                   Path.cwd())]
    for directory in candidates:
        if (directory / f'{name}.yaml').is_file():
            return directory / f'{name}.yaml'
    raise FileNotFoundError(f"no {name}.yaml in {', '.join(map(str, candidates))}: build and "
                            'source the workspace, or run from its top directory')


def executable_path(install_dir: Path, package: str, executable: str) -> Path:
    path = install_dir / package / 'lib' / package / executable
    if not path.exists():
        raise FileNotFoundError(f'{path} does not exist: run `make build` first')
    return path


def ros_args(params_files: list[str], parameters: dict[str, Any]) -> list[str]:
    """`--ros-args` for parameter files and single parameters (YAML-formatted values)."""
    args = ['--ros-args']
    for params_file in params_files:
        args += ['--params-file', str(params_file)]
    for name, value in parameters.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return args


@dataclass
class NodeSpec:
    """One node to start: package, executable, parameter files and parameter overrides."""

    package: str
    executable: str
    params_files: list[str] = field(default_factory=list)
    parameters: dict[str, Any] = field(default_factory=dict)


class Stack:
    """The processes of one run, all in one DDS domain (reserved for it unless given, and
    given back by `stop_all`); a context manager that stops them."""

    def __init__(self, log_dir: Path, domain_id: int | None = None,
                 install_dir: Path | None = None) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self._owns_domain = domain_id is None
        self.domain_id = reserve_domain_id() if domain_id is None else domain_id
        self.install_dir = find_install_dir() if install_dir is None else install_dir
        self.processes: dict[str, subprocess.Popen] = {}
        self.started: dict[str, NodeSpec] = {}  # every process ever started, by name
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain_id),
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')

    def start(self, spec: NodeSpec, name: str | None = None) -> subprocess.Popen:
        """Start `spec` as its own process (own session, so signals reach only it)."""
        name = name or spec.executable
        command = [str(executable_path(self.install_dir, spec.package, spec.executable)),
                   *ros_args(spec.params_files, spec.parameters)]
        log = open(self.log_dir / f'{name}.log', 'w')
        process = subprocess.Popen(command, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        log.close()
        self.processes[name] = process
        self.started[name] = spec
        return process

    def stop(self, name: str, timeout: float = 10.0) -> int | None:
        """Stop one process: SIGINT, then SIGTERM, then SIGKILL; its exit code."""
        process = self.processes.pop(name)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if process.poll() is not None:
                break
            try:
                os.killpg(process.pid, sig)
            except ProcessLookupError:
                break
            try:
                process.wait(timeout=timeout / 2 if sig != signal.SIGKILL else timeout)
            except subprocess.TimeoutExpired:
                continue
        return process.poll()

    def kill(self, name: str) -> None:
        """Kill a process abruptly (SIGKILL), as a crashing driver would die."""
        process = self.processes.pop(name)
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=10.0)

    def stop_all(self, timeout: float = 10.0) -> dict[str, int | None]:
        """Stop every process (the last started first) and give back a reserved domain."""
        codes = {name: self.stop(name, timeout) for name in list(self.processes)[::-1]}
        if self._owns_domain:
            release_domain_id(self.domain_id)
        return codes

    def log_text(self, name: str) -> str:
        return (self.log_dir / f'{name}.log').read_text(errors='replace')

    def log_tails(self, lines: int) -> str:
        """The last `lines` lines of every log of this run, each under its process's name."""
        return '\n'.join(f'--- {name} ---\n' + '\n'.join(self.log_text(name).splitlines()[-lines:])
                         for name in self.started)

    def __enter__(self) -> Stack:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop_all()


def wait_for(condition, timeout: float, interval: float = 0.05) -> bool:
    """Poll `condition()` until it is true or `timeout` seconds pass; whether it became true."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(interval)
    return bool(condition())
