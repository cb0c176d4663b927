"""ROS 2 nodes: thin adapters between topics/parameters and the pure engine and simulator."""
