"""Bags of the stack's runs: writing them (ROS-free) and reporting on them."""
