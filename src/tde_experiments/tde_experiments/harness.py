"""
Run the simulator and the controller, composed in one process or separate, and collect the run.

Used by the ``demo`` executable, the system tests and the benchmarks. The two nodes are
started from their installed console scripts (the same ones ``ros2 run`` starts): by default
both in one process (``composed``, :mod:`tde_experiments.composed`: the same nodes, topics,
parameters and services, faster in lockstep), or ``processes='separate'`` as ``sim`` and
``controller``; isolated on their own ``ROS_DOMAIN_ID`` with localhost-only discovery, and
this process listens to /tde_fuzzy_controller/state and /puma_sim/ground_truth until the
simulated time reaches the requested duration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
import signal
import subprocess
import tempfile
import time
from typing import Callable, Mapping, Optional, Sequence

import numpy as np
from tde_ros_utils.time_msgs import nanoseconds

from tde_experiments.arm_model import FACTORY as ARM_MODEL_FACTORY
from tde_experiments.params_file import parse_assignment

__all__ = ['ClosedLoop', 'PROCESSES', 'RunResult', 'format_value', 'parse_assignments',
           'run_closed_loop', 'share_file', 'simulator_rate']

#: How the simulator and the controller run: one process (the default: faster in lockstep,
#: bench --sections lockstep) or two.
PROCESSES = ('composed', 'separate')


def parse_assignments(items: list[str]) -> dict:
    """Return ``{NAME: value}`` of command-line ``NAME:=VALUE`` items (values as YAML)."""
    try:
        return dict(parse_assignment(item) for item in items)
    except ValueError as err:
        raise SystemExit(str(err)) from None


def format_value(value) -> str:
    """Format a parameter value for ``--ros-args -p name:=value``."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(format_value(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


@dataclass
class RunResult:
    """What one closed-loop run produced (arrays: one row per control step)."""

    law: str
    joint_names: list[str]
    t: np.ndarray                    # s, stamp of each step
    position_desired: np.ndarray     # rad
    position_error: np.ndarray       # rad, measured (quantized) e
    sliding_variable: np.ndarray
    effort: np.ndarray               # N m
    compute_time: np.ndarray         # s per step
    true_error: np.ndarray           # rad, q_d - true q (ground truth at the same stamp)
    stability_measure: np.ndarray    # ||I - M^-1 Mbar|| at each step
    wall_time: float                 # s from the first to the last step
    startup_time: float              # s from starting the processes to the first step
    logs: dict[str, str] = field(default_factory=dict)
    fault_stamps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # s, FAULT states
    hold_stamps: np.ndarray = field(default_factory=lambda: np.zeros(0))   # s, HOLDING states
    # N m, every torque the simulator applied; None: none, (0, joints).
    applied_effort: Optional[np.ndarray] = None

    def __post_init__(self):
        if self.applied_effort is None:
            self.applied_effort = np.zeros((0, len(self.joint_names)))

    @property
    def duration(self) -> float:
        """Return the simulated time covered, s."""
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def real_time_factor(self) -> float:
        """Return simulated seconds per wall second."""
        return self.duration / self.wall_time if self.wall_time > 0 else float('nan')

    def rms_error_deg(self) -> np.ndarray:
        """Per-joint RMS of the measured tracking error, deg."""
        return np.degrees(np.sqrt(np.mean(self.position_error ** 2, axis=0)))

    def max_error_deg(self) -> np.ndarray:
        """Per-joint max |tracking error|, deg."""
        return np.degrees(np.max(np.abs(self.position_error), axis=0))


def _executable(package: str, name: str) -> list[str]:
    from ament_index_python.packages import get_package_prefix
    path = os.path.join(get_package_prefix(package), 'lib', package, name)
    if not os.path.exists(path):
        raise FileNotFoundError(f'{path} not found: build the workspace (colcon build) and '
                                'source install/setup.bash')
    return [path]


def _node_params_file(directory: str, node: str, overrides: Mapping[str, object]) -> str:
    """
    Write ``overrides`` as a params file for ``node`` alone into ``directory``; its path.

    In a process of several nodes a ``-p NAME:=VALUE`` goes to every node; a params file
    keyed by the node's name goes to that node only. Dotted names nest, as ROS reads them.
    """
    import yaml
    tree: dict = {}
    for name, value in overrides.items():
        *parents, leaf = name.split('.')
        branch = tree
        for part in parents:
            branch = branch.setdefault(part, {})
        branch[leaf] = list(value) if isinstance(value, tuple) else value
    path = os.path.join(directory, f'{node}.overrides.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump({node: {'ros__parameters': tree}}, f, sort_keys=False)
    return path


def _ros_args(params_file: str | Sequence[str] | None,
              overrides: Mapping[str, object]) -> list[str]:
    args = ['--ros-args', '--log-level', 'info']
    for path in [params_file] if isinstance(params_file, str) else (params_file or []):
        args += ['--params-file', path]  # later files win
    for name, value in overrides.items():
        args += ['-p', f'{name}:={format_value(value)}']
    return args


#: History depth of the monitor's readers and, in lockstep, of the diagnostics publishers.
MONITOR_DEPTH = 5000

#: s of wall time: the simulator's lockstep re-send in a run without the relay (ClosedLoop).
NO_LOSS_RESEND_TIMEOUT = 60.0


def _depth_override(topic: str) -> str:
    """Return the standard parameter that sets the depth of ``topic``'s publisher."""
    return f'qos_overrides.{topic}.publisher.depth'


def share_file(package: str, *parts: str) -> str:
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory(package), *parts)


def simulator_rate(sim_params: Mapping[str, object] | None = None) -> float:
    """Return the simulator's control rate, Hz: the installed simulator.yaml's, overridden."""
    return float(_installed_parameters([share_file('puma_sim_bridge', 'config',
                                                   'simulator.yaml')],
                                       'puma_sim', sim_params or {})['rate'])


def controller_param_files(robot: str = 'at2') -> list[str]:
    """
    Return the controller's params files for ``robot``, later ones winning.

    config/controller.yaml, then the preset's per-joint values
    (config/robots/<robot>.yaml) for any robot but the AT2.

    Raises ValueError for a robot without a controller YAML (a user's URDF: give its
    per-joint controller values as parameters).
    """
    files = [share_file('tde_fuzzy_controller', 'config', 'controller.yaml')]
    if robot != 'at2':
        preset = share_file('tde_fuzzy_controller', 'config', 'robots', f'{robot}.yaml')
        if not os.path.isfile(preset):
            raise ValueError(f'robot {robot!r}: no controller YAML {preset}')
        files.append(preset)
    return files


class ClosedLoop:
    """
    Simulator and controller processes in lockstep, with a node of this process beside them.

    A context manager: on entry the processes start on their own ``ROS_DOMAIN_ID`` with
    localhost-only discovery, and ``node`` (spun by ``spin_once``) can subscribe to whatever
    it wants before :meth:`run` starts the simulator; on exit the processes get SIGINT and
    their logs are kept in ``logs``.

    ``processes``: ``'composed'`` (default) runs both nodes in one process named
    ``composed`` (``executor`` picks its executor; None: the composed script's default),
    ``'separate'`` runs ``sim`` and ``controller``. The relay, a ``prefix`` per process, and
    :meth:`kill` / :meth:`start` of one node need ``'separate'`` for what they touch.
    """

    def __init__(self, law: str, *, sim_params: Mapping[str, object] | None = None,
                 controller_params: Mapping[str, object] | None = None,
                 domain_id: int | None = None, log_dir: str | None = None,
                 node_name: str = 'closed_loop_monitor',
                 prefix: Mapping[str, list[str]] | None = None,
                 env: Mapping[str, str] | None = None,
                 relay_params: Mapping[str, object] | None = None,
                 robot: str = 'at2', processes: str = 'composed',
                 executor: str | None = None):
        if processes not in PROCESSES:
            raise ValueError(f'processes = {processes!r}: choose one of {", ".join(PROCESSES)}')
        if processes == 'composed' and prefix and set(prefix) - {'composed'}:
            raise ValueError(f'prefix for {sorted(prefix)}: composed, there is one process '
                             "'composed' (processes='separate' for one of the nodes)")
        self._domain = None
        self.robot = robot
        self.processes = processes
        if domain_id is None:
            # A domain of its own, reserved machine-wide the way ROS's launch_testing does
            # (domain_coordinator), so that concurrent runs and tests never cross-talk.
            import domain_coordinator
            self._domain = domain_coordinator.domain_id()
            domain_id = self._domain.__enter__()
        self.domain_id = domain_id
        self.log_dir = log_dir or tempfile.mkdtemp(prefix='tde_run_')
        # ``env`` may widen discovery (the two-host bench: separate network namespaces).
        self._env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                         ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_LOG_DIR=self.log_dir,
                         PYTHONUNBUFFERED='1')
        self._env.update(env or {})
        # The simulator waits for our start call, so that this process sees state 0.
        sim_overrides = {'mode': 'lockstep', 'autostart': False, 'robot': robot,
                         **(sim_params or {})}
        # In lockstep a wall-clock pause is no hazard (simulated time stops too): the
        # controller's watchdog waits longer than the simulator's 1 s re-send.
        lockstep = sim_overrides['mode'] == 'lockstep'
        # In lockstep nothing waits for this process's readers (the monitor, a recorder), so
        # the diagnostics publishers keep MONITOR_DEPTH messages for a reader that falls
        # behind (the 100 of their default is 80 ms of a lockstep run; a busy test process
        # on 2 cores lost 280 states in a row).
        if lockstep:
            for topic in ('/puma_sim/ground_truth', '/joint_states', '/clock'):
                sim_overrides.setdefault(_depth_override(topic), MONITOR_DEPTH)
            if relay_params is None:
                # Without the relay no state or command is lost (reliable delivery, inside
                # one process or between two on this host), so a re-send can only answer a
                # stall; and when the machine stalls a process for over a second (seen at a
                # load of ~25 on 2 cores, composed and separate), the re-sent state may be
                # answered once more after its command (the controller's REPEAT_GUARD of
                # 0.2 s no longer tells them apart), the simulator steps twice, and the run
                # differs from the same run without the stall (a TDC run then erred by 18
                # deg instead of 0.077). The watchdog (state_timeout) still catches a real
                # hang, the harness's wall_timeout the rest; a run that needs the re-send
                # (a controller restarted) sets lockstep_resend_timeout itself. The one loss
                # there is: the first command, sent before the controller's writer has
                # matched the simulator's reader; state 0 is re-sent after
                # lockstep_first_resend_timeout (1 s) and answered with the same command.
                sim_overrides.setdefault('lockstep_resend_timeout', NO_LOSS_RESEND_TIMEOUT)
        # The computed-torque baseline gets the simulated arm as its model.
        # The experiments follow the paper's protocol (the controller's default is hold).
        ctrl_overrides = {'law': law, 'ctc.model': ARM_MODEL_FACTORY, 'ctc.robot': robot,
                          'reference': 'paper_protocol',
                          **({'state_timeout': 5.0,
                              _depth_override(_STATE_TOPIC): MONITOR_DEPTH,
                              _depth_override(_COMMAND_TOPIC): MONITOR_DEPTH}
                             if lockstep else {}),
                          **(controller_params or {})}
        # The paper's protocol reproduces the paper's law: no quiet hold where the protocol's
        # reference is at rest (its start, its turning points, after its end).
        if ctrl_overrides['reference'] == 'paper_protocol':
            ctrl_overrides.setdefault('rest.quiet', False)
        # The simulator's ground-truth ||I - M^-1 Mbar|| uses the controller's M-bar.
        if 'm_bar' not in sim_overrides:
            sim_overrides['m_bar'] = list(_installed_parameters(
                controller_param_files(robot), 'tde_fuzzy_controller', ctrl_overrides)['m_bar'])
        sim_yaml = share_file('puma_sim_bridge', 'config', 'simulator.yaml')
        if processes == 'separate':
            self._commands = {
                'sim': _executable('puma_sim_bridge', 'sim') + _ros_args(sim_yaml,
                                                                         sim_overrides),
                'controller': _executable('tde_fuzzy_controller', 'controller') + _ros_args(
                    controller_param_files(robot), ctrl_overrides),
            }
            sim_remap = ''
        else:
            # One process: every node's overrides in a params file keyed by its name.
            self._commands = {'composed': _executable('tde_experiments', 'composed') + (
                ['--executor', executor] if executor else []) + _ros_args(
                [sim_yaml, *controller_param_files(robot),
                 _node_params_file(self.log_dir, 'puma_sim', sim_overrides),
                 _node_params_file(self.log_dir, 'tde_fuzzy_controller', ctrl_overrides),
                 # The controller's publishers live on its control node: their QoS
                 # overrides are that node's (a -p in its own process reaches both).
                 _node_params_file(self.log_dir, 'tde_fuzzy_controller_control', {
                     k: v for k, v in ctrl_overrides.items()
                     if k.startswith('qos_overrides.')})],
                {})}
            sim_remap = 'puma_sim:'   # a remap for that node only
        first = next(iter(self._commands))
        if relay_params is not None:
            # The fault-injection relay between them: the simulator's topics move under sim/.
            self._commands[first] += ['-r', f'{sim_remap}joint_states:=sim/joint_states',
                                      '-r', f'{sim_remap}effort_controller/commands:='
                                      'sim/commands']
            self._commands['relay'] = _executable('tde_experiments', 'fault_relay') + \
                _ros_args(None, relay_params)
        # ``prefix``: a command to run a process under, e.g. ``ip netns exec NAME``.
        for name, words in (prefix or {}).items():
            self._commands[name] = list(words) + self._commands[name]
        self._node_name = node_name
        self.logs: dict[str, str] = {}
        self.started_wall = 0.0
        #: time.monotonic() when run() sent the start call (None before).
        self.start_call_wall: float | None = None

    def __enter__(self) -> 'ClosedLoop':
        import rclpy
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = self._env['ROS_AUTOMATIC_DISCOVERY_RANGE']
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=self.domain_id)
        self.node = rclpy.create_node(self._node_name, context=self._context)
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._clients = {}
        self.started_wall = time.monotonic()
        self._log_files = {name: open(os.path.join(self.log_dir, f'{name}.log'), 'w+')
                           for name in self._commands}
        self._procs = {name: subprocess.Popen(cmd, env=self._env, stdout=self._log_files[name],
                                              stderr=subprocess.STDOUT)
                       for name, cmd in self._commands.items()}
        return self

    @property
    def pids(self) -> dict[str, int]:
        """Return the process ids of the running processes by name."""
        return {name: p.pid for name, p in self._procs.items()}

    def spin_once(self, timeout_sec: float = 0.1) -> None:
        """Process at most one callback of ``node``."""
        self._executor.spin_once(timeout_sec=timeout_sec)

    def run(self, done: Callable[[], bool], ready: Callable[[], bool],
            wall_timeout: float, what: str) -> None:
        """
        Start the simulator once ``ready()`` has held for 0.25 s, then spin until ``done()``.

        The wait lets discovery finish both ways: ``ready`` sees our readers matched, the
        settle time lets the remote writers match them too, so that nothing is missed.

        Raises RuntimeError (with both processes' logs) if a process dies or ``done`` is not
        reached within ``wall_timeout`` s of wall time.
        """
        from std_srvs.srv import Trigger
        start = self.node.create_client(Trigger, '/puma_sim/start')
        start_sent = False
        ready_since = None
        failure = None
        while not done():
            if not start_sent:
                if ready() and start.service_is_ready():
                    ready_since = ready_since or time.monotonic()
                    if time.monotonic() - ready_since >= 0.25:
                        self.start_call_wall = time.monotonic()
                        start.call_async(Trigger.Request())
                        start_sent = True
                else:
                    ready_since = None
            self.spin_once(0.1)
            dead = [n for n, p in self._procs.items() if p.poll() is not None]
            if dead:
                failure = f'{", ".join(dead)} exited early'
                break
            if time.monotonic() - self.started_wall > wall_timeout:
                failure = f'{what} not reached in {wall_timeout} s'
                break
        if failure:
            self.stop_processes()
            raise RuntimeError(failure + ''.join(
                f'\n--- {name} log ---\n{text[-4000:]}' for name, text in self.logs.items()))

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        """
        Call service ``name`` and spin ``node`` until the response comes; return it.

        Raises RuntimeError if the service is not there or does not answer in ``timeout`` s.
        """
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        self.spin_until(client.service_is_ready, timeout, f'service {name}')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'the answer of {name}')
        return future.result()

    def spin_until(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        """Spin ``node`` until ``predicate()``; RuntimeError naming ``what`` after ``timeout``."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                raise RuntimeError(f'{what} not seen in {timeout} s')
            self.spin_once(0.05)

    def kill(self, name: str) -> None:
        """Kill process ``name`` outright (SIGKILL), as a crash would; its log is kept."""
        if name not in self._procs:
            raise ValueError(f'no process {name!r} (processes {sorted(self._procs)}; one node '
                             "alone needs processes='separate')")
        proc = self._procs.pop(name)
        proc.kill()
        proc.wait()

    def start(self, name: str) -> None:
        """Start process ``name`` again (after :meth:`kill`), appending to its log."""
        self._procs[name] = subprocess.Popen(self._commands[name], env=self._env,
                                             stdout=self._log_files[name],
                                             stderr=subprocess.STDOUT)

    def stop_processes(self) -> None:
        """Send SIGINT to both processes, wait for them and keep their logs."""
        if not self._procs:
            return
        for p in self._procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self._procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for name, f in self._log_files.items():
            f.seek(0)
            self.logs[name] = f.read()
            f.close()
        if 'composed' in self.logs:   # each node's log is the process's
            self.logs.setdefault('sim', self.logs['composed'])
            self.logs.setdefault('controller', self.logs['composed'])
        self._procs = {}

    def __exit__(self, *exc) -> None:
        import rclpy
        self.stop_processes()
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self._context)
        self.release()

    def release(self) -> None:
        """Give the reserved ROS_DOMAIN_ID back (also done on exit)."""
        if self._domain is not None:
            self._domain.__exit__(None, None, None)
            self._domain = None


_STATE_TOPIC = '/tde_fuzzy_controller/state'
_COMMAND_TOPIC = '/effort_controller/commands'


def _installed_parameters(files: Sequence[str], node: str,
                          overrides: Mapping[str, object]) -> dict:
    """Return ``node``'s parameters in the params ``files`` (later ones win), overridden."""
    import yaml
    params: dict = {}
    for path in files:
        with open(path) as f:
            params.update(yaml.safe_load(f)[node]['ros__parameters'])
    params.update(overrides)
    return params


class _Monitor:
    """
    What :func:`run_closed_loop` records, and its events.

    ``on_state``, ``on_truth`` and ``on_paused`` are the callbacks of the monitor node's
    subscriptions; ``done`` is :meth:`ClosedLoop.run`'s predicate: it runs the events while
    the simulator is paused and says when ``duration`` s of RUNNING steps are recorded.
    Room for ``n_max`` steps of ``n_joints`` joints; ``period_ns`` is the simulator's.
    """

    def __init__(self, duration: float, n_max: int, n_joints: int, period_ns: int,
                 events: Sequence[tuple[float, Callable[['ClosedLoop'], None]]]):
        self.duration = duration
        self.n_max = n_max
        self.n_joints = n_joints
        self.period_ns = period_ns
        # 'ns': the stamps, integer ns, to match the ground truth and measure the duration
        # (exact at any epoch); 't': the same in float s, the time axis of the result.
        self.rows = {'ns': np.zeros(n_max, dtype=np.int64), 't': np.zeros(n_max),
                     'qd': np.zeros((n_max, n_joints)),
                     'e': np.zeros((n_max, n_joints)), 's': np.zeros((n_max, n_joints)),
                     'tau': np.zeros((n_max, n_joints)), 'ct': np.zeros(n_max)}
        self.count = 0                  # RUNNING steps recorded
        self.truth: dict[int, tuple] = {}   # stamp ns -> (position, stability, applied)
        self.faults: list[float] = []
        self.holds: list[float] = []
        self.names: list[str] = []
        self.paused = False
        self.last_state_ns = -1         # the newest controller state's stamp, any status
        self.first_wall = self.last_wall = 0.0
        self.pending = sorted(events, key=lambda e: e[0])
        self.loop: ClosedLoop | None = None   # set once the processes run

    def on_state(self, msg) -> None:
        """Record a ControllerState: its stamp, FAULT/HOLDING stamps, RUNNING rows."""
        from tde_msgs.msg import ControllerState
        ns = self.last_state_ns = nanoseconds(msg.header.stamp)
        if msg.status in (ControllerState.STATUS_FAULT, ControllerState.STATUS_HOLDING):
            (self.faults if msg.status == ControllerState.STATUS_FAULT else self.holds).append(
                ns * 1e-9)
        if msg.status != ControllerState.STATUS_RUNNING or self.count >= self.n_max:
            return
        i = self.count
        if i == 0:
            self.first_wall = time.monotonic()
            if len(msg.joint_names) != self.n_joints:
                raise RuntimeError(f'the controller runs {list(msg.joint_names)}, its joints '
                                   f'parameter says {self.n_joints} joints')
            self.names.extend(msg.joint_names)
        self.last_wall = time.monotonic()
        rows = self.rows
        rows['ns'][i] = ns
        rows['t'][i] = ns * 1e-9
        rows['qd'][i] = msg.position_desired
        rows['e'][i] = msg.position_error
        rows['s'][i] = msg.sliding_variable
        rows['tau'][i] = msg.effort
        rows['ct'][i] = msg.compute_time
        self.count = i + 1

    def on_truth(self, msg) -> None:
        """Record a GroundTruth by its stamp."""
        ns = nanoseconds(msg.header.stamp)
        self.truth[ns] = (tuple(msg.position), msg.stability_measure, tuple(msg.applied_effort))

    def on_paused(self, msg) -> None:
        """Note the simulator's /puma_sim/paused flag."""
        self.paused = msg.data

    def done(self) -> bool:
        """Run the event the simulator pauses for, if any; return whether the run is done."""
        if self.paused and self.pending:
            self.paused = False
            self._run_event()
        if not self.count:
            return False
        ns = self.rows['ns']
        return int(ns[self.count - 1] - ns[0]) >= round(self.duration * 1e9)

    def _run_event(self) -> None:
        """Settle, act, arm the next pause, resume: the simulator holds the event's state."""
        from rclpy.parameter import Parameter
        from rcl_interfaces.srv import SetParameters
        from std_srvs.srv import Trigger
        loop = self.loop
        t_event, action = self.pending.pop(0)
        # Wait for the outputs of the step before the pause: recorded the same every run.
        previous = (-(-round(t_event * 1e9) // self.period_ns) - 1) * self.period_ns
        loop.spin_until(lambda: previous in self.truth and self.last_state_ns >= previous,
                        10.0, f'the controller state and ground truth of {previous * 1e-9} s')
        writers = self._state_writers()
        pids = loop.pids
        action(loop)
        if loop.pids.get('controller', pids.get('controller')) != pids.get('controller'):
            # A new controller process: its state writer must match our reader before the
            # resume, else its first states go by unrecorded, as many as the machine's load
            # makes discovery lag (the run would differ from the last). Then settle as run().
            loop.spin_until(lambda: bool(self._state_writers() - writers), 60.0,
                            "the restarted controller's state publisher")
            settled = time.monotonic() + 0.25
            loop.spin_until(lambda: time.monotonic() >= settled, 1.0, 'the settle time')
        if self.pending:
            pause_at = Parameter('pause_at', value=float(self.pending[0][0]))
            result = loop.call(SetParameters, '/puma_sim/set_parameters',
                               SetParameters.Request(parameters=[pause_at.to_parameter_msg()]))
            if not result.results[0].successful:
                raise RuntimeError(f'pause_at refused: {result.results[0].reason}')
        result = loop.call(Trigger, '/puma_sim/resume', Trigger.Request())
        if not result.success:
            raise RuntimeError(f'/puma_sim/resume refused: {result.message}')

    def _state_writers(self) -> set[bytes]:
        """Return the ids of the controller state publishers this node has discovered."""
        return {bytes(info.endpoint_gid)
                for info in self.loop.node.get_publishers_info_by_topic(_STATE_TOPIC)}

    def result(self, law: str, loop: 'ClosedLoop') -> RunResult:
        """Return the run recorded (ground truth matched to the steps by stamp)."""
        n = self.count
        rows = self.rows
        t = rows['t'][:n]
        true_err = np.full((n, self.n_joints), np.nan)
        stab = np.full(n, np.nan)
        for i, ns in enumerate(rows['ns'][:n].tolist()):
            if ns in self.truth:
                q_true, stab[i], _ = self.truth[ns]
                true_err[i] = rows['qd'][i] - np.asarray(q_true)
        # Every torque the simulator applied, in stamp order (also the steps the relay
        # answered).
        applied = np.array([self.truth[k][2] for k in sorted(self.truth)]).reshape(
            -1, self.n_joints)
        return RunResult(law=law, joint_names=self.names, t=t, position_desired=rows['qd'][:n],
                         position_error=rows['e'][:n], sliding_variable=rows['s'][:n],
                         effort=rows['tau'][:n], compute_time=rows['ct'][:n],
                         true_error=true_err, stability_measure=stab,
                         wall_time=self.last_wall - self.first_wall,
                         startup_time=self.first_wall - loop.started_wall, logs=loop.logs,
                         fault_stamps=np.array(self.faults), hold_stamps=np.array(self.holds),
                         applied_effort=applied)


def run_closed_loop(law: str = 'tdc', duration: float = 20.0, *,
                    sim_params: Mapping[str, object] | None = None,
                    controller_params: Mapping[str, object] | None = None,
                    domain_id: int | None = None, wall_timeout: float = 600.0,
                    log_dir: str | None = None,
                    relay_params: Mapping[str, object] | None = None,
                    events: Sequence[tuple[float, Callable[['ClosedLoop'], None]]] = (),
                    robot: str = 'at2', processes: str = 'composed',
                    executor: str | None = None) -> RunResult:
    """
    Run simulator and controller in lockstep for ``duration`` s of simulated time.

    ``robot`` is a simulator preset (the controller gets its config/robots YAML over
    controller.yaml); ``sim_params`` and ``controller_params`` override the installed config
    YAMLs (the simulator's ``rate`` and the controller's ``joints`` size the recording);
    ``relay_params`` puts the fault-injection relay between them; ``events`` are
    ``(t, action)`` pairs: the simulator pauses before its state stamped ``t`` s (the run
    starts at 0; the simulator's ``pause_at``, so exactly at that step), ``action(loop)``
    runs (kill a process, call a service with :meth:`ClosedLoop.call`...), then the
    simulator resumes: the run is the same every time. ``processes`` and ``executor``: see
    :class:`ClosedLoop` (composed or separate, the results are the same to the bit). Raises
    RuntimeError (with the processes' logs) when a process dies or the run does not reach
    ``duration`` within ``wall_timeout`` s.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import Bool
    from tde_msgs.msg import ControllerState, GroundTruth

    sim_params = dict(sim_params or {})
    rate = simulator_rate(sim_params)
    joints = _installed_parameters(controller_param_files(robot), 'tde_fuzzy_controller',
                                   controller_params or {})['joints']
    # Room for the steps with a margin (FAULT steps are not recorded, the end may overrun).
    monitor = _Monitor(duration, int(duration * rate * 1.1) + 1000, len(joints),
                       round(1e9 / rate), events)
    if monitor.pending:
        if sim_params.get('mode', 'lockstep') != 'lockstep':
            raise ValueError('events need the simulator in lockstep (they pause it)')
        sim_params['pause_at'] = float(monitor.pending[0][0])
    loop = monitor.loop = ClosedLoop(law, sim_params=sim_params,
                                     controller_params=controller_params,
                                     domain_id=domain_id, log_dir=log_dir,
                                     relay_params=relay_params, robot=robot,
                                     processes=processes, executor=executor)
    with loop:
        qos = QoSProfile(depth=MONITOR_DEPTH, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        subs = [loop.node.create_subscription(ControllerState, _STATE_TOPIC,
                                              monitor.on_state, qos),
                loop.node.create_subscription(GroundTruth, '/puma_sim/ground_truth',
                                              monitor.on_truth, qos)]
        loop.node.create_subscription(Bool, '/puma_sim/paused', monitor.on_paused,
                                      QoSProfile(depth=1,
                                                 durability=DurabilityPolicy.TRANSIENT_LOCAL))
        loop.run(monitor.done, lambda: all(s.get_publisher_count() > 0 for s in subs),
                 wall_timeout, f'{duration} s of sim time')
    return monitor.result(law, loop)
