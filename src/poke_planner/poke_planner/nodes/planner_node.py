"""planner_node: answers /poke_planner/plan_poke (nav_msgs/GetPlan) with a planner of the registry.

A thin adapter around the ROS-free planning library (SPEC §5): it turns a request into a
`PlanningProblem` for its scenario, calls `Planner.solve` and publishes the answer:
- the response's `plan.poses` = [start, pose after poke 1, ...], empty on failure;
- a status on /poke_planner/status for every request, good or bad (`result`, `reason`,
  `planning_time_s`, `num_pokes`, `num_nodes`, then `request_id`, `busy`,
  `simulated_pokes`, `planner`, `seed`); `request_id` is the request's start.header.stamp
  in integer nanoseconds (a client that stamps its requests apart tells the answers apart);
  `busy` is true only for the refusal of a request that arrived while another was being
  planned, so a client can tell "try again" from "cannot be planned";
- on success the plan on /poke_planner/path and /poke_planner/poke_sequence with one
  header.stamp; the planning graph on /poke_planner/graph whenever the planner searched
  (SUCCESS, and also TIMEOUT or NO_PLAN, where the graph shows how far the search got).
  Answers are stamped with the node's clock (simulated time under `use_sim_time`), 1 ns
  apart when it has not moved (`IncreasingStamps`), so that no two plans share a stamp.

/poke_planner/cancel (Trigger) abandons the request being planned: the search stops at its
next termination check and the request is answered with an empty plan, NO_PLAN and
`canceled` true. Whatever goes wrong inside a request, it is answered: an unexpected
exception becomes NO_PLAN with `internal_error` true, the exception as its reason, and the
traceback in the log. The node's health goes to /diagnostics at 1 Hz and on change
(`idle`, or `planning` with the request_id), also while it plans: the executor takes a
silent beat for a planner that is gone.

Start of a request: `start.header.frame_id == ''` means the latest /poke/object_pose
(INVALID_START if none has arrived or it breaks the contract). Other starts and all goals
must be finite, planar, normalised and in frame 'world' (`validate_pose_stamped`), else
INVALID_REQUEST with the check's reason.
`tolerance > 0` overrides the `goal_tolerance` parameter. Off-table, in-obstacle and
out-of-reach starts and goals are the planner's to refuse (INVALID_START / INVALID_GOAL).

Concurrency: a MultiThreadedExecutor (`spinning.SteadyMultiThreadedExecutor`, without rclpy
7.1.6's busy loop) runs every callback in one ReentrantCallbackGroup.
Planning runs inside the service callback, on its worker thread, so the object-pose
subscription keeps updating and other requests are answered meanwhile. The planner owns one
PyBullet world and plans one request at a time: a request that arrives while another is
being planned is refused at once with INVALID_REQUEST 'planner is busy with another request'
(and a status with busy=true), not queued behind a search that may take the whole time
budget; the caller decides whether to retry.

Repeatability: every request is solved with exactly the `seed` parameter, so the same
request to the same node gives the same plan; set another seed (at start-up or at run time)
for another.

Parameters (config/planner.yaml documents each): `scenario`, `planner` (a name of the
planning registry whose planner plans pokes, `NODE_PLANNERS`: the pick-and-place and push
baselines' plans are not pokes, which is all the node's messages carry, so they are refused
with that reason; the table benchmark runs them) and every `PlannerSettings` field under its
own name, declared with their ranges by `poke_interfaces_py.parameters` (a number parameter
also takes an integer).
A bad value at start-up is logged as an error naming it and `main` returns 1. What a user
changes while the stack runs may be set through the standard parameter services and applies
from the next request: `time_budget_s`, `max_nodes`, `seed` (the search's; the poke data set
keeps the start-up seed), `goal_bias` and `informed_goal_bias`; a value of the wrong type or
out of range is refused with the reason. The others shape the models built at start-up and
are read-only (their descriptions say so). Four more describe the object the planner plans
for and may be set at run time through the standard parameter services (SPEC §5):
`object_friction` and `object_mass`, by default the scenario's nominal values, and their
spreads `object_friction_std` and `object_mass_std` (15 % of them), from which
`robust_samples` draws objects. The executor sets them to its estimate of the real object
before each request; a value out of range is refused with the reason, and an accepted one
applies from the next request on (a search in progress keeps the model it started with).
pokerrt_star and informed_pokerrt then build their data set for the new object (cached, like
any other object's). The status adds `object_friction`, `object_mass`, `predicted_success`,
`robustness_pokes`, `nominal_fallback` (no plan passed the robustness checks, so the plan is
the nominal object's, its predicted_success below robust_fraction) and `unmovable` (no poke
of robot 1 can move the object from the start). Start-up then builds the planner's models
(pokerrt_star: the data set; informed_pokerrt: the data set and the strike speed map, cached
on disk) before the plan service appears, and logs how long that took: a warm cache takes a
fraction of a second, a cold one a few seconds.
Shutdown stops a search in progress at its next termination check, so Ctrl-C never waits
for the time budget.
"""
from __future__ import annotations

import dataclasses
import threading
import time
import traceback
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from poke_interfaces_py.conversions import (
    ns_to_stamp, plan_to_path, plan_to_poke_sequence, planner_status, stamp_to_ns,
    status_to_diagnostic,
)
from poke_interfaces_py.domain import Level, PlanarPose, PlanResult
from poke_interfaces_py.health import HealthPublisher
from poke_interfaces_py.names import (
    OBJECT_POSE_TOPIC, PLAN_POKE_SERVICE, PLANNER_CANCEL_SERVICE, PLANNER_GRAPH_TOPIC,
    PLANNER_IDLE, PLANNER_PATH_TOPIC, PLANNER_PLANNING, PLANNER_POKE_SEQUENCE_TOPIC,
    PLANNER_STATUS_TOPIC, WORLD_FRAME,
)
from poke_interfaces_py.parameters import (
    accept_run_time_changes, current_settings, declare_parameters, declare_settings,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.reasons import PLANNER_BUSY, PLANNER_NO_POSE, PLANNING_CANCELED
from poke_interfaces_py.scenario import GoalRegion, Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.settings import SettingError, SettingSpec, setting, setting_specs
from poke_interfaces_py.stamps import IncreasingStamps
from poke_interfaces_py.spinning import SteadyMultiThreadedExecutor, run_node
from poke_interfaces_py.validation import (
    ContractError, validate_pose_stamped, validate_tolerance,
)
from poke_planner.nodes.graph_markers import graph_markers
from poke_planner.planning import DEFAULT_PLANNER, PLANNERS, Planner, make_planner, planner_names
from poke_planner.planning.models.poke_dataset import cache_dir
from poke_planner.planning.problem import (
    PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.robustness import ObjectUncertainty
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

NODE_NAME = 'planner_node'

NUM_THREADS = 4
"""Executor threads: one plans while the others take object poses and refuse other requests,
whatever the number of cores."""

SHUTDOWN_WAIT_S = 5.0
"""How long shutdown waits for a stopped search to return before leaving its world open."""

NODE_PLANNERS = tuple(name for name in planner_names() if PLANNERS[name].plans_pokes)
"""The planners the node serves: those that plan pokes, the only actions its messages carry."""


@dataclass(frozen=True)
class PlannerNodeParameters:
    """The node's own parameters; the rest are `PlannerSettings` fields."""

    scenario: str = setting(
        's1', "scenario to plan in: 's1'..'s6' (config/s<N>.yaml) or a scenario file path")
    planner: str = setting(
        DEFAULT_PLANNER, f"planner, one of {', '.join(NODE_PLANNERS)}: 'informed_pokerrt' "
        "(informed by a poke model, fewest pokes, the default), 'pokerrt' (the paper's) or "
        "'pokerrt_star' (the journal's)")


def parameter_defaults() -> dict[str, object]:
    """Every parameter of the node and its default, in declaration order."""
    return {spec.name: spec.default for settings in (PlannerNodeParameters, PlannerSettings)
            for spec in setting_specs(settings)}


OBJECT_DYNAMICS = (
    SettingSpec('object_friction', 1.0, "friction of the object the planner plans for (the "
                "scenario's nominal one unless set)", 0.01, 5.0, read_only=False),
    SettingSpec('object_mass', 1.0, "mass (kg) of the object the planner plans for (the "
                "scenario's nominal one unless set)", 0.001, 100.0, read_only=False),
    SettingSpec('object_friction_std', 1.0, 'standard deviation of object_friction, from which '
                'robust_samples draws objects (by default 15 % of the nominal friction)',
                0.0, 5.0, read_only=False),
    SettingSpec('object_mass_std', 1.0, 'standard deviation (kg) of object_mass, from which '
                'robust_samples draws objects (by default 15 % of the nominal mass)',
                0.0, 100.0, read_only=False),
)
"""The run-time parameters; their defaults come from the scenario."""

NOMINAL_SPREAD = 0.15
"""Default relative uncertainty of the object model: what a lab knows of a friction and a
mass it has not measured on this table (the sim bridge's disturbance draws the same)."""


class _Rejection(Exception):
    """A request refused before planning, with its result word and reason."""

    def __init__(self, result: PlanResult, reason: str) -> None:
        super().__init__(reason)
        self.result = result
        self.reason = reason


class _StoppableTermination(Termination):
    """A request's time budget and node cap, cut short when any of `stops` is set (shutdown,
    /poke_planner/cancel)."""

    def __init__(self, settings: PlannerSettings, *stops: threading.Event) -> None:
        super().__init__(settings.time_budget_s, settings.max_nodes)
        self._stops = stops

    def out_of_time(self) -> bool:
        return any(stop.is_set() for stop in self._stops) or super().out_of_time()


def _validated_pose(msg: PoseStamped, label: str, result: PlanResult) -> PlanarPose:
    """The planar pose of `msg`, or a rejection with `result` and '<label><what is wrong>'."""
    try:
        return validate_pose_stamped(msg)
    except ContractError as exc:
        raise _Rejection(result, f'{label}{exc}') from None


class PlannerNode(Node):
    """Serves plan_poke for one scenario with one planner, both built once at start-up."""

    def __init__(self, *, context: Context | None = None,
                 parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, context=context, parameter_overrides=parameter_overrides)
        try:
            self.planner = self._configure()
        except SettingError:
            super().destroy_node()
            raise
        self.settings: PlannerSettings = self.planner.settings
        self._busy = threading.Lock()
        self._stop = threading.Event()
        self._cancel = threading.Event()  # set by /poke_planner/cancel while busy
        self._latest_pose: PoseStamped | None = None
        self._last_answer: dict[str, object] = {}  # key values of the last status, for health
        self._stamps = IncreasingStamps()  # answers are stamped on several threads

        group = ReentrantCallbackGroup()
        self._health = HealthPublisher(self, group)
        self._status_pub = self.create_publisher(
            DiagnosticStatus, PLANNER_STATUS_TOPIC, qos_for(PLANNER_STATUS_TOPIC))
        self._path_pub = self.create_publisher(
            Path, PLANNER_PATH_TOPIC, qos_for(PLANNER_PATH_TOPIC))
        self._sequence_pub = self.create_publisher(
            MultiDOFJointTrajectory, PLANNER_POKE_SEQUENCE_TOPIC,
            qos_for(PLANNER_POKE_SEQUENCE_TOPIC))
        self._graph_pub = self.create_publisher(
            MarkerArray, PLANNER_GRAPH_TOPIC, qos_for(PLANNER_GRAPH_TOPIC))
        self.create_subscription(PoseStamped, OBJECT_POSE_TOPIC, self._on_object_pose,
                                 qos_for(OBJECT_POSE_TOPIC), callback_group=group)
        preparing = time.monotonic()
        self.planner.prepare()  # before the service appears: no request waits for the models
        self.get_logger().info(f'{self.planner.name} models ready in '
                               f'{time.monotonic() - preparing:.2f} s (slow only on a cold '
                               f'cache, {cache_dir()})')
        self.create_service(GetPlan, PLAN_POKE_SERVICE, self._on_plan_poke,
                            callback_group=group)
        self.create_service(Trigger, PLANNER_CANCEL_SERVICE, self._on_cancel,
                            callback_group=group)
        self._health.update(Level.OK, PLANNER_IDLE, planner=self.planner.name)
        self.get_logger().info(
            f'ready: {self.planner.name} in scenario {self.scenario.name} (time budget '
            f'{self.settings.time_budget_s:g} s, seed {self.settings.seed}), serving '
            f'{PLAN_POKE_SERVICE}')

    @property
    def scenario(self) -> Scenario:
        """The scenario planned in, with the object dynamics of the latest request."""
        return self.planner.scenario

    def _configure(self) -> Planner:
        """Declare every parameter and build the planner they describe."""
        own: PlannerNodeParameters = declare_settings(self, PlannerNodeParameters)
        settings: PlannerSettings = declare_settings(self, PlannerSettings)
        if own.planner not in planner_names():
            raise SettingError(f"parameter 'planner': unknown planner {own.planner!r}; choose "
                               f"one of {', '.join(NODE_PLANNERS)}")
        if own.planner not in NODE_PLANNERS:
            raise SettingError(f"parameter 'planner': {own.planner!r} does not plan pokes, and "
                               'the nodes carry nothing else (PokeAction messages); run it in '
                               'the table benchmark (python -m poke_planner.tools.'
                               f'table_benchmark --planners {own.planner})')
        try:
            scenario = load_scenario(own.scenario)
        except ScenarioError as exc:
            raise SettingError(f"parameter 'scenario': {exc}") from None
        friction, mass = scenario.object.friction, scenario.object.mass
        nominal = {'object_friction': friction, 'object_mass': mass,
                   'object_friction_std': NOMINAL_SPREAD * friction,
                   'object_mass_std': NOMINAL_SPREAD * mass}
        self._object_specs = {spec.name: dataclasses.replace(spec, default=nominal[spec.name])
                              for spec in OBJECT_DYNAMICS}
        dynamics = declare_parameters(self, self._object_specs.values())
        accept_run_time_changes(self, [*setting_specs(PlannerSettings),
                                       *self._object_specs.values()])
        self._startup_seed = settings.seed
        scenario = scenario.with_object_dynamics(dynamics['object_friction'],
                                                 dynamics['object_mass'])
        return make_planner(own.planner, scenario, SimPropagator, settings)

    def destroy_node(self) -> None:
        """Stop a search in progress, release the planner's simulator, destroy the node."""
        self._stop.set()
        if self._busy.locked():
            self.get_logger().info('shutting down: stopping the search in progress')
        if self._busy.acquire(timeout=SHUTDOWN_WAIT_S):
            self.planner.close()
        super().destroy_node()

    # --- callbacks ------------------------------------------------------------------------

    def _on_object_pose(self, msg: PoseStamped) -> None:
        self._latest_pose = msg  # validated when a request uses it

    def _on_cancel(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        """Abandon the request being planned: it is answered at once with an empty plan."""
        response.success = self._busy.locked()
        if response.success:
            self._cancel.set()
        response.message = 'abandoning the request being planned' if response.success else \
            'no request is being planned'
        return response

    def _on_plan_poke(self, request: GetPlan.Request,
                      response: GetPlan.Response) -> GetPlan.Response:
        """Plan in this worker thread, or refuse at once while another request is planned.
        Whatever happens inside, the request is answered."""
        request_id = stamp_to_ns(request.start.header.stamp)
        if not self._busy.acquire(blocking=False):
            return self._answer(PlanningResult(PlanResult.INVALID_REQUEST, PLANNER_BUSY), None,
                                response, request_id, busy=True)
        try:
            self._health.update(Level.OK, PLANNER_PLANNING, planner=self.planner.name,
                                request_id=request_id)
            result, problem = self._plan(request)
            if self._stop.is_set() or not self.context.ok():
                return response  # shutting down: the search was cut short, nobody to tell
            canceled = self._cancel.is_set()
            if canceled:
                result = dataclasses.replace(result, status=PlanResult.NO_PLAN, plan=None,
                                             reason=PLANNING_CANCELED)
            return self._answer(result, problem, response, request_id, canceled=canceled)
        except Exception as exc:  # a bug must answer the request, not leave it hanging
            self.get_logger().error(f'request {request_id} failed on an internal error:\n'
                                    f'{traceback.format_exc()}')
            return self._answer(PlanningResult(PlanResult.NO_PLAN, f'internal error: {exc!r}'),
                                None, GetPlan.Response(), request_id, internal_error=True)
        finally:
            self._cancel.clear()  # a cancel is for the request it arrived during
            self._busy.release()
            self._health.update(Level.OK, PLANNER_IDLE, planner=self.planner.name,
                                **self._last_answer)

    # --- request and answer ---------------------------------------------------------------

    def _plan(self, request: GetPlan.Request) -> tuple[PlanningResult, PlanningProblem | None]:
        """The planner's result for a request, or its rejection (then without a problem)."""
        started = time.monotonic()
        self._apply_run_time_settings()
        self._apply_object_dynamics()
        try:
            problem = self._problem(request)
        except _Rejection as exc:
            return PlanningResult(exc.result, exc.reason,
                                  stats=PlanningStats(time.monotonic() - started)), None
        start, (gx, gy) = problem.start, problem.goal.position
        self.get_logger().info(
            f'planning from ({start.x:.3f}, {start.y:.3f}, yaw {start.yaw:.2f}) to '
            f'({gx:.3f}, {gy:.3f}) ± {problem.goal.tolerance:.3f} m')
        termination = _StoppableTermination(self.settings, self._stop, self._cancel)
        return self.planner.solve(problem, termination, self.settings.seed), problem

    def _apply_run_time_settings(self) -> None:
        """Plan with the settings as they are now (time budget, node cap, seed, goal bias may
        have been set at run time); the planner's models keep the seed the node started with,
        so that a data set drawn once stays the one every later request uses."""
        current: PlannerSettings = current_settings(self, PlannerSettings)
        if current != self.settings:
            changed = ', '.join(f'{f.name} {getattr(current, f.name)}'
                                for f in dataclasses.fields(current)
                                if getattr(current, f.name) != getattr(self.settings, f.name))
            self.get_logger().info(f'planning with {changed} from now on')
        self.settings = current
        self.planner.settings = dataclasses.replace(current, seed=self._startup_seed)

    def _apply_object_dynamics(self) -> None:
        """Plan with the latest object model parameters (set at run time)."""
        friction, mass, friction_std, mass_std = (
            float(self.get_parameter(name).value) for name in self._object_specs)
        if (friction, mass) != (self.scenario.object.friction, self.scenario.object.mass):
            self.get_logger().info(f'planning for an object of friction {friction:.3f} and '
                                   f'mass {mass:.3f} kg from now on')
        self.planner.set_object_dynamics(friction, mass,
                                         ObjectUncertainty(friction_std, mass_std))

    def _problem(self, request: GetPlan.Request) -> PlanningProblem:
        """The planning problem of a request; a rejection if it breaks the contract."""
        start = self._start(request.start)
        goal = _validated_pose(request.goal, 'goal ', PlanResult.INVALID_REQUEST)
        try:
            tolerance = validate_tolerance(request.tolerance, self.settings.goal_tolerance)
        except ContractError as exc:
            raise _Rejection(PlanResult.INVALID_REQUEST, str(exc)) from None
        return PlanningProblem(self.scenario, start, GoalRegion(goal.position(), tolerance))

    def _start(self, msg: PoseStamped) -> PlanarPose:
        """The request's start, or the latest observed object pose if its frame is empty."""
        if msg.header.frame_id:
            return _validated_pose(msg, 'start ', PlanResult.INVALID_REQUEST)
        latest = self._latest_pose
        if latest is None:
            raise _Rejection(PlanResult.INVALID_START, PLANNER_NO_POSE)
        return _validated_pose(latest, f'latest pose on {OBJECT_POSE_TOPIC}: ',
                              PlanResult.INVALID_START)

    def _answer(self, result: PlanningResult, problem: PlanningProblem | None,
                response: GetPlan.Response, request_id: int,
                **flags: bool) -> GetPlan.Response:
        """Fill the response and publish plan, graph and status; the status goes last. `flags`
        (busy, canceled, internal_error) go into the status."""
        stamp = ns_to_stamp(self._stamps.stamp(self.get_clock().now().nanoseconds))
        height = self.scenario.object.half_height
        response.plan.header = Header(stamp=stamp, frame_id=WORLD_FRAME)
        if result.plan is not None:
            response.plan = plan_to_path(result.plan, stamp, height)
            self._path_pub.publish(response.plan)
            self._sequence_pub.publish(plan_to_poke_sequence(result.plan, stamp))
        if problem is not None and result.graph.poses:
            self._graph_pub.publish(graph_markers(result.graph, problem.goal, stamp, height))
        num_pokes = 0 if result.plan is None else result.plan.num_pokes
        stats = result.stats
        status = planner_status(result.status, result.reason, stats.planning_time_s, num_pokes,
                                stats.num_nodes, request_id=request_id,
                                busy=flags.get('busy', False),
                                simulated_pokes=stats.simulated_pokes,
                                planner=self.planner.name, seed=self.settings.seed,
                                object_friction=self.scenario.object.friction,
                                object_mass=self.scenario.object.mass,
                                predicted_success=stats.predicted_success,
                                robustness_pokes=stats.robustness_pokes,
                                nominal_fallback=stats.nominal_fallback,
                                unmovable=result.unmovable,
                                **{k: v for k, v in flags.items() if k != 'busy'})
        self._status_pub.publish(status_to_diagnostic(status))
        if not flags.get('busy', False):
            self._last_answer = {f'last_{key}': status.values[key] for key in
                                 ('result', 'planning_time_s', 'num_pokes', 'request_id')}
        summary = f'{result.status.value} in {stats.planning_time_s:.2f} s: {result.reason}'
        if result.succeeded:
            self.get_logger().info(summary)
        else:  # rclpy fixes a log call's severity, hence two calls
            self.get_logger().warning(summary)
        return response


def main(args: list[str] | None = None) -> int:
    """Run planner_node until Ctrl-C or SIGTERM; exit code 1 if it cannot start with its
    parameters."""
    return run_node(PlannerNode, NODE_NAME, args,
                    lambda: SteadyMultiThreadedExecutor(num_threads=NUM_THREADS))
