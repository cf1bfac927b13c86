"""config/poke_stack.rviz: RViz shows the stack's topics, each as the right display with the
QoS it is published with (a transient local topic seen by a volatile display would show
nothing published before RViz started)."""
from pathlib import Path

import pytest
import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from poke_interfaces_py import names
from poke_interfaces_py.qos import qos_for
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name

pytestmark = pytest.mark.unit

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'poke_stack.rviz'

MESSAGE_OF_CLASS = {
    'rviz_default_plugins/MarkerArray': 'visualization_msgs/msg/MarkerArray',
    'rviz_default_plugins/Marker': 'visualization_msgs/msg/Marker',
    'rviz_default_plugins/Path': 'nav_msgs/msg/Path',
    'rviz_default_plugins/Pose': 'geometry_msgs/msg/PoseStamped',
    'rviz_default_plugins/SetGoal': 'geometry_msgs/msg/PoseStamped',  # the 2D Goal Pose tool
}
"""The message type each RViz display (or tool) of the file subscribes to (publishes)."""

DURABILITY = {'Volatile': DurabilityPolicy.VOLATILE,
              'Transient Local': DurabilityPolicy.TRANSIENT_LOCAL}
RELIABILITY = {'Reliable': ReliabilityPolicy.RELIABLE, 'Best Effort': ReliabilityPolicy.BEST_EFFORT}
HISTORY = {'Keep Last': HistoryPolicy.KEEP_LAST, 'Keep All': HistoryPolicy.KEEP_ALL}


@pytest.fixture(scope='module')
def manager() -> dict:
    return yaml.safe_load(CONFIG.read_text())['Visualization Manager']


def with_topics(manager: dict) -> list[dict]:
    """Every display and tool of the file that names a topic."""
    return [item for item in manager['Displays'] + manager['Tools'] if 'Topic' in item]


def test_everything_is_drawn_in_world(manager):
    assert manager['Global Options']['Fixed Frame'] == names.WORLD_FRAME


def test_the_stacks_scene_object_graph_plan_and_goal_are_displayed(manager):
    shown = {d['Topic']['Value'] for d in manager['Displays'] if 'Topic' in d}
    assert shown == {names.SCENE_TOPIC, names.OBJECT_MARKER_TOPIC, names.PLANNER_GRAPH_TOPIC,
                     names.PLANNER_PATH_TOPIC, names.GOAL_TOPIC}
    assert all(d['Enabled'] for d in manager['Displays'])


def test_every_topic_is_the_stacks_with_its_message_type_and_qos(manager):
    items = with_topics(manager)
    assert items
    for item in items:
        topic = item['Topic']
        name = topic['Value']
        assert name in names.TOPICS, f"{item['Class']}: {name} is not a topic of the stack"
        assert MESSAGE_OF_CLASS[item['Class']] == message_type_name(TOPIC_TYPES[name]), name
        profile = qos_for(name)
        assert DURABILITY[topic['Durability Policy']] == profile.durability, name
        assert RELIABILITY[topic['Reliability Policy']] == profile.reliability, name
        assert HISTORY[topic['History Policy']] == profile.history, name


def test_the_goal_tool_sends_goals_to_the_executor(manager):
    [tool] = [t for t in manager['Tools'] if t['Class'] == 'rviz_default_plugins/SetGoal']
    assert tool['Topic']['Value'] == names.GOAL_TOPIC
