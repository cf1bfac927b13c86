"""The ROS-free closed loop: what the executor decides after every plan and poke."""
