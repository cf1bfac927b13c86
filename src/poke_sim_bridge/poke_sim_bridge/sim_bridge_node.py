"""sim_bridge_node: the hardware stand-in. PyBullet plays robot 1's arm and the object tracker.

It is the driver side of the strike seam (`poke_interfaces_py.strike_interface`): every
strike is refused, or executed by `PokeSimulator.execute` with its phases reported. Like a
motion-capture system and an arm driver it publishes the tracked object pose and robot 1's
joint states at `pose_rate_hz`, and SIM_RESET_SERVICE starts a new run from the scenario's
start (refused while a strike runs). With `disturbance.enabled` it stands in for the
sim-to-real gap (`poke_sim_bridge.disturbance`). Parameters: config/sim_bridge.yaml.

Simulated time: like a simulator it publishes its timeline on /clock (`sim_clock.SimClock`):
from 0 at start-up, with the wall's pace while no strike's physics runs and by the physics'
simulated time while one does, so at real_time_factor 0 a strike that lasts 2.2 s takes 2.2
s of simulated time however fast it computes. /clock goes out every CLOCK_PERIOD_NS of
simulated time (100 Hz), the object pose and joint states every 1/pose_rate_hz of it, and
every stamp of this node (poses, joint states, markers, /diagnostics) is that time, so a
bag of the other nodes run with `use_sim_time: true` has the simulated timeline. Its timers
run on the steady clock: `use_sim_time` set on this node too (a launch file setting it for
every node) changes nothing.

RViz: the scene (`scene_markers`: table, obstacles, divider, the scenario's goal region,
robot bases, robot 1's reach of `arm_reach`) goes out once, latched, on SCENE_TOPIC; a reset
draws new dynamics, never new geometry, so nothing in it changes. The object's box goes
out with every tracked pose on OBJECT_MARKER_TOPIC, a stream of its own so that the static
scene is not sent again at the pose rate.

Threads: PyBullet is not thread-safe, so one worker thread owns the world once the node is
up; strikes and resets are jobs on its queue. After every physics step the worker stores a
snapshot of the state. Publication is due by simulated time: while a strike's physics runs
the worker publishes after the step that made it due; otherwise a steady timer does, from
the latest snapshot, so it never waits for the physics. One lock orders the two, so /clock
and every stream's stamps only go forward.
"""
from __future__ import annotations

import collections
import math
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, TimeoutError as FutureTimeout
from dataclasses import dataclass
from functools import partial

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from poke_interfaces_py.conversions import (
    ns_to_stamp, planar_pose_to_pose_stamped, stamp_to_ns, status_to_diagnostic,
)
from poke_interfaces_py.domain import Level, PlanarPose, PokeAction, StrikeState
from poke_interfaces_py.health import HealthPublisher
from poke_interfaces_py.names import (
    CLOCK_TOPIC, JOINT_STATES_TOPIC, OBJECT_MARKER_TOPIC, OBJECT_POSE_TOPIC, SCENE_TOPIC,
    SIM_RESET_SERVICE, STRIKE_STATUS_TOPIC, STRIKE_TOPIC,
)
from poke_interfaces_py.outcome import InfeasibleKind, Infeasibility, PokeOutcome
from poke_interfaces_py.parameters import declare_settings
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.reasons import SIM_BUSY
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.settings import SettingError, setting
from poke_interfaces_py.spinning import SteadyMultiThreadedExecutor, run_node
from poke_interfaces_py.strike_interface import (
    StrikeRefusal, msg_to_strike, refused_status, strike_status,
)
from poke_interfaces_py.validation import ContractError
from poke_sim_bridge.disturbance import (
    DisturbanceSettings, draw_run, generators, noisy_pose,
)
from poke_sim_bridge.panda import ARM_JOINTS
from poke_sim_bridge.poke import PokeSimulator, StepHook
from poke_sim_bridge.scene_markers import object_marker, scene_markers
from poke_sim_bridge.sim_clock import NS_PER_S, SimClock, Ticker
from poke_sim_bridge.world import PokeWorld

JOINT_NAMES = tuple(f'panda_joint{joint + 1}' for joint in ARM_JOINTS)
"""Robot 1's arm joints as the Panda URDF names them, in JointState order."""

NODE_NAME = 'sim_bridge_node'
RESET_TIMEOUT_S = 30.0
SEEN_STRIKE_IDS = 10_000
"""Strike ids remembered to refuse duplicates: far more than the strikes of any goal."""
CLOCK_PERIOD_NS = 10_000_000
"""/clock every 10 ms of simulated time: twice the default pose rate, so that a node's
clock (which stands still between two /clock messages) tells successive poses apart. During
a strike at real_time_factor 0 that is a few thousand messages per wall second, for a
tenth of a second or so."""


@dataclass(frozen=True)
class _Snapshot:
    """The true object pose and robot 1's joint state after the latest physics step."""

    pose: PlanarPose
    joint_positions: list[float]
    joint_velocities: list[float]


class _Stopped(Exception):
    """Raised inside a running strike when the node shuts down, to abandon it."""


def refusal_of_infeasible(infeasibility: Infeasibility
                          ) -> tuple[StrikeRefusal, str, float | None]:
    """The contract's refusal of an infeasible strike, its reason with the detail, and the
    fastest speed at which it is feasible (joint velocity limits only).

    Every infeasibility but the joint speeds (IK failure, collision at the striking or contact
    configuration, no approach) means no collision-free IK: the contract's UNREACHABLE.
    """
    if infeasibility.kind is InfeasibleKind.JOINT_VELOCITY_LIMITS:
        return (StrikeRefusal.JOINT_VELOCITY_LIMITS, infeasibility.reason,
                infeasibility.max_speed)
    return StrikeRefusal.UNREACHABLE, f'unreachable: {infeasibility.reason}', None


def _scenario(name: str) -> Scenario:
    """The scenario of the `scenario` parameter; SettingError naming it if it cannot load."""
    try:
        return load_scenario(name)
    except ScenarioError as exc:
        raise SettingError(f"parameter 'scenario': {exc}") from None


@dataclass(frozen=True)
class SimBridgeParameters:
    """The node's own parameters (config/sim_bridge.yaml); `disturbance.*` are
    `DisturbanceSettings`."""

    scenario: str = setting('s1', 'scenario name (s1..s6) or path of a scenario file')
    real_time_factor: float = setting(
        1.0, 'simulated seconds per wall-clock second: 1.0 paces strikes like the hardware, '
        'larger is faster, 0 is as fast as possible', 0.0, 1000.0)
    pose_rate_hz: float = setting(
        50.0, 'rate of object pose and joint state messages (Hz of simulated time)',
        30.0, 1000.0)
    arm_reach: float = setting(
        0.85, f"robot 1's reach drawn in {SCENE_TOPIC} (m): the planner's arm_reach",
        0.1, 3.0)
    gui: bool = setting(False, 'show the PyBullet GUI')


class SimBridgeNode(Node):
    """Simulated arm driver and object tracker for one scenario (see the module docstring)."""

    def __init__(self, *, context: Context | None = None,
                 parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, context=context, parameter_overrides=parameter_overrides)
        try:
            parameters = declare_settings(self, SimBridgeParameters)
            self._disturbance = declare_settings(self, DisturbanceSettings, 'disturbance.')
            self._scenario = _scenario(parameters.scenario)
        except SettingError:
            super().destroy_node()
            raise
        self._real_time_factor = parameters.real_time_factor
        self._pose_rate_hz = parameters.pose_rate_hz
        self._gui = parameters.gui
        self._half_height = self._scenario.object.half_height
        self._run_rng, self._pose_rng = generators(self._disturbance)
        self._runs = 0
        self._clock = SimClock()
        self._publishing = threading.Lock()  # orders publications by simulated time
        state_period_ns = round(NS_PER_S / self._pose_rate_hz)
        self._clock_ticks, self._state_ticks = Ticker(CLOCK_PERIOD_NS), Ticker(state_period_ns)
        self._measured: collections.deque[tuple[int, PlanarPose]] = collections.deque()
        self._start_run()  # the worker does not exist yet: this thread may touch PyBullet

        self._lock = threading.Lock()
        self._busy: str | None = None  # what the worker is doing: a strike or a reset
        # The latest strike ids, to refuse a duplicate (a replayed command); bounded, so that
        # a node that runs for weeks does not grow with every strike.
        self._seen_ids: collections.OrderedDict[int, None] = collections.OrderedDict()
        self._stop = threading.Event()
        self._jobs: queue.Queue[Callable[[], None] | None] = queue.Queue()

        commands = ReentrantCallbackGroup()
        self._clock_pub = self.create_publisher(ClockMsg, CLOCK_TOPIC, qos_for(CLOCK_TOPIC))
        self._pose_pub = self.create_publisher(
            PoseStamped, OBJECT_POSE_TOPIC, qos_for(OBJECT_POSE_TOPIC))
        self._joint_pub = self.create_publisher(
            JointState, JOINT_STATES_TOPIC, qos_for(JOINT_STATES_TOPIC))
        self._object_marker_pub = self.create_publisher(
            Marker, OBJECT_MARKER_TOPIC, qos_for(OBJECT_MARKER_TOPIC))
        self._status_pub = self.create_publisher(
            DiagnosticStatus, STRIKE_STATUS_TOPIC, qos_for(STRIKE_STATUS_TOPIC))
        self._scene_pub = self.create_publisher(MarkerArray, SCENE_TOPIC, qos_for(SCENE_TOPIC))
        self.create_subscription(MultiDOFJointTrajectory, STRIKE_TOPIC, self._on_strike,
                                 qos_for(STRIKE_TOPIC), callback_group=commands)
        self.create_service(Trigger, SIM_RESET_SERVICE, self._on_reset, callback_group=commands)
        self.create_timer(min(CLOCK_PERIOD_NS, state_period_ns) / NS_PER_S, self._publish_due,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._health = HealthPublisher(self, stamp=self._stamp)
        self._scene_pub.publish(scene_markers(self._scenario, parameters.arm_reach,
                                              self._stamp()))

        self._worker = threading.Thread(target=self._work, name='pybullet_worker')
        self._worker.start()
        self.get_logger().info(
            f"scenario '{self._scenario.name}', real_time_factor {self._real_time_factor}, "
            f'poses at {self._pose_rate_hz} Hz, disturbance '
            f"{'on' if self._disturbance.enabled else 'off'}")
        self._report_health()

    # --- ROS callbacks (executor threads) --------------------------------------------------
    def _on_strike(self, msg: MultiDOFJointTrajectory) -> None:
        """Refuse the strike at once, or claim the worker and queue its execution."""
        try:
            strike_id, action = msg_to_strike(msg)
        except ContractError as exc:
            self._refuse(stamp_to_ns(msg.header.stamp), StrikeRefusal.MALFORMED, str(exc))
            return
        with self._lock:
            if self._busy is not None:
                refusal = (StrikeRefusal.BUSY, f'{SIM_BUSY}: {self._busy} in progress')
            elif strike_id in self._seen_ids:
                refusal = (StrikeRefusal.DUPLICATE, 'duplicate strike_id')
            else:
                refusal = None
                self._busy = f'strike {strike_id}'
                self._seen_ids[strike_id] = None
                if len(self._seen_ids) > SEEN_STRIKE_IDS:
                    self._seen_ids.popitem(last=False)
        if refusal is not None:
            self._refuse(strike_id, *refusal)
            return
        self._jobs.put(partial(self._execute, strike_id, action))

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Start a new run on the worker and answer when it is in place (refused while busy)."""
        with self._lock:
            busy = self._busy
            if busy is None:
                self._busy = 'reset'
        if busy is not None:
            response.success, response.message = False, f'{SIM_BUSY}: {busy} in progress'
            return response
        done: Future[str] = Future()
        self._jobs.put(partial(self._reset, done))
        try:
            response.success, response.message = True, done.result(timeout=RESET_TIMEOUT_S)
        except FutureTimeout:
            response.success, response.message = False, 'reset did not finish in time'
        except Exception as exc:  # the world could not be rebuilt; say why instead of dying
            response.success, response.message = False, f'reset failed: {exc}'
        return response

    # --- publication (the steady timer, and the worker during a strike's physics) ---------
    def _publish_due(self) -> None:
        """Publish /clock and the state if their period of simulated time has passed."""
        with self._publishing:
            now_ns = self._clock.now_ns()
            if self._clock_ticks.due(now_ns):
                self._clock_pub.publish(ClockMsg(clock=ns_to_stamp(now_ns)))
            if self._state_ticks.due(now_ns):
                self._publish_state(now_ns)

    def _publish_state(self, now_ns: int) -> None:
        """Publish the latest snapshot as the tracked object pose (and its box) and the joint
        states, stamped `now_ns` (under the publishing lock)."""
        snapshot = self._snapshot
        # numpy Generators lock internally, so the worker may draw from _pose_rng meanwhile.
        pose = noisy_pose(self._tracked(snapshot.pose, now_ns), self._disturbance,
                          self._pose_rng)
        self._pose_pub.publish(planar_pose_to_pose_stamped(pose, ns_to_stamp(now_ns),
                                                           self._half_height))
        self._object_marker_pub.publish(object_marker(self._scenario.object, pose,
                                                      ns_to_stamp(now_ns)))
        joints = JointState(name=list(JOINT_NAMES), position=snapshot.joint_positions,
                            velocity=snapshot.joint_velocities)
        joints.header.stamp = ns_to_stamp(now_ns)
        self._joint_pub.publish(joints)

    def _tracked(self, pose: PlanarPose, now_ns: int) -> PlanarPose:
        """The pose the tracker reports at `now_ns`: `pose` as it was pose_latency_s of
        simulated time before (under the publishing lock)."""
        latency_ns = round(self._disturbance.pose_latency_s * NS_PER_S) \
            if self._disturbance.enabled else 0
        self._measured.append((now_ns, pose))
        while len(self._measured) > 1 and self._measured[1][0] <= now_ns - latency_ns:
            self._measured.popleft()
        return self._measured[0][1]

    # --- worker thread ---------------------------------------------------------------------
    def _work(self) -> None:
        """Run queued jobs until shutdown, then close the world: the only PyBullet user."""
        while (job := self._jobs.get()) is not None:
            try:
                job()
            except Exception as exc:  # e.g. a status published after the context shut down
                self.get_logger().error(f'worker job failed: {exc!r}')
        self._world.close()

    def _start_run(self) -> None:
        """Draw this run's disturbance and build its world: object at the start, arm stowed."""
        scenario, self._field = draw_run(self._scenario, self._disturbance, self._run_rng)
        self._run_object = scenario.object
        self._world = PokeWorld(scenario, gui=self._gui, robots='all')
        self._simulator = PokeSimulator(self._world)
        self._take_snapshot()
        self._runs += 1
        spec = scenario.object
        self.get_logger().info(
            f'run {self._runs}: object friction {spec.friction:.3f}, mass {spec.mass:.4f} kg')

    def _reset(self, done: Future[str]) -> None:
        try:
            self._world.close()
            self._start_run()
            done.set_result(f'run {self._runs} started at the scenario start')
            self._report_health()
        except Exception as exc:  # reported to the caller by _on_reset
            done.set_exception(exc)
        finally:
            self._release()

    def _execute(self, strike_id: int, action: PokeAction) -> None:
        """Execute one strike, reporting ACCEPTED and its phases, then how it ended."""
        def on_phase(phase: str) -> None:
            if phase == StrikeState.MOVING:  # the strike passed the feasibility checks
                self._report(strike_id, StrikeState.ACCEPTED, '')
            self._report(strike_id, StrikeState(phase), '')

        rest = self._world.object_pose()
        friction = self._run_object.friction * self._field.factor(rest.x, rest.y)
        self._world.set_object_dynamics(friction, self._run_object.mass)
        try:
            outcome, error = self._simulator.execute(action, self._paced_step(), on_phase), None
        except _Stopped:  # shutting down: no status, the context is already gone
            return
        except Exception as exc:  # a simulator fault fails the strike, not the node
            outcome, error = PokeOutcome(final_pose=None), f'simulator error: {exc!r}'
        finally:
            self._clock.physics_ended()
            self._release()  # before the terminal status: the next strike may follow at once
        if outcome.infeasibility is not None:  # what to replay when a planned poke is refused
            self.get_logger().info(
                f'strike {strike_id}: contact ({action.contact_point[0]:.4f}, '
                f'{action.contact_point[1]:.4f}), direction '
                f'{math.degrees(action.direction_yaw):.1f}°, {action.speed:.2f} m/s; the object '
                f'rests at ({rest.x:.4f}, {rest.y:.4f}, '
                f'yaw {math.degrees(rest.yaw):.2f}°) in the simulator')
        self._report_outcome(strike_id, outcome, error, friction)

    def _report_outcome(self, strike_id: int, outcome: PokeOutcome,
                        error: str | None, friction: float) -> None:
        """The terminal status: REFUSED if infeasible, FAILED on a fault, else DONE.

        An object that touched an obstacle but came to rest on the table is DONE (with the
        touch as the reason): the executor decides from its resting pose. The final pose is
        reported as the tracker sees it (noisy when disturbed). DONE also carries
        `sim_friction`, the object friction the strike was simulated with: ground truth that
        a real driver cannot report, for benchmarks to judge the executor's estimate by.
        """
        if outcome.infeasibility is not None:
            self._refuse(strike_id, *refusal_of_infeasible(outcome.infeasibility))
            return
        final_pose = None if outcome.final_pose is None else \
            noisy_pose(outcome.final_pose, self._disturbance, self._pose_rng)
        if error is not None or outcome.fault is not None:
            state, reason = StrikeState.FAILED, error or outcome.fault
        else:
            state, reason = StrikeState.DONE, outcome.reason
        self.get_logger().info(f'strike {strike_id} {state.value}'
                               + (f': {reason}' if reason else ''))
        extra = {'sim_friction': float(friction)} if state is StrikeState.DONE else {}
        self._report(strike_id, state, reason, final_pose, **extra)

    def _paced_step(self) -> StepHook:
        """An on_step hook for one strike: snapshot the state, move the simulated clock to
        the step, publish what that made due and, at real_time_factor > 0, pace the physics
        to the wall from its first step on."""
        start: float | None = None  # wall time the physics began, as the pacing counts it

        def on_step(sim_time: float) -> None:
            nonlocal start
            if self._stop.is_set():
                raise _Stopped
            self._take_snapshot()
            self._clock.physics_step(sim_time)
            self._publish_due()
            if self._real_time_factor > 0.0:
                if start is None:  # the first step: on time by definition
                    start = time.monotonic() - sim_time / self._real_time_factor
                delay = start + sim_time / self._real_time_factor - time.monotonic()
                if delay > 0.0 and self._stop.wait(delay):
                    raise _Stopped
        return on_step

    def _take_snapshot(self) -> None:
        positions, velocities = self._world.arm.joint_state()
        # One reference assignment: the timer sees either the old or the new snapshot.
        self._snapshot = _Snapshot(self._world.object_pose(), positions.tolist(),
                                   velocities.tolist())

    # --- helpers ---------------------------------------------------------------------------
    def _release(self) -> None:
        with self._lock:
            self._busy = None

    def _refuse(self, strike_id: int, refusal: StrikeRefusal, reason: str,
                max_speed: float | None = None) -> None:
        self.get_logger().warn(f'strike {strike_id} refused: {reason}')
        self._status_pub.publish(status_to_diagnostic(
            refused_status(strike_id, refusal, reason, max_speed)))

    def _report_health(self) -> None:
        self._health.update(Level.OK, 'ready', run=self._runs,
                            disturbance=self._disturbance.enabled)

    def _report(self, strike_id: int, state: StrikeState, reason: str,
                final_pose: PlanarPose | None = None, **extra: object) -> None:
        self._status_pub.publish(
            status_to_diagnostic(strike_status(strike_id, state, reason, final_pose, **extra)))

    def _stamp(self) -> Time:
        """The simulated time now, as a stamp."""
        return ns_to_stamp(self._clock.now_ns())

    def destroy_node(self) -> None:
        """Stop the worker (abandoning a running strike) before the node goes away."""
        self._stop.set()
        self._jobs.put(None)
        self._worker.join()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; exit code 1 if its configuration is invalid."""
    return run_node(SimBridgeNode, NODE_NAME, args, SteadyMultiThreadedExecutor)
