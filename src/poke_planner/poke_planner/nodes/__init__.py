"""The ROS nodes of poke_planner and their ROS clients: thin adapters around the libraries."""
