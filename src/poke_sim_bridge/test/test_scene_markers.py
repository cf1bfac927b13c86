"""scene_markers: what RViz draws of a scenario, checked against the scenario's geometry."""
import math

import pytest
from builtin_interfaces.msg import Time
from visualization_msgs.msg import Marker

from poke_interfaces_py.conversions import quaternion_to_yaw
from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario_loader import load_scenario
from poke_sim_bridge.scene_markers import object_marker, scene_markers

pytestmark = pytest.mark.unit

STAMP = Time(sec=3, nanosec=250)
ARM_REACH = 0.85


def added(scenario_name: str) -> dict[tuple[str, int], Marker]:
    """The scene's markers after its DELETEALL, by (ns, id); each (ns, id) once."""
    markers = scene_markers(load_scenario(scenario_name), ARM_REACH, STAMP).markers
    assert markers[0].action == Marker.DELETEALL
    assert all(m.action == Marker.ADD for m in markers[1:])
    by_key = {(m.ns, m.id): m for m in markers[1:]}
    assert len(by_key) == len(markers) - 1, 'a (ns, id) used twice'
    return by_key


def of(markers: dict[tuple[str, int], Marker], ns: str) -> list[Marker]:
    return [m for (n, _), m in sorted(markers.items()) if n == ns]


def extent(marker: Marker, axis: str) -> tuple[float, float]:
    """A yaw-free CUBE's extent along 'x', 'y' or 'z'."""
    centre, size = getattr(marker.pose.position, axis), getattr(marker.scale, axis)
    return centre - size / 2.0, centre + size / 2.0


@pytest.mark.parametrize('name', ['s1', 's3', 's5', 's6'])
def test_every_marker_is_in_world_with_the_stamp_and_visible(name):
    markers = scene_markers(load_scenario(name), ARM_REACH, STAMP).markers
    for m in markers:
        assert m.header.frame_id == WORLD_FRAME
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (3, 250)
    for m in markers[1:]:
        assert m.color.a > 0.0
        # A line's width is scale.x; a shape's (and a text's) height is scale.z.
        assert (m.scale.x if m.type == Marker.LINE_STRIP else m.scale.z) > 0.0


def test_the_table_top_is_the_plane_z_0_over_the_scenario_table():
    table = load_scenario('s1').table
    [top] = of(added('s1'), 'table')
    assert top.type == Marker.CUBE
    assert extent(top, 'x') == pytest.approx((table.x_min, table.x_max))
    assert extent(top, 'y') == pytest.approx((table.y_min, table.y_max))
    assert extent(top, 'z') == pytest.approx((-table.thickness, 0.0))


def test_s5s_divider_is_two_walls_beside_the_tunnel_and_a_lintel_over_it():
    scenario = load_scenario('s5')
    divider, table = scenario.divider, scenario.table
    walls = of(added('s5'), 'divider')
    assert len(walls) == 3 and all(w.type == Marker.CUBE for w in walls)
    left, right, lintel = sorted(walls[:2], key=lambda w: w.pose.position.x) + [walls[2]]
    tunnel = (divider.tunnel_center - divider.tunnel_width / 2.0,
              divider.tunnel_center + divider.tunnel_width / 2.0)
    # Along x: wall, tunnel, wall across the whole table; the lintel spans the tunnel.
    assert extent(left, 'x') == pytest.approx((table.x_min, tunnel[0]))
    assert extent(right, 'x') == pytest.approx((tunnel[1], table.x_max))
    assert extent(lintel, 'x') == pytest.approx(tunnel)
    # Across: the divider's thickness at y = at; up: walls from the table, the lintel from
    # the tunnel's height, all to the divider's height.
    for wall in walls:
        assert extent(wall, 'y') == pytest.approx((divider.at - divider.thickness / 2.0,
                                                   divider.at + divider.thickness / 2.0))
    assert extent(left, 'z') == extent(right, 'z') == pytest.approx((0.0, divider.height))
    assert extent(lintel, 'z') == pytest.approx((divider.tunnel_height, divider.height))
    assert not of(added('s5'), 'obstacles')


def test_obstacles_are_boxes_of_their_size_and_yaw_standing_on_the_table():
    scenario = load_scenario('s3')
    boxes = of(added('s3'), 'obstacles')
    assert len(boxes) == len(scenario.obstacles) > 0
    for marker, box in zip(boxes, scenario.obstacles):
        assert (marker.pose.position.x, marker.pose.position.y) == pytest.approx(box.center)
        assert (marker.scale.x, marker.scale.y, marker.scale.z) == pytest.approx(box.size)
        assert quaternion_to_yaw(marker.pose.orientation) == pytest.approx(box.yaw)
        assert extent(marker, 'z')[0] == pytest.approx(box.base_z)


def test_the_goal_region_is_a_disc_of_the_tolerance_radius_at_the_goal():
    goal = load_scenario('s5').goal
    [disc] = of(added('s5'), 'goal')
    assert disc.type == Marker.CYLINDER
    assert (disc.pose.position.x, disc.pose.position.y) == pytest.approx(goal.position)
    assert disc.scale.x == disc.scale.y == pytest.approx(2.0 * goal.tolerance)
    assert extent(disc, 'z')[0] == pytest.approx(0.0)


def test_every_robot_has_a_base_and_its_name_and_robot_1_its_reach():
    scenario = load_scenario('s6')
    markers = added('s6')
    bases, names = of(markers, 'robots'), of(markers, 'robot_names')
    assert len(bases) == len(scenario.robots)
    for base, robot in zip(bases, scenario.robots):
        assert (base.pose.position.x, base.pose.position.y) == pytest.approx(robot.base[:2])
    assert [n.text for n in names] == [r.name for r in scenario.robots]
    [reach] = of(markers, 'reach')
    bx, by, _ = scenario.poking_robot.base
    assert reach.type == Marker.LINE_STRIP and len(reach.points) > 16
    assert all(math.hypot(p.x - bx, p.y - by) == pytest.approx(ARM_REACH) for p in reach.points)
    assert all(p.z == pytest.approx(scenario.object.half_height) for p in reach.points)
    assert (reach.points[0].x, reach.points[0].y) == \
        pytest.approx((reach.points[-1].x, reach.points[-1].y))  # a closed circle


def test_the_object_is_a_box_of_its_size_resting_at_the_pose():
    spec = load_scenario('s1').object
    box = object_marker(spec, PlanarPose(0.6, -0.1, 0.7), STAMP)
    assert (box.ns, box.type, box.action, box.header.frame_id) == \
        ('object', Marker.CUBE, Marker.ADD, WORLD_FRAME)
    assert (box.scale.x, box.scale.y, box.scale.z) == pytest.approx(spec.size)
    assert (box.pose.position.x, box.pose.position.y, box.pose.position.z) == \
        pytest.approx((0.6, -0.1, spec.half_height))
    assert quaternion_to_yaw(box.pose.orientation) == pytest.approx(0.7)
