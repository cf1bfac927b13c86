"""QoS profiles of the poke stack's topics; publisher and subscriber of a topic use the same one.

Latched topics are transient local: a subscriber only receives the message published before
it joined if it asks for TRANSIENT_LOCAL durability itself, so subscribers to those topics
must use `LATCHED` too. `qos_for(topic)` returns the profile of any topic of `names.TOPICS`.
Every profile of the stack's own topics is reliable: losing a goal, a strike or a pose sample
is never acceptable here, and all traffic stays on one machine or a small lab network.
ROS 2's own /rosout and /clock keep the profiles rcl and rclpy give them.
"""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from poke_interfaces_py import names


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


LATCHED = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)
"""Last plan/state only, delivered to late joiners (a plotter, RViz, a test started later)."""

STATUS = _reliable(50, DurabilityPolicy.VOLATILE)
"""Event streams where every report counts: a deep queue so bursts are not overwritten."""

POSE_STREAM = _reliable(10, DurabilityPolicy.VOLATILE)
"""≥ 30 Hz state streams: a short queue, only fresh samples matter, no sample is dropped."""

COMMAND = _reliable(10, DurabilityPolicy.VOLATILE)
"""Commands (goals, strikes): each must arrive once; a stale one must not replay to a joiner."""

HEALTH = _reliable(10, DurabilityPolicy.VOLATILE)
"""/diagnostics: what diagnostic_updater and the aggregator use (reliable, volatile)."""

ROSOUT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL, lifespan=Duration(seconds=10))
"""/rosout as every node's rcl logger publishes it (rcl_qos_profile_rosout_default): a reader
that joins late, such as the recorder, still gets each node's log lines of the last 10 s."""

CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.VOLATILE)
"""/clock as every node with use_sim_time reads it (rclpy's TimeSource): best effort, which
matches a best-effort and a reliable publisher alike."""

TOPIC_QOS: dict[str, QoSProfile] = {
    names.PLANNER_PATH_TOPIC: LATCHED,
    names.PLANNER_POKE_SEQUENCE_TOPIC: LATCHED,
    names.PLANNER_GRAPH_TOPIC: LATCHED,
    names.EXECUTOR_STATUS_TOPIC: LATCHED,
    names.SCENE_TOPIC: LATCHED,
    names.PLANNER_STATUS_TOPIC: STATUS,
    names.STRIKE_STATUS_TOPIC: STATUS,
    names.OBJECT_POSE_TOPIC: POSE_STREAM,
    names.JOINT_STATES_TOPIC: POSE_STREAM,
    names.OBJECT_MARKER_TOPIC: POSE_STREAM,
    names.GOAL_TOPIC: COMMAND,
    names.STRIKE_TOPIC: COMMAND,
    names.DIAGNOSTICS_TOPIC: HEALTH,
    names.ROSOUT_TOPIC: ROSOUT,
    names.CLOCK_TOPIC: CLOCK,
}


def qos_for(topic: str) -> QoSProfile:
    """The profile both ends of `topic` must use; KeyError for a topic outside the stack."""
    try:
        return TOPIC_QOS[topic]
    except KeyError:
        raise KeyError(f'{topic!r} is not a topic of the poke stack') from None
